"""Validation of incumbents (issue 5, item 2): SMAC's incumbent may have been seen on only
some recordings, so every incumbent is scored on every recording of its run set before it
enters a curve or a table. Losses already in the traces are reused; what is missing is
tracked once, on a process pool, and appended to ``<results>/validation.jsonl``, so a
second analysis tracks nothing.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from runner.study import RunSpec
from runner.trace import TraceWriter, read_trace

__all__ = ["Validator", "benchmark_key", "reference_configs"]


def benchmark_key(spec: RunSpec) -> str:
    """What makes two runs' objectives the same function (the optimizer and seed do not)."""
    fields = ("benchmark", "dataset", "profile", "data_seed", "objective", "start_frame",
              "recording", "benchmark_options")  # fmt: skip
    return json.dumps({f: getattr(spec, f) for f in fields}, sort_keys=True)


def _config_key(config: dict) -> str:
    return json.dumps(config, sort_keys=True)


_WORKER_BENCHMARKS: dict = {}
_BROKEN_POOL = (
    "the validation workers died before answering. They are started fresh (multiprocessing "
    "'spawn') and import the calling script again: a script that validates or analyzes must "
    'keep its top-level code under `if __name__ == "__main__":`. The {done} evaluations '
    "finished so far are kept in {path}"
)


def _evaluate(root: str, spec_dict: dict, config: dict, instance: str) -> tuple[float, dict]:
    """In a pool worker: one (configuration, recording) evaluation, benchmarks cached."""
    from runner.execute import make_benchmark

    spec = RunSpec.from_dict(spec_dict)
    key = benchmark_key(spec)
    if key not in _WORKER_BENCHMARKS:
        _WORKER_BENCHMARKS[key] = make_benchmark(spec, Path(root))
    ev = _WORKER_BENCHMARKS[key].evaluate(config, instance=instance)
    return ev.loss, ev.info


class Validator:
    """``need(spec, config)`` for everything to score, ``run()``, then ``loss(spec, config)``
    (mean over the set's recordings, Eq. 12) and ``losses(spec, config)`` (per recording)."""

    def __init__(self, root: str | Path, workers: int | None = None):
        self.root = Path(root)
        self.cache_path = self.root / "validation.jsonl"
        self.workers = workers or os.cpu_count() or 1
        self.known: dict[tuple[str, str, str], float] = {}  # (benchmark, config, instance)
        self.instances: dict[str, tuple[str, ...]] = {}
        self.specs: dict[str, RunSpec] = {}
        self.pending: dict[tuple[str, str, str], dict] = {}
        self.tracked = 0  # evaluations this validator ran itself
        for r in read_trace(self.cache_path):
            self.known[(r["benchmark"], r["config_key"], r["instance"])] = r["loss"]

    # ----- what is known already ------------------------------------------------------------
    def learn(self, spec: RunSpec, instances, records: list[dict]) -> None:
        """Per-recording losses that a run's trace holds already."""
        key = benchmark_key(spec)
        self.instances[key] = tuple(instances)
        self.specs.setdefault(key, spec)
        for r in records:
            if r["status"] != "ok":
                continue
            ck = _config_key(r["config"])
            if r["instance"] is not None:
                self.known[(key, ck, r["instance"])] = r["loss"]
            elif "instances" in r["info"]:
                for name, per in r["info"]["instances"].items():
                    self.known[(key, ck, name)] = per["loss"]
            elif len(instances) == 1:
                self.known[(key, ck, instances[0])] = r["loss"]

    def need(self, spec: RunSpec, config: dict) -> None:
        key = benchmark_key(spec)
        ck = _config_key(config)
        for inst in self.instances[key]:
            if (key, ck, inst) not in self.known:
                self.pending[(key, ck, inst)] = config

    # ----- tracking what is missing ---------------------------------------------------------
    def run(self, progress: bool = True) -> int:
        """Evaluate every pending (configuration, recording); returns how many."""
        todo = list(self.pending.items())
        self.pending.clear()
        if not todo:
            return 0
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(todo), desc="validate", unit="eval")
        ctx = get_context("spawn")  # fresh interpreters: numba and BLAS behave as in a run
        with ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx) as pool, \
                TraceWriter(self.cache_path) as cache:  # fmt: skip
            futures = {
                pool.submit(_evaluate, str(self.root), self.specs[key].as_dict(), cfg, inst):
                (key, ck, inst)
                for (key, ck, inst), cfg in todo
            }  # fmt: skip
            for fut in as_completed(futures):
                key, ck, inst = futures[fut]
                try:
                    loss, _ = fut.result()
                except BrokenProcessPool as exc:
                    raise RuntimeError(
                        _BROKEN_POOL.format(done=self.tracked, path=self.cache_path)
                    ) from exc
                self.known[(key, ck, inst)] = loss
                cache.append({"benchmark": key, "config_key": ck, "instance": inst,
                              "loss": loss})  # fmt: skip
                self.tracked += 1
                if bar is not None:
                    bar.update()
        if bar is not None:
            bar.close()
        return len(todo)

    # ----- answers -----------------------------------------------------------------------
    def losses(self, spec: RunSpec, config: dict) -> dict[str, float]:
        key, ck = benchmark_key(spec), _config_key(config)
        missing = [i for i in self.instances[key] if (key, ck, i) not in self.known]
        if missing:
            raise KeyError(f"{spec.set_name}: not validated on {missing}; call need() and run()")
        return {i: self.known[(key, ck, i)] for i in self.instances[key]}

    def loss(self, spec: RunSpec, config: dict) -> float:
        return float(np.mean(list(self.losses(spec, config).values())))


def reference_configs(spec: RunSpec, root: str | Path) -> dict[str, dict]:
    """The skeletons every curve is compared with, as configurations of ``spec``'s space:
    ``ground truth`` and, where the template has one, ``manual guess``; for a start-frame
    set both start at the manual frame, and ``ground truth from the first frame`` starts
    at the lowest start frame of the space (the paper's "first frame", Fig. 4)."""
    from runner.execute import make_benchmark

    bench = make_benchmark(spec, Path(root))
    if not hasattr(bench, "template"):
        return {}
    tpl = bench.template
    truth = bench.recordings[0].truth
    out = {}
    true_skeleton = truth.skeleton() if truth is not None else None
    if true_skeleton is not None:
        out["ground truth"] = tpl.parameter_dict(tpl.parameters_of(true_skeleton))
    manual = tpl.manual_guess_parameters()
    if manual is not None:
        out["manual guess"] = tpl.parameter_dict(manual)
    out = {k: {n: float(v) for n, v in c.items()} for k, c in out.items()}
    if spec.start_frame:
        hp = bench.configuration_space()["start_frame"]
        for c in out.values():
            c["start_frame"] = int(hp.default_value)
        if "ground truth" in out:
            out["ground truth from the first frame"] = {**out["ground truth"],
                                                        "start_frame": int(hp.lower)}  # fmt: skip
    return {k: c for k, c in out.items() if _inside(bench, c)}


def _inside(bench, config) -> bool:
    """Whether ``config`` lies in the benchmark's box (a truth outside it is not scored)."""
    from benchmarks.base import ConfigurationError

    try:
        bench.check_configuration(config)
    except ConfigurationError:
        return False
    return True
