"""Every tuning constant of the tracker, in one validated settings object.

:class:`TrackerSettings` holds them all, each with its unit and why; the defaults are what
every benchmark uses. Construction checks each against the declarative table
:data:`RANGES` and fails with ``TrackerSettings: <parameter> must be in <range>, got
<value>``. The compiled kernels read the values they need from
:class:`~tracker.tracking.records.KernelSettings` (:func:`kernel_settings`).

Not here: the weights alpha of Eq. 4 (:data:`tracker.tracking.track.ALPHA`) are a constant
of the loss, not of the tracker, and numerical guards (1e-12, 1e-300) are no tuning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from tracker.tracking.records import KernelSettings, PoseSolve

__all__ = [
    "RANGES",
    "REFERENCE_RATE",
    "Range",
    "TrackerSettings",
    "confirm_hits",
    "in_frames",
    "kernel_settings",
    "per_frame",
]


@dataclass(frozen=True)
class TrackerSettings:
    """Tuning of the tracker; the defaults are what every benchmark uses."""

    # --- association (Meyer et al. 2014) ---
    gate: float = 0.05  # m, an observation farther from every prediction stays unlabeled
    reacquire_gate: float = 0.12  # m, the same for markers lost for more than a frame
    reacquire_time: float = 0.01  # s unseen after which a marker gets the wider gate
    min_pairs: int = 3  # pairs below which a frame holds still and counts as lost
    # --- the per-frame pose solve (Eq. 3) ---
    n_iter: int = 2  # Gauss-Newton iterations per frame
    damping: float = 1e-4  # keeps unobserved joints where they were
    huber: float = 0.02  # m, residuals beyond this weigh less in the pose solve
    limit_weight: float = 10.0  # weight of l(C_t), per rad^2 outside the limits
    max_shift: float = 0.1  # m per step for the root: linearisation holds only so far
    max_turn: float = 0.3  # rad per step for any body, for the same reason
    lm_attempts: int = 5  # tries per iteration, damping growing, before giving up
    lm_damping_down: float = 4.0  # damping divided by this after an accepted step
    lm_damping_up: float = 10.0  # damping multiplied by this after a rejected step
    # --- markers (Schubert et al. 2015) ---
    # rates are per frame at REFERENCE_RATE (100 Hz); at another rate the same time
    # constant holds (kernel_settings)
    offset_rate: float = 0.05  # how fast a marker's offset follows the skin
    tentative_rate: float = 0.5  # the same for a tentative marker: its first put-on is rough
    max_slide: float = 0.08  # m, how far an offset may slide from where it was put on
    skin_pull: float = 0.05  # per frame, share of a marker's way back onto its cylinder
    surface_tolerance: float = 0.025  # m from a cylinder surface to attach a new marker
    clearance: float = 0.03  # m from any labeled point for a point to become a marker
    confirm_time: float = 0.03  # s: a new marker counts once it has been seen this long
    tentative_time: float = 0.05  # s unseen after which a tentative marker is dropped
    attach_memory: float = 1.0  # s a segment stays covered after its marker was seen
    recycle_time: float = 2.0  # s lost after which a marker may give its slot to a new one
    switch_margin: float = 0.01  # m a segment must fit better by, to take a marker
    switch_time: float = 0.5  # s it must keep fitting better
    rigid_ratio: float = 0.25  # a marker moves to the bone across its nearer joint when
    rigid_time: float = 0.5  # it moves this much less in that bone's frame, over this long (s)
    rigid_floor: float = 0.005  # m rms: a marker moving less in its own bone's frame stays
    functional_floor: float = 0.003  # m rms, and the share of that its distance to the joint
    functional_ratio: float = 0.1  # may change (mean squares), against a bone no marker holds
    extra_markers: int = 20  # marker slots beyond the template's marker count
    # --- pulling limbs towards unlabeled points ---
    refit_interval: float = 0.1  # s between pulls of limbs towards unlabeled points
    refit_iterations: int = 4  # Levenberg-Marquardt iterations of that pull
    cloud_weight: float = 1.0  # weight of unlabeled points' cylinder distance in that pull
    refit_reach: float = 0.08  # m from a cylinder surface for an unlabeled point to pull
    # --- scoring (Eq. 7) ---
    cy_cap: float = 0.1  # m, CY terms are capped at cy_cap^2 (a far ghost is one miss)
    fhat_cap: float = 0.1  # m^2, a frame's f-hat is capped at this: one bad frame is one
    # miss, not the recording (40 markers each at the gate, 5 cm, sum to 0.1)
    # --- losing the body and starting again ---
    lost_time: float = 0.1  # s without min_pairs pairs before the body counts as lost
    restart_share: float = 0.5  # share of the template's markers needed to start again
    soft_lost_share: float = 0.8  # labeled share of observations (at most the template's
    # marker count) below which a frame is bad
    soft_lost_time: float = 0.25  # s of bad frames in a row after which the tracker restarts
    soft_lost_backoff: int = 2  # the wait grows by this after each such restart
    # --- the start-frame fit (Eq. 6; tracker.tracking.initialize) ---
    n_headings: int = 8  # rigid fits from this many headings: the cost has many minima
    coarse_iterations: int = 15  # iterations of each rigid fit (joints held at rest)
    fine_iterations: int = 15  # iterations of each stage of a free fit (more buy nothing:
    # over 208 start clouds, 25 and 40 found the same cost as 15 on average)
    n_refined: int = 3  # best rigid fits set free
    robust_scale: float = 0.03  # m: points farther than this from every surface count less
    rigid_scale: int = 3  # rigid fits use this times robust_scale: wider basin first,
    coarse_scale: int = 2  # then free fits this times it, then robust_scale itself,
    guess_scale: int = 5  # and a held pose is first fitted at this times it
    start_damping: float = 1e-6  # damping of the start fits (the cloud fixes the pose)
    prior_weight: float = 1e-3  # pull of every joint towards rest, per rad^2
    start_max_step: float = 0.3  # largest step component of a start fit (m or rad)
    shift: float = 0.08  # m: the best fit is tried this much lower and higher too,
    shift_gain: float = 0.5  # and kept when that at least halves its cost
    attach_tolerance: float = 1.5  # times surface_tolerance: how far a start point may be
    facing_window: float = 1.0  # s: at the start the best fit of each facing is tracked
    # this long, and the one that tracks better (Eq. 4's frame score) goes on; 0: the best
    # fit of the start frame alone
    reattach_share: float = 0.6  # after the facing window a marker moves to the segment
    # whose cylinder side at least this share of its window observations lay nearest
    # (tracker.kernels.markers.reattach_by_side; version 9); 0: never (version 8)
    reattach_seen: float = 0.2  # s: seen at least this long in the window to be moved

    def __post_init__(self):
        for f in fields(self):
            RANGES[f.name].check(f.name, getattr(self, f.name))


@dataclass(frozen=True)
class Range:
    """Allowed values of one setting: from ``lo`` to ``hi`` (``inf`` for none), each end
    closed or open; ``integer`` ones must be ints."""

    lo: float
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def __str__(self) -> str:
        lo = "(" if self.lo_open else "["
        hi = ")" if self.hi_open or self.hi == math.inf else "]"
        text = f"{lo}{self.lo:g}, {self.hi:g}{hi}"
        return f"integers in {text}" if self.integer else text

    def check(self, name: str, value) -> None:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        ok = number and (not self.integer or isinstance(value, int))
        ok = ok and (self.lo < value if self.lo_open else self.lo <= value)
        ok = ok and (value < self.hi if self.hi_open or self.hi == math.inf else value <= self.hi)
        if not ok:
            raise ValueError(f"TrackerSettings: {name} must be in {self}, got {value!r}")


_POSITIVE = Range(0.0, lo_open=True)
_NON_NEGATIVE = Range(0.0)
_SHARE = Range(0.0, 1.0)  # a share or a rate, 0 to 1
_COUNT = Range(1, integer=True)  # a count of frames, iterations, tries
_FACTOR = Range(1.0, lo_open=True)  # a factor that must grow (or, dividing, shrink)

RANGES: dict[str, Range] = {
    "gate": _POSITIVE,
    "reacquire_gate": _POSITIVE,
    "reacquire_time": _NON_NEGATIVE,
    "min_pairs": _COUNT,
    "n_iter": Range(0, integer=True),
    "damping": _POSITIVE,
    "huber": _NON_NEGATIVE,  # 0: plain least squares
    "limit_weight": _NON_NEGATIVE,
    "max_shift": _POSITIVE,
    "max_turn": _POSITIVE,
    "lm_attempts": _COUNT,
    "lm_damping_down": _FACTOR,
    "lm_damping_up": _FACTOR,
    "offset_rate": _SHARE,
    "tentative_rate": _SHARE,
    "max_slide": _NON_NEGATIVE,
    "skin_pull": _SHARE,
    "surface_tolerance": _POSITIVE,
    "clearance": _NON_NEGATIVE,
    "confirm_time": _NON_NEGATIVE,
    "tentative_time": _NON_NEGATIVE,
    "attach_memory": _POSITIVE,
    "recycle_time": _NON_NEGATIVE,
    "switch_margin": _NON_NEGATIVE,
    "switch_time": _POSITIVE,
    "rigid_ratio": Range(0.0, 1.0, lo_open=True),
    "rigid_time": _POSITIVE,
    "rigid_floor": _NON_NEGATIVE,
    "functional_floor": _NON_NEGATIVE,
    "functional_ratio": Range(0.0, 1.0, lo_open=True),
    "extra_markers": Range(0, integer=True),
    "refit_interval": _POSITIVE,
    "refit_iterations": Range(0, integer=True),
    "cloud_weight": _NON_NEGATIVE,
    "refit_reach": _NON_NEGATIVE,
    "cy_cap": _POSITIVE,
    "fhat_cap": _POSITIVE,
    "lost_time": _POSITIVE,
    "restart_share": _SHARE,
    "soft_lost_share": _SHARE,
    "soft_lost_time": _POSITIVE,
    "soft_lost_backoff": _COUNT,
    "n_headings": _COUNT,
    "coarse_iterations": Range(0, integer=True),
    "fine_iterations": Range(0, integer=True),
    "n_refined": _COUNT,
    "robust_scale": _POSITIVE,
    "rigid_scale": Range(0, lo_open=True, integer=True),
    "coarse_scale": Range(0, lo_open=True, integer=True),
    "guess_scale": Range(0, lo_open=True, integer=True),
    "start_damping": _POSITIVE,
    "prior_weight": _NON_NEGATIVE,
    "start_max_step": _POSITIVE,
    "shift": _NON_NEGATIVE,
    "shift_gain": Range(0.0, 1.0, lo_open=True),
    "facing_window": _NON_NEGATIVE,
    "reattach_share": _SHARE,
    "reattach_seen": _NON_NEGATIVE,
    "attach_tolerance": _POSITIVE,
}


REFERENCE_RATE = 100.0  # Hz: the rates per frame hold at this frame rate (the simulator's)


def in_frames(seconds: float, rate: float, at_least: int = 0) -> int:
    """A time in frames at ``rate`` Hz (nearest whole frame, at least ``at_least``)."""
    return max(at_least, int(round(seconds * rate)))


def per_frame(share: float, rate: float) -> float:
    """A per-frame rate at REFERENCE_RATE as the rate per frame at ``rate`` Hz with the same
    time constant: 1 - (1 - share)^(REFERENCE_RATE / rate). Exactly ``share`` at 100 Hz."""
    if rate == REFERENCE_RATE or share in (0.0, 1.0):
        return share
    return 1.0 - (1.0 - share) ** (REFERENCE_RATE / rate)


def kernel_settings(cfg: TrackerSettings, rate: float, oracle: bool = False) -> KernelSettings:
    """What the per-frame kernels read, for a recording at ``rate`` Hz: times as frames, rates
    per frame at that rate (:func:`per_frame`), and the two pose solves (per frame, and the
    pull towards unlabeled points); ``oracle``: associate by the true labels. Gates and
    windows are set in seconds and metres, so a 60-Hz or a 240-Hz recording is tracked
    with the same time constants as a 100-Hz one."""

    def solve(n_iter, cloud_weight, scale):
        return PoseSolve(
            n_iter=n_iter, damping=cfg.damping, huber=cfg.huber, limit_weight=cfg.limit_weight,
            cloud_weight=cloud_weight, scale=scale, max_shift=cfg.max_shift,
            max_turn=cfg.max_turn, attempts=cfg.lm_attempts, damping_down=cfg.lm_damping_down,
            damping_up=cfg.lm_damping_up,
        )  # fmt: skip

    derived = {
        "memory": in_frames(cfg.attach_memory, rate, 1),
        "recycle": int(cfg.recycle_time * rate),
        "reacquire_after": in_frames(cfg.reacquire_time, rate),
        "confirm_hits": confirm_hits(cfg, rate),
        "tentative_frames": in_frames(cfg.tentative_time, rate),
        "switch_frames": in_frames(cfg.switch_time, rate, 1),
        "rigid_frames": in_frames(cfg.rigid_time, rate, 1),
        "refit_every": in_frames(cfg.refit_interval, rate, 1),
        "offset_rate": per_frame(cfg.offset_rate, rate),
        "tentative_rate": per_frame(cfg.tentative_rate, rate),
        "skin_pull": per_frame(cfg.skin_pull, rate),
        "solve": solve(cfg.n_iter, 0.0, 1.0),  # no unlabeled points in the per-frame solve
        "refit": solve(cfg.refit_iterations, cfg.cloud_weight, cfg.robust_scale),
        "oracle": bool(oracle),
    }
    own = {n: getattr(cfg, n) for n in KernelSettings._fields if n not in derived}
    return KernelSettings(**own, **derived)


def confirm_hits(cfg: TrackerSettings, rate: float) -> int:
    """Sightings after which a new marker counts (``confirm_time`` at ``rate``, at least 1)."""
    return in_frames(cfg.confirm_time, rate, 1)
