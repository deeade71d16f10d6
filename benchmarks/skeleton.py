"""The tracker as a black box: a skeleton's bone parameters in, the Eq. 4 (or Eq. 3) loss
of tracking the recordings out (paper, Sections IV to VI).

Instances are recordings. The search box is 0.5 to 2 times the template's values for every
free parameter (paper, VI-A). With ``start_frame=True`` and a single recording, an integer
start frame in [manual - 1000, manual + 500] joins the space (paper, VI-B). Cost is the
number of frames tracked: deterministic, machine-independent, the budget axis.
"""

from __future__ import annotations

from pathlib import Path

from ConfigSpace import ConfigurationSpace, Float, Integer

from benchmarks.base import Benchmark, ConfigurationError, Evaluation
from tracker.recording import Recording, read_recording
from tracker.simulate import DATASETS, PROFILES, simulate_recording
from tracker.template import load_template
from tracker.track import track

__all__ = ["SkeletonBenchmark"]

START_BEFORE, START_AFTER = 1000, 500


class SkeletonBenchmark(Benchmark):
    """``SkeletonBenchmark("sheep")`` simulates the dataset's recordings (``profile``,
    ``seed``) in memory; ``recordings=`` takes files or a folder of ``.npz``/``.c3d`` instead
    (then ``template`` must be given unless the files carry their true template)."""

    version = "1"

    def __init__(
        self,
        dataset: str = "sheep",
        objective: str = "eq4",
        start_frame: bool = False,
        profile: str = "default",
        seed: int = 0,
        recordings=None,
        template: str | None = None,
    ):
        if objective not in ("eq4", "eq3"):
            raise ValueError(f"objective must be 'eq4' or 'eq3', got {objective!r}")
        self.dataset, self.objective, self.profile, self.seed = dataset, objective, profile, seed
        self.recordings = self._recordings(dataset, profile, seed, recordings)
        truth = self.recordings[0].truth
        name = template or (truth.template if truth is not None else None)
        if name is None and dataset in DATASETS:
            name = DATASETS[dataset].template
        if name is None:
            raise ValueError("recordings without a true template need template=...")
        self.template = load_template(name)
        self.start_frame = start_frame
        if start_frame and len(self.recordings) != 1:
            raise ValueError(
                f"start_frame=True optimizes one recording's start; got {len(self.recordings)}"
            )
        self.name = f"skeleton-{dataset}-{objective}" + ("-start" if start_frame else "")
        self._by_name = {r.name: r for r in self.recordings}

    @staticmethod
    def _recordings(dataset, profile, seed, recordings) -> list[Recording]:
        if recordings is None:
            if dataset not in DATASETS:
                raise ValueError(f"unknown dataset {dataset!r}; known: {', '.join(DATASETS)}")
            n = PROFILES[profile].recordings[dataset]
            return [simulate_recording(dataset, i, profile, seed) for i in range(n)]
        if isinstance(recordings, str | Path):
            folder = Path(recordings)
            files = (
                sorted([*folder.glob("*.npz"), *folder.glob("*.c3d")])
                if folder.is_dir()
                else [folder]
            )
            recordings = files
        out = [r if isinstance(r, Recording) else read_recording(r) for r in recordings]
        if not out:
            raise ValueError(f"no recordings found in {recordings}")
        return out

    @property
    def instances(self):
        return tuple(r.name for r in self.recordings)

    def _manual(self, rec: Recording) -> int:
        manual = rec.truth.manual_start_frame if rec.truth is not None else None
        return manual or 0

    def _space(self):
        defaults = self.template.default_parameters()
        params = [
            Float(n, (0.5 * v, 2.0 * v), default=float(v))
            for n, v in zip(self.template.parameter_names, defaults, strict=True)
        ]
        if self.start_frame:
            rec = self.recordings[0]
            manual = self._manual(rec)
            lo, hi = max(0, manual - START_BEFORE), min(rec.n_frames - 1, manual + START_AFTER)
            params.append(Integer("start_frame", (lo, hi), default=manual))
        return ConfigurationSpace(space=params)

    def _evaluate(self, values, instance, seed):
        b = [values[n] for n in self.template.parameter_names]
        try:
            skeleton = self.template.skeleton(b)
        except ValueError as exc:
            raise ConfigurationError(f"{self.name}: {exc}") from None
        rec = self._by_name[instance]
        start = values.get("start_frame")
        result = track(rec, skeleton, start_frame=start, objective=self.objective)
        info = {
            **{f"mean_{k}": v for k, v in result.components.items()},
            "frames": result.frames_tracked,
            "start_frame": result.start_frame,
            "tracker_cpu_time": result.cpu_time,
            **result.truth,
        }
        return Evaluation(result.loss, float(result.frames_tracked), info)

    def nominal_cost(self, instance):
        return float(self._by_name[instance].n_frames)

    @property
    def meta(self):
        return {
            **super().meta,
            "dataset": self.dataset,
            "objective": self.objective,
            "template": self.template.name,
            "profile": self.profile,
            "seed": self.seed,
            "frames": {r.name: r.n_frames for r in self.recordings},
        }
