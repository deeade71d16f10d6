"""The tracker as a black box: a skeleton's bone parameters in, the Eq. 4 (or Eq. 3) loss
of tracking the recordings out (paper, Sections IV to VI).

Instances are recordings. The search box is 0.5 to 2 times the template's values for every
free parameter (paper, VI-A), on a linear scale as in the paper or, with ``log_scale=True``,
on a log scale (ConfigSpace's ``log=True``): a factor of 0.5 to 2 is symmetric in log, while
uniform sampling on the linear box has its median at 1.25 times the template.
With ``start_frame=True`` an integer start frame in [manual - 1000, manual + 500] joins
the space (paper, VI-B): ``start_frame`` for a single recording, ``start_frame:<recording>``
for each of several (an evaluation on one recording uses its own). Cost is the number of
frames tracked: deterministic, machine-independent, the budget axis.
"""

from __future__ import annotations

import math
from pathlib import Path

from ConfigSpace import ConfigurationSpace, Float, Integer

from benchmarks.base import Benchmark, ConfigurationError, Evaluation
from tracker.body.template import load_template
from tracker.io.recording import Recording, read_recording
from tracker.synthetic.simulate import DATASETS, PROFILES, simulate_recording
from tracker.tracking.track import track

__all__ = ["SkeletonBenchmark", "bone_space", "dataset_bone_space"]

START_BEFORE, START_AFTER = 1000, 500


class SkeletonBenchmark(Benchmark):
    """``SkeletonBenchmark("sheep")`` simulates the dataset's recordings (``profile``,
    ``seed``) in memory; ``recordings=`` takes files or a folder of ``.npz``/``.c3d`` instead
    (then ``template``, a built-in name or a file, must be given unless the files carry their
    true template). ``scale`` multiplies the template's lengths and widths first, so that
    the search box is centred on the subject's size; ``start_at`` fixes the start frame of
    every recording (default: each recording's manual start, else 0); ``log_scale`` puts the
    search box on a log scale (the name gains ``-log``). ``markerset`` (a built-in name such
    as ``dense`` or a marker-set file, ``docs/markersets.md``) tells the tracker which
    markers sit on which segment; a simulated dataset is then simulated with that set (the
    name gains ``-<set>``)."""

    # 2: the tracker restarts when it holds too few observations (issue 6); 3: gated
    # assignment, the half-turned fit and (at restarts) the held pose among the start fits;
    # 4: simulator version 4 (the sheep bends into turns smoothly) and the best start fit
    # tried moved down and up; 5: a marker moves to the bone across its nearer joint when
    # it keeps still in that bone's frame (tracker.kernels.markers.neighbour_moves); 6: and
    # to a bone no marker holds when it keeps its distance to their joint; 7: a frame's
    # f-hat is capped (fhat_cap), COV asks whether a tracked marker lies on a segment's
    # surface; 8: the start fits' rigid stage solves the root's six degrees of freedom alone,
    # each free-fit stage takes 15 iterations, not 25, the best fits of both facings are
    # refined, and the best of each is tracked for 1 s, the better one kept (facing_window;
    # docs/tracker-history.md); 9: after that second each marker moves to the segment whose
    # cylinder side its observations lay nearest (reattach_share)
    version = "9"

    def __init__(
        self,
        dataset: str = "sheep",
        objective: str = "eq4",
        start_frame: bool = False,
        profile: str = "default",
        seed: int = 0,
        recordings=None,
        template: str | None = None,
        scale: float = 1.0,
        start_at: int | None = None,
        log_scale: bool = False,
        markerset: str | None = None,
    ):
        if objective not in ("eq4", "eq3"):
            raise ValueError(f"objective must be 'eq4' or 'eq3', got {objective!r}")
        self.dataset, self.objective, self.profile, self.seed = dataset, objective, profile, seed
        self.markerset_name = markerset
        self.recordings = self._recordings(dataset, profile, seed, recordings, markerset)
        truth = self.recordings[0].truth
        name = template or (truth.template if truth is not None else None)
        if name is None and dataset in DATASETS:
            name = DATASETS[dataset].template
        if name is None:
            raise ValueError("recordings without a true template need template=...")
        self.template = load_template(name)
        if scale != 1.0:
            from tracker.body.template_file import scale_template

            self.template = scale_template(self.template, scale)
        self.markerset = None
        if markerset is not None:
            from tracker.body.markerset import load_markerset

            self.markerset = load_markerset(markerset, self.template)
        self.scale, self.start_frame, self.start_at = scale, start_frame, start_at
        self.log_scale = bool(log_scale)
        if start_frame and start_at is not None:
            raise ValueError("start_frame=True optimizes the start frame; start_at fixes it")
        if start_at is not None:
            for r in self.recordings:
                if not 0 <= start_at < r.n_frames:
                    raise ValueError(f"{r.name}: start frame {start_at} outside "
                                     f"0..{r.n_frames - 1}")  # fmt: skip
        self.name = (f"skeleton-{dataset}-{objective}" + ("-start" if start_frame else "")
                     + ("-log" if self.log_scale else "")
                     + (f"-{self.markerset.name}" if self.markerset else ""))  # fmt: skip
        self._by_name = {r.name: r for r in self.recordings}

    @staticmethod
    def _recordings(dataset, profile, seed, recordings, markerset=None) -> list[Recording]:
        if recordings is None:
            if dataset not in DATASETS:
                raise ValueError(f"unknown dataset {dataset!r}; known: {', '.join(DATASETS)}")
            n = PROFILES[profile].recordings[dataset]
            return [simulate_recording(dataset, i, profile, seed, markerset=markerset)
                    for i in range(n)]  # fmt: skip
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
        _check_compatible(out)
        return out

    @property
    def instances(self):
        return tuple(r.name for r in self.recordings)

    def _manual(self, rec: Recording) -> int:
        manual = rec.truth.manual_start_frame if rec.truth is not None else None
        return manual or 0

    def start_parameter(self, instance: str) -> str:
        """Name of the start-frame parameter of recording ``instance``."""
        return "start_frame" if len(self.recordings) == 1 else f"start_frame:{instance}"

    def _space(self):
        params = list(bone_space(self.template, self.log_scale).values())
        if self.start_frame:
            for rec in self.recordings:
                manual = self._manual(rec)
                lo = max(0, manual - START_BEFORE)
                hi = max(lo, min(rec.n_frames - 1, manual + START_AFTER))
                params.append(Integer(self.start_parameter(rec.name), (lo, hi), default=manual))
        return ConfigurationSpace(space=params)

    def _fidelity_space(self):
        """``frames``: the share of each recording's scored frame range tracked, from its
        start (the tracker works frame by frame, so a prefix is scored exactly as it is in
        the full recording); ``instances``: how many of the recordings (the first ones).
        The cost stays the frames tracked."""
        params = [Float("frames", (0.05, 1.0), default=1.0)]
        if len(self.recordings) > 1:
            n = len(self.recordings)
            params.append(Integer("instances", (1, n), default=n))
        return ConfigurationSpace(space=params)

    def _evaluate(self, values, instance, seed, fidelity=None):
        b = [values[n] for n in self.template.parameter_names]
        try:
            skeleton = self.template.skeleton(b)
        except ValueError as exc:
            raise ConfigurationError(f"{self.name}: {exc}") from None
        rec = self._by_name[instance]
        start = self._start(values, rec)
        frame_range = None
        if fidelity and fidelity.get("frames", 1.0) < 1.0:
            first = min(self._manual(rec), rec.n_frames - 1)
            end = self._prefix_end(rec, fidelity["frames"], start)
            rec, frame_range = rec.head(end), (first, end)
        result = track(rec, skeleton, start_frame=start, objective=self.objective,
                       frame_range=frame_range, markerset=self.markerset)  # fmt: skip
        info = {
            **{f"mean_{k}": v for k, v in result.components.items()},
            "frames": result.frames_tracked,
            "start_frame": result.start_frame,
            "tracker_cpu_time": result.cpu_time,
            **result.truth,
        }
        return Evaluation(result.loss, float(result.frames_tracked), info)

    def _start(self, values, rec: Recording) -> int:
        """The frame tracking ``rec`` starts at: the configuration's start frame, else
        ``start_at``, else the manual one."""
        start = values.get(self.start_parameter(rec.name), self.start_at)
        return self._manual(rec) if start is None else int(start)

    def _prefix_end(self, rec: Recording, share: float, start: int) -> int:
        """End of the scored range's first ``share`` (the ``frames`` fidelity), past the
        start frame."""
        first = min(self._manual(rec), rec.n_frames - 1)
        end = first + max(1, math.ceil(share * (rec.n_frames - first)))
        return max(end, start + 1)

    def _nominal_cost(self, config, instance, fidelity):
        """The frames from the start frame to the end (of the ``frames`` fidelity's prefix):
        what tracking would have covered (a start frame that is no frame of the recording
        counts as the manual one)."""
        rec = self._by_name[instance]
        try:
            start = self._start(config, rec)
        except (TypeError, ValueError):
            start = self._manual(rec)
        if not 0 <= start < rec.n_frames:
            start = self._manual(rec)
        end = rec.n_frames
        if fidelity.get("frames", 1.0) < 1.0:
            end = self._prefix_end(rec, fidelity["frames"], start)
        return float(end - start)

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
            "sources": {r.name: r.meta.get("source") for r in self.recordings},
            "scale": self.scale,
            "start_at": self.start_at,
            "log_scale": self.log_scale,
        }


def bone_space(template, log_scale: bool = False) -> ConfigurationSpace:
    """The search box of a template's bone parameters: 0.5 to 2 times each default value
    (paper, VI-A), on a linear or a log scale."""
    defaults = template.default_parameters()
    return ConfigurationSpace(space=[
        Float(n, (0.5 * v, 2.0 * v), default=float(v), log=log_scale)
        for n, v in zip(template.parameter_names, defaults, strict=True)
    ])  # fmt: skip


def dataset_bone_space(dataset: str, template: str | None = None, scale: float = 1.0,
                       log_scale: bool = False) -> ConfigurationSpace:  # fmt: skip
    """The search box of the benchmark of a simulated ``dataset`` (its own template, or
    ``template``, times ``scale``), without simulating its recordings."""
    tpl = load_template(template or DATASETS[dataset].template)
    if scale != 1.0:
        from tracker.body.template_file import scale_template

        tpl = scale_template(tpl, scale)
    return bone_space(tpl, log_scale)


def _check_compatible(recordings: list[Recording]) -> None:
    """One benchmark's recordings need distinct names (they are its instances) and one
    frame rate: the tracker's gates and the per-frame loss both depend on it. (Units do not
    matter: every reader converts to metres.)"""
    names: dict[str, str] = {}
    rates: dict[float, str] = {}
    for r in recordings:
        where = r.meta.get("source") or r.name
        if r.name in names:
            raise ValueError(f"{where} and {names[r.name]}: two recordings named {r.name!r}; "
                             "rename one (recordings are told apart by name)")  # fmt: skip
        names[r.name] = where
        rates.setdefault(r.rate, where)
    if len(rates) > 1:
        listed = ", ".join(f"{w} at {rate:g} Hz" for rate, w in rates.items())
        raise ValueError(f"recordings of different frame rates in one benchmark ({listed}); "
                         "resample them to one rate or fit them separately")  # fmt: skip
