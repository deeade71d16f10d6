"""The skeleton tracker for unlabeled markers, and the loss of a skeleton (Eq. 3, Eq. 4).

For bone parameters B (a :class:`~tracker.body.template.Skeleton`) the tracker:

1. fits the skeleton into the unlabeled cloud of the start frame and attaches every point
   that lies on a muscle cylinder to that segment as a marker (after Schubert et al. 2015;
   :mod:`tracker.tracking.initialize`); round cylinders hardly tell front from back in one
   frame, so the best fit of each facing is tracked for a second (``facing_window``) and
   the one that tracks better by Eq. 4's frame score goes on;
2. per frame (after Meyer et al. 2014): predicts every marker from the configuration
   extrapolated at constant velocity, associates observations to markers with the Hungarian
   method and a gating distance (leaving a point or a marker unpaired costs the gate
   squared, so an observation too far from every prediction stays unlabeled and no pair
   beyond the gate displaces one within it; markers lost for a while get a second, wider
   chance), solves C_t by Levenberg-Marquardt on the squared marker residuals plus the
   joint-limit cost l(C_t) (Eq. 3's f-hat), lets each marker's offset follow the skin,
   moves a marker to another segment when that one keeps explaining it better, pulls limbs
   towards unlabeled points near the body so that their markers are re-acquired, makes new
   markers from points that keep appearing on a cylinder surface, and starts again when
   the body was lost (the pose it held competes with the fresh fits);
3. scores every frame with f-hat, CY (Eq. 7), UO (share of unlabeled observations) and COV
   (share of the segments that carry markers with no marker seen in the last second), and
   averages over a fixed frame range: Eq. 4 is alpha . F, Eq. 3 is f-hat alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from tracker.body.model import SkeletonArrays, marker_limit
from tracker.body.template import Skeleton
from tracker.io.recording import Recording
from tracker.kernels.clock import PHASES
from tracker.kernels.frame import track_frames
from tracker.kernels.kinematics import forward_kinematics
from tracker.kernels.markers import CONFIRMED, on_skin, reattach_by_side
from tracker.tracking.initialize import facings, initialize
from tracker.tracking.records import Buffers, Frames, MarkerState, Motion, RestartRule, new_markers
from tracker.tracking.settings import TrackerSettings, confirm_hits, in_frames, kernel_settings

__all__ = ["ALPHA", "TrackResult", "TrackerSettings", "save_result", "track"]

# Weights of Eq. 4 over (f-hat, CY, UO, COV), set once for all bodies; see README
# ("Choosing alpha") for how. A constant of the loss, not a tuning of the tracker, so not
# in TrackerSettings (tracker.tracking.settings).
ALPHA = (1.0, 0.14, 0.05, 0.06)
OBJECTIVES = ("eq4", "eq3")
TERMS = ("fhat", "cy", "uo", "cov")


@dataclass
class TrackResult:
    """What :func:`track` returns. Per-frame arrays cover the whole recording; frames not
    tracked (before the start frame) hold NaN configurations."""

    root: np.ndarray  # (T, 3)
    quaternions: np.ndarray  # (T, n_bodies, 4)
    identities: np.ndarray  # (N,) marker id per observation, -1 unlabeled
    # (N,) the segment the labeling marker sat on in that frame (int16), -1 unlabeled: a
    # marker the tracker attached to the wrong bone shows here (bench labeling)
    segments: np.ndarray
    terms: dict[str, np.ndarray]  # per-frame f-hat, CY, UO, COV over the scored range
    loss: float
    components: dict[str, float]  # mean of each term over the scored range
    objective: str
    alpha: tuple[float, ...]
    start_frame: int
    frame_range: tuple[int, int]
    frames_tracked: int
    cpu_time: float
    n_markers: int
    reinitializations: int
    restart_frames: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    truth: dict = field(default_factory=dict)  # labeling accuracy, joint/root error
    # CPU seconds of the start fits and of the compiled frame loop, and the loop's ticks per
    # phase (tracker.kernels.clock.PHASES): where tracking spends its time
    timing: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {
            "loss": self.loss,
            "objective": self.objective,
            **{f"mean_{k}": v for k, v in self.components.items()},
            "start_frame": self.start_frame,
            "frame_range": list(self.frame_range),
            "frames_tracked": self.frames_tracked,
            "cpu_time_s": round(self.cpu_time, 4),
            "frames_per_s": round(self.frames_tracked / max(self.cpu_time, 1e-9), 1),
            "markers": self.n_markers,
            "reinitializations": self.reinitializations,
            **self.truth,
        }


def track(
    recording: Recording,
    skeleton: Skeleton,
    start_frame: int | None = None,
    objective: str = "eq4",
    frame_range: tuple[int, int] | None = None,
    settings: TrackerSettings | None = None,
    alpha: tuple[float, ...] = ALPHA,
    oracle: bool = False,
    markerset=None,
) -> TrackResult:
    """Track ``recording`` with ``skeleton`` and score it.

    ``start_frame`` defaults to the recording's manually chosen start frame when it has
    one, else 0. ``frame_range`` (first, end) is the range scored, by default from that
    manual start frame to the end; it does not move with the start frame, and scored frames
    before a later start count as fully unlabeled and uncovered (paper, Section VI-B).

    ``oracle``: track with the true association, read from the recording's ground truth
    (a simulated recording): every observation of a true marker is paired with that marker
    on its true segment, put on at the true pose of the start frame; ghosts stay unlabeled,
    and there is no start fit, re-attachment or restart. Only the solve and the loss remain,
    so the loss's landscape under the oracle is the floor that the tracker's discrete
    decisions (association, attachment, restarts) add to (``bench landscape --oracle``).

    ``markerset`` (a :class:`~tracker.body.markerset.MarkerSet`): how many markers the
    lab put on each segment. Each segment then holds at most one more than its count, a
    segment the set leaves unmarked takes none, and COV counts only the marked segments.
    Without it the template's counts hold (``bonebench markerset`` derives a set from one
    labeled trial).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if oracle:
        _check_oracle(recording)
    cfg = settings or TrackerSettings()
    skeleton.template.check_parameters(skeleton.parameters())
    n_t = recording.n_frames
    manual = recording.truth.manual_start_frame if recording.truth is not None else None
    if start_frame is None:
        start_frame = manual or 0
    if not 0 <= start_frame < max(n_t, 1):
        raise ValueError(f"{recording.name}: start frame {start_frame} outside 0..{n_t - 1}")
    first, end = frame_range or (min(manual or 0, n_t - 1), n_t)
    if not 0 <= first < end <= n_t:
        raise ValueError(f"{recording.name}: frame range {(first, end)} outside 0..{n_t}")

    cpu0 = time.process_time()
    arr = SkeletonArrays.from_skeleton(skeleton)
    counts = skeleton.template.marker_counts
    if markerset is not None:
        counts = markerset.counts(skeleton.template)
        arr = arr.with_marker_limit(marker_limit(counts))
    state = _run(recording, skeleton, arr, start_frame, cfg, oracle, counts)
    cpu = time.process_time() - cpu0

    terms = {k: v[first:end] for k, v in state["terms"].items()}
    components = {k: float(np.mean(v)) if len(v) else 0.0 for k, v in terms.items()}
    if objective == "eq4":
        loss = float(sum(a * components[k] for a, k in zip(alpha, TERMS, strict=True)))
    else:
        loss = components["fhat"]
    result = TrackResult(
        root=state["root"],
        quaternions=state["quats"],
        identities=state["identities"],
        segments=state["segments"],
        terms=terms,
        loss=loss,
        components=components,
        objective=objective,
        alpha=tuple(alpha),
        start_frame=int(start_frame),
        frame_range=(int(first), int(end)),
        frames_tracked=int(n_t - start_frame),
        cpu_time=cpu,
        n_markers=int(state["n_markers"]),
        reinitializations=len(state["restart_frames"]),
        restart_frames=state["restart_frames"],
        timing=state["timing"],
    )
    if recording.truth is not None:
        from tracker.tracking.evaluate import truth_metrics

        result.truth = truth_metrics(recording, skeleton, result)
    return result


@dataclass
class _Body:
    """What the frame loop carries from one frame to the next."""

    motion: Motion
    mk: MarkerState


def _body_from(start, t, cap, next_id, confirm_hits, n_segments) -> _Body:
    """A body in the pose of an initialization ``start`` (root, quats, segments, offsets),
    its markers seen at frame t with public ids from ``next_id``."""
    root, quats, seg0, off0 = start
    k = min(len(seg0), cap)
    mk = new_markers(cap)
    mk.seg[:k], mk.off[:k], mk.state[:k], mk.last[:k] = seg0[:k], off0[:k], CONFIRMED, t
    mk.anchor[:k] = off0[:k]
    mk.hits[:k] = confirm_hits
    mk.ids[:k] = np.arange(next_id, next_id + k)
    mk.next_id[0] = max(cap, next_id + k)
    motion = Motion(
        root=root.copy(), quats=quats.copy(), prev_root=root.copy(), prev_quats=quats.copy(),
        moving=np.ones(len(quats), dtype=bool), last_refit=np.array([-(10**9)], dtype=np.int64),
        covered_at=np.full(n_segments, -(10**9), dtype=np.int64),
    )  # fmt: skip
    return _Body(motion=motion, mk=mk)


def _check_oracle(rec: Recording) -> None:
    truth = rec.truth
    needed = ("marker_segment", "root", "quaternions")
    if truth is None or any(getattr(truth, n) is None for n in needed):
        raise ValueError(
            f"{rec.name}: the oracle needs the true labels, marker segments and poses of a "
            "simulated recording; this recording has no such ground truth"
        )


def _oracle_body(rec: Recording, arr: SkeletonArrays, t0: int, cap: int, cfg) -> _Body:
    """The oracle's body at frame t0: the true pose, and every true marker seen there on its
    true segment (slot and public id = the true marker's index), offset onto the skin."""
    truth = rec.truth
    root, quats = truth.root[t0].astype(np.float64), truth.quaternions[t0].astype(np.float64)
    rot = np.empty((arr.n_bodies, 3, 3))
    start, end = np.empty((arr.n_segments, 3)), np.empty((arr.n_segments, 3))
    forward_kinematics(root, quats, arr.parent, arr.body, arr.bones, rot, start, end)
    body = _body_from((root, quats, np.zeros(0, np.int64), np.zeros((0, 3))), t0, cap, 0, 1,
                      arr.n_segments)  # fmt: skip
    mk = body.mk
    a, b = rec.offsets[t0], rec.offsets[t0 + 1]
    for z, m in zip(rec.points[a:b], truth.labels[a:b], strict=True):
        if m < 0 or mk.seg[m] >= 0:
            continue
        s = int(truth.marker_segment[m])
        local = rot[arr.body[s]].T @ (z - start[s])
        mk.seg[m], mk.state[m], mk.hits[m], mk.last[m], mk.ids[m] = s, CONFIRMED, 1, t0, m
        on_skin(local, arr.bones[s], arr.widths[s], 1.0 if cfg.skin_pull else 0.0, mk.off[m])
        mk.anchor[m] = mk.off[m]
    return body


def _frames(rec: Recording, oracle: bool = False) -> Frames:
    """The recording as the compiled frame loop reads it (with the true labels for the
    oracle)."""
    # a point written twice in a frame is one observation: the tracker sees it once, and
    # the repeat stays unlabeled (it must not become a second marker)
    repeated = rec.repeated_points
    has_repeat = np.zeros(rec.n_frames, dtype=bool)
    at = np.flatnonzero(repeated)
    has_repeat[np.searchsorted(rec.offsets, at, side="right") - 1] = True
    labels, label_segment = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if oracle:
        labels = np.ascontiguousarray(rec.truth.labels, dtype=np.int64)
        label_segment = np.ascontiguousarray(rec.truth.marker_segment, dtype=np.int64)
    return Frames(points=np.ascontiguousarray(rec.points, dtype=np.float64),
                  offsets=np.asarray(rec.offsets, dtype=np.int64), repeated=repeated,
                  has_repeat=has_repeat, labels=labels,
                  label_segment=label_segment)  # fmt: skip


def _observations(frames: Frames, t: int) -> np.ndarray:
    """Frame t's points as the tracker sees them (repeats left out)."""
    a, b = frames.offsets[t], frames.offsets[t + 1]
    if not frames.has_repeat[t]:
        return frames.points[a:b]
    return frames.points[a + np.flatnonzero(~frames.repeated[a:b])]


def _run(rec: Recording, skeleton: Skeleton, arr: SkeletonArrays, t0: int, cfg: TrackerSettings,
         oracle: bool, counts: np.ndarray):  # fmt: skip
    """The frame loop, compiled (:func:`tracker.kernels.frame.track_frames`); it hands back
    to Python only to start again, where the start fits (:mod:`tracker.tracking.initialize`)
    find the body anew and the pose it held competes with them. ``counts``: markers per
    segment (the template's or the marker set's)."""
    n_t, nb, ns = rec.n_frames, arr.n_bodies, arr.n_segments
    n_template = int(counts.sum())
    cap = n_template + cfg.extra_markers
    if oracle:
        cap = max(cap, len(rec.truth.marker_names))
    kcfg = kernel_settings(cfg, rec.rate, oracle)
    frames = _frames(rec, oracle)
    buf = Buffers(rot=np.empty((nb, 3, 3)), start=np.empty((ns, 3)), end=np.empty((ns, 3)),
                  pred=np.zeros((cap, 3)), clock=np.zeros(len(PHASES), dtype=np.int64))  # fmt: skip
    fit_s = loop_s = 0.0
    lookahead = 0  # frames tracked by the starts that lost the facing window
    hits = confirm_hits(cfg, rec.rate)
    roots = np.full((n_t, 3), np.nan)
    quats_out = np.full((n_t, nb, 4), np.nan)
    identities = np.full(rec.n_points, -1, dtype=np.int64)
    segments = np.full(rec.n_points, -1, dtype=np.int16)  # of each labeling marker
    terms = np.zeros((n_t, len(TERMS)))
    terms[:t0, 1] = rec.counts()[:t0] * cfg.cy_cap**2
    terms[:t0, 2:] = 1.0  # before the start: fully unlabeled and uncovered

    c0 = time.process_time()
    obs = _observations(frames, t0)
    if oracle:
        starts = [_oracle_body(rec, arr, t0, cap, cfg)]
    elif len(obs) == 0 or cfg.facing_window == 0:
        starts = [_body_from(initialize(arr, obs, cfg), t0, cap, 0, hits, ns)]
    else:
        starts = [_body_from(f, t0, cap, 0, hits, ns) for f in facings(arr, obs, cfg)]
    sk = arr.for_kernels()
    fit_s += time.process_time() - c0
    restarts = []
    # points needed to start again after losing the body: half the template's markers
    enough = max(cfg.min_pairs, int(n_template * cfg.restart_share))
    # Partly lost (too few observations labeled for a while): start again too, waiting
    # twice as long after each such restart until the tracker holds the body for a while.
    soft = in_frames(cfg.soft_lost_time, rec.rate, 1)
    rule = RestartRule(lost_frames=in_frames(cfg.lost_time, rec.rate, 1), soft_frames=soft,
                       enough=enough, n_template=n_template,
                       bad_share=cfg.soft_lost_share)  # fmt: skip
    loop = np.array([0, 0, 0, soft], dtype=np.int64)  # lost for, bad for, good for, wait
    out = (identities, terms, roots, quats_out, segments)
    c0 = time.process_time()
    t, body = t0, starts[0]
    if len(starts) > 1:  # both facings, for a moment: the better one goes on from where it is
        window = min(in_frames(cfg.facing_window, rec.rate, 1), n_t - t0)
        body, t, out, loop, lookahead = _better_start(starts, frames, t0, window, sk, kcfg, buf,
                                                      out, rule, loop, cfg)  # fmt: skip
        identities, terms, roots, quats_out, segments = out
        if cfg.reattach_share > 0.0:
            reattach_by_side(frames.points, frames.offsets, identities, roots, quats_out, t0, t,
                             sk, body.mk, in_frames(cfg.reattach_seen, rec.rate),
                             cfg.reattach_share, buf.rot, buf.start, buf.end)  # fmt: skip
    # after a window that ended in a loss, this returns at once and the loop below restarts
    t = track_frames(t, frames, body.motion, sk, body.mk, kcfg, buf, out, rule, loop)
    c1 = time.process_time()
    loop_s += c1 - c0
    while t < n_t:  # start again at frame t
        lost_for, bad_for, good_for, wait = loop
        loop[3] = wait * cfg.soft_lost_backoff if bad_for >= wait else soft
        loop[0] = loop[1] = 0
        guess = (body.motion.root, body.motion.quats)
        start = initialize(arr, _observations(frames, t), cfg, guess=guess)
        body = _body_from(start, t, cap, int(body.mk.next_id[0]), hits, ns)
        restarts.append(t)
        c0 = time.process_time()
        fit_s += c0 - c1
        t = track_frames(t, frames, body.motion, sk, body.mk, kcfg, buf, out, rule, loop)
        c1 = time.process_time()
        loop_s += c1 - c0
    return {
        "timing": {
            "start_fits_s": fit_s,
            "frame_loop_s": loop_s,
            "lookahead_frames": lookahead,
            "phase_ticks": dict(zip(PHASES, buf.clock.tolist(), strict=True)),
        },  # fmt: skip
        "root": roots,
        "quats": quats_out,
        "identities": identities,
        "segments": segments,
        "terms": {name: terms[:, i] for i, name in enumerate(TERMS)},
        "n_markers": int(body.mk.next_id[0]),
        "restart_frames": np.array(restarts, dtype=np.int64),
    }


def _better_start(starts, frames, t0, window, sk, kcfg, buf, out, rule, loop, cfg, step=None):
    """The start that tracks frames t0 .. t0 + ``window`` with the lowest Eq. 4 frame score
    (:func:`_window_score`; the first on a tie), tracked that far: (body, frame reached,
    outputs, loop state). The first start is tracked through the window; each later one in
    steps of ``step`` frames (a tenth of the window), and given up once its score so far
    exceeds the best one's (a frame's score is never negative, so the rest of the window
    cannot bring it back): the same choice as tracking every start through the window, at
    less cost. Also returns the frames tracked by the starts not kept."""
    t1 = t0 + window
    step = step or max(1, window // 10)
    best = None
    tracked = 0
    for start in starts:
        tried, trial_loop = tuple(a.copy() for a in out), loop.copy()
        t_end, given_up = t0, False
        while not given_up:
            upto = t1 if best is None else min(t_end + step, t1)
            seen = frames._replace(offsets=frames.offsets[: upto + 1])
            t_end = track_frames(t_end, seen, start.motion, sk, start.mk, kcfg, buf, tried, rule,
                                 trial_loop)  # fmt: skip
            if t_end < upto or upto == t1:  # lost (the rest counts as lost frames), or done
                break
            so_far = _window_score(tried[1], frames.offsets, t0, t_end, t_end, cfg)
            # so far over the window's length; the margin covers the rounding of the sums
            given_up = so_far * (t_end - t0) / window > best[0] * (1.0 + 1e-9)
        tracked += t_end - t0
        if given_up:
            continue
        score = _window_score(tried[1], frames.offsets, t0, t_end, t1, cfg)
        if best is None or score < best[0]:
            best = (score, start, t_end, tried, trial_loop)
    _, body, t, out, loop = best
    return body, t, out, loop, tracked - (t - t0)


def _window_score(terms, offsets, t0, t_end, t1, cfg) -> float:
    """Eq. 4's mean frame score over frames t0 .. t1 of a track that ran to t_end; the
    frames after t_end (the body was lost there) count as lost frames: f-hat at its cap,
    every observation unlabeled and its CY term at the cap, every segment uncovered."""
    alpha = np.asarray(ALPHA)
    tracked = float((terms[t0:t_end] @ alpha).sum())
    n_obs = np.diff(offsets[t_end : t1 + 1]).astype(np.float64)
    lost = alpha[0] * cfg.fhat_cap + alpha[1] * cfg.cy_cap**2 * n_obs + alpha[2] + alpha[3]
    return (tracked + float(lost.sum())) / max(t1 - t0, 1)


def save_result(result: TrackResult, path, summary: dict | None = None):
    """Write a result as ``.npz``: per-frame root, quaternions and terms, identities and
    their markers' segments, and the summary as a JSON string."""
    import json
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path,
        root=result.root,
        quaternions=result.quaternions,
        identities=result.identities,
        segments=result.segments,
        **{f"term_{k}": v for k, v in result.terms.items()},
        summary=np.str_(json.dumps(summary or result.summary())),
    )
    return path
