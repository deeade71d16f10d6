"""A study: run sets (a benchmark, optionally one per recording) x optimizers x seeds, read
from a TOML file under ``studies/``. Every problem in the file is reported with the file and
the key, before anything runs.

Format (documented with an example in README, "Studies")::

    name = "smoke"              # results go to results/<name>/ (default: the file's stem)
    master_seed = 2016          # run seed i = SeedSequence(master_seed, spawn_key=(i,))
    seeds = 2                   # runs per (set, optimizer); default 10
    budget = 12000              # per run, in cost units (frames tracked)
    optimizers = ["random", "tpe"]

    [optimizer_options.tpe]     # keyword arguments of an optimizer's constructor
    n_startup_jobs = 5

    [[sets]]                    # one run set; any top-level default can be overridden here
    name = "tiny"               # folder name (default: the dataset, or the benchmark)
    dataset = "tiny"            # benchmark = "skeleton" (default), any name of
    profile = "small"           #   benchmarks.registry, or "module:Class" of your own
    objective = "eq4"
    per_recording = false       # true: one set per recording (the start-frame study)
    start_frame = false
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bonebench.errors import BonebenchError

__all__ = ["RunSpec", "Study", "StudyError", "load_study", "run_seed"]

_TOP_KEYS = {"name", "master_seed", "seeds", "budget", "optimizers", "optimizer_options", "sets"}
_SET_KEYS = {
    "name", "benchmark", "dataset", "profile", "data_seed", "objective", "start_frame",
    "per_recording", "recordings", "optimizers", "seeds", "budget", "benchmark_options",
}  # fmt: skip


class StudyError(BonebenchError, ValueError):
    """A study file is malformed, names an unknown optimizer or dataset, or does not match
    the results already on disk."""


def run_seed(master_seed: int, index: int) -> int:
    """Seed of run ``index``: the same for every set and optimizer (common random numbers),
    independent of how many seeds or optimizers the study lists."""
    seq = np.random.SeedSequence(master_seed, spawn_key=(index,))
    return int(seq.generate_state(1, dtype=np.uint32)[0] >> 1)


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs; written into its ``run.json`` and compared on resume."""

    study: str
    set_name: str
    optimizer: str
    seed_index: int
    seed: int
    budget: float
    benchmark: str = "skeleton"
    dataset: str | None = None
    profile: str = "default"
    data_seed: int = 0
    objective: str = "eq4"
    start_frame: bool = False
    recording: str | None = None  # one recording of the dataset (per_recording sets)
    optimizer_options: dict = field(default_factory=dict)
    benchmark_options: dict = field(default_factory=dict)

    @property
    def path(self) -> Path:
        """``<set>/<optimizer>/<seed index>`` under the study's results folder."""
        return Path(self.set_name) / self.optimizer / str(self.seed_index)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RunSpec:
        return cls(**d)

    def same_run(self, other: RunSpec) -> list[str]:
        """Fields in which ``other`` differs, ignoring the budget (which may grow: a run is
        then continued)."""
        a, b = self.as_dict(), other.as_dict()
        return [k for k in a if k != "budget" and a[k] != b[k]]


@dataclass(frozen=True)
class Study:
    name: str
    path: Path | None
    master_seed: int
    runs: tuple[RunSpec, ...]

    def recordings_needed(self) -> dict[tuple[str, str, int], None]:
        """(dataset, profile, data seed) of every skeleton run, in order, once each."""
        need = {}
        for r in self.runs:
            if r.benchmark == "skeleton" and r.dataset is not None:
                need[(r.dataset, r.profile, r.data_seed)] = None
        return need


def load_study(path: str | Path, name: str | None = None, master_seed: int | None = None) -> Study:
    """Read and check a study file; ``name`` overrides its ``name``, ``master_seed`` its
    ``master_seed`` (the same study with other run seeds, for a second look at a ranking)."""
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise StudyError(f"{path}: no such study file") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{path}: not valid TOML: {exc}") from None
    if master_seed is not None:
        raw["master_seed"] = master_seed
    return study_from_dict(raw, path=path, name=name)


def study_from_dict(raw: dict, path: Path | None = None, name: str | None = None) -> Study:
    where = str(path) if path is not None else "study"

    def fail(msg):
        raise StudyError(f"{where}: {msg}")

    unknown = sorted(set(raw) - _TOP_KEYS)
    if unknown:
        fail(f"unknown keys {unknown}; known: {sorted(_TOP_KEYS)}")
    name = name or raw.get("name") or (path.stem if path is not None else "study")
    master = _int(raw.get("master_seed", 0), "master_seed", fail)
    sets = raw.get("sets")
    if not sets or not isinstance(sets, list):
        fail("needs at least one [[sets]] table")
    options = raw.get("optimizer_options", {})
    if not isinstance(options, dict) or not all(isinstance(v, dict) for v in options.values()):
        fail("optimizer_options must be tables, e.g. [optimizer_options.tpe]")

    from benchmarks.registry import get_benchmark
    from optimizers.registry import get_optimizer
    from tracker.synthetic.datasets import DATASETS, PROFILES

    runs, seen = [], set()
    for k, s in enumerate(sets):
        at = f"sets[{k}]"
        if not isinstance(s, dict):
            fail(f"{at} must be a table")
        unknown = sorted(set(s) - _SET_KEYS)
        if unknown:
            fail(f"{at}: unknown keys {unknown}; known: {sorted(_SET_KEYS)}")
        bench = s.get("benchmark", "skeleton")
        try:
            get_benchmark(bench)
        except ValueError as exc:
            fail(f"{at}: {exc}")
        dataset = s.get("dataset")
        profile = s.get("profile", "default")
        own = bench == "skeleton" and dataset is None and "recordings" in s.get(
            "benchmark_options", {})  # fmt: skip
        if own:
            if not s["benchmark_options"].get("template"):
                fail(f"{at}: benchmark_options.recordings (your own files) needs "
                     "benchmark_options.template too")  # fmt: skip
            if s.get("per_recording", False):
                fail(f"{at}: per_recording needs a dataset; list one file per set instead")
        elif bench == "skeleton":
            if dataset not in DATASETS:
                fail(f"{at}: unknown dataset {dataset!r}; known: {', '.join(DATASETS)}")
            if profile not in PROFILES:
                fail(f"{at}: unknown profile {profile!r}; known: {', '.join(PROFILES)}")
        objective = s.get("objective", "eq4")
        if objective not in ("eq4", "eq3"):
            fail(f"{at}: objective must be 'eq4' or 'eq3', got {objective!r}")
        seeds = _int(s.get("seeds", raw.get("seeds", 10)), f"{at}.seeds", fail)
        budget = s.get("budget", raw.get("budget"))
        if not isinstance(budget, int | float) or isinstance(budget, bool) or budget <= 0:
            fail(f"{at}: budget must be a positive number of frames, got {budget!r}")
        opt_names = s.get("optimizers", raw.get("optimizers"))
        if not opt_names or not isinstance(opt_names, list):
            fail(f"{at}: needs a list of optimizers")
        for o in opt_names:
            try:
                get_optimizer(o)
            except ValueError as exc:
                fail(f"{at}: {exc}")
        set_name = s.get("name") or dataset or bench.rpartition(":")[2].lower()
        recordings = [None]
        if s.get("per_recording", False):
            if bench != "skeleton":
                fail(f"{at}: per_recording needs the skeleton benchmark")
            n = PROFILES[profile].recordings[dataset]
            chosen = s.get("recordings", list(range(n)))
            bad = [i for i in chosen if not (isinstance(i, int) and 0 <= i < n)]
            if bad:
                fail(f"{at}: recordings {bad} outside 0..{n - 1} for {dataset}/{profile}")
            recordings = [f"{dataset}_{i:02d}" for i in chosen]
        if s.get("start_frame", False) and recordings == [None] and not own:
            fail(f"{at}: start_frame = true needs per_recording = true (one recording per run)")
        for rec in recordings:
            label = set_name if rec is None else f"{set_name}-{rec.rsplit('_', 1)[-1]}"
            for o in opt_names:
                for i in range(seeds):
                    spec = RunSpec(
                        study=name, set_name=label, optimizer=o, seed_index=i,
                        seed=run_seed(master, i), budget=float(budget), benchmark=bench,
                        dataset=dataset, profile=profile,
                        data_seed=_int(s.get("data_seed", 0), f"{at}.data_seed", fail),
                        objective=objective, start_frame=bool(s.get("start_frame", False)),
                        recording=rec, optimizer_options=dict(options.get(o, {})),
                        benchmark_options=dict(s.get("benchmark_options", {})),
                    )  # fmt: skip
                    if spec.path in seen:
                        fail(f"two runs share the folder {spec.path}; give the sets distinct names")
                    seen.add(spec.path)
                    runs.append(spec)
    return Study(name=name, path=path, master_seed=master, runs=tuple(runs))


def _int(v, key, fail):
    if not isinstance(v, int) or isinstance(v, bool) or v < 0:
        fail(f"{key} must be a non-negative integer, got {v!r}")
    return v
