"""Make a clean labeled recording harder: occlusion bursts and added ghost points.

The real C3D files are gap-filled, so realistic occlusions and ghosts must be added before
they test the tracker. :func:`degrade` keeps the hidden ground truth consistent:

* true markers keep their label (>= 0); the rows that survive are the input's, bit for bit;
* points that were already non-markers in the input (C3D ``*N`` points, simulator ghosts)
  keep -1, except that one lying exactly (1e-9 m) on a marker that an occlusion hides is
  hidden with it: it is that marker physically, a camera cannot see one and not the other;
* ADDED ghosts get label -2, so scores can tell them from the file's own (every scorer in
  :mod:`tracker.tracking.evaluate` treats any label < 0 as a non-marker).

Occlusion: bursts of a random marker over a contiguous run of frames, 0.1 to 1 s long
(log-uniform: short dropouts are the common case), placed until the share of the input's
true-marker observations removed is the target; the last burst is cut short to hit it.

Ghosts: exactly ``ghosts_per_frame`` per frame, each from a slot that draws a new ghost
when its current one ends. Three kinds, as seen in real optical captures (shares are of
ghost-frames, about; ``meta["degrade"]["ghost_frames"]`` has the counts):

* ``reflection`` (45%): a mirror image of a marker, 2 to 8 cm from it, moving with it for
  3 to 30 frames (it ends early when that marker is hidden);
* ``static`` (35%): a reflection off the set, fixed within 0.5 m of the body's centre for
  10 to 60 frames;
* ``speck`` (20%): one frame, anywhere in the cloud's bounding box padded by 0.3 m.

Lingering ghosts (``lingering``, label -3, on top of the ``ghosts_per_frame``): points that
stay near the body for the whole take, as a stray reflective object or a marker that fell
off does. Each keeps 15 to 50 cm from the body's centre and drifts slowly (a smooth random
walk, about 2 cm/s), seen in 95% of frames.

Finally every frame is shuffled again. Same input and seed, same output.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from bonebench.errors import RecordingError
from tracker.io.recording import Recording
from tracker.tracking.evaluate import COPY_TOL, copy_pairs

__all__ = ["ADDED_GHOST", "GHOST_KINDS", "LINGERING_GHOST", "degrade"]

ADDED_GHOST = -2
LINGERING_GHOST = -3
LINGER_DISTANCE = (0.15, 0.5)  # m from the body's centre
LINGER_SPEED = 0.02  # m/s, the drift's typical speed
LINGER_SEEN = 0.95  # share of frames a lingering ghost is seen in
GHOST_KINDS = ("reflection", "static", "speck")
_KIND_P = (0.12, 0.04, 0.84)  # per new ghost; lifetimes make the shares above


def degrade(
    recording: Recording,
    occlusion_share: float = 0.10,
    ghosts_per_frame: int = 2,
    seed: int = 0,
    burst_s: tuple[float, float] = (0.1, 1.0),
    tolerance: float = 0.002,
    lingering: int = 0,
) -> Recording:
    """A copy of ``recording`` with occlusion bursts and ghosts (module docstring).

    ``occlusion_share`` of the true-marker observations are removed (within
    ``tolerance``, usually exactly); needs the ground truth. Meta gains a ``degrade``
    entry with the settings and what was done.
    """
    truth = recording.truth
    if truth is None:
        raise RecordingError(f"{recording.name or 'recording'}: degrade needs the ground truth")
    if not 0.0 <= occlusion_share < 1.0 or ghosts_per_frame < 0:
        raise ValueError("occlusion_share must be in [0, 1) and ghosts_per_frame >= 0")
    rng = np.random.default_rng(seed)
    n_t, labels = recording.n_frames, truth.labels
    frame_of = np.repeat(np.arange(n_t), recording.counts())
    marker = labels >= 0
    n_markers = max(len(truth.marker_names), int(labels.max(initial=-1)) + 1)
    present = np.zeros((n_t, n_markers), dtype=bool)
    present[frame_of[marker], labels[marker]] = True

    hidden, n_bursts = _bursts(rng, present, occlusion_share, burst_s, recording.rate)
    drop = np.zeros(len(labels), dtype=bool)
    drop[marker] = hidden[frame_of[marker], labels[marker]]
    copies, originals = copy_pairs(labels, recording.points, recording.offsets, COPY_TOL)
    drop[copies[drop[originals]]] = True  # a copy of a hidden marker is hidden with it
    removed = int(drop[marker].sum())
    n_present = int(marker.sum())
    share = removed / n_present if n_present else 0.0
    if n_present and abs(share - occlusion_share) > tolerance:
        raise RecordingError(  # cannot happen unless bursts cannot reach the target
            f"{recording.name}: occlusion share {share:.4f} misses {occlusion_share}"
        )

    keep = ~drop
    ghosts, kinds = _ghosts(rng, recording, keep, ghosts_per_frame)
    pts = np.concatenate([recording.points[keep], ghosts.reshape(-1, 3)])
    lab = np.concatenate([labels[keep], np.full(n_t * ghosts_per_frame, ADDED_GHOST)])
    frame = np.concatenate([frame_of[keep], np.repeat(np.arange(n_t), ghosts_per_frame)])
    if lingering:
        l_frame, l_pts = _lingering(rng, recording, keep, lingering)
        pts = np.concatenate([pts, l_pts])
        lab = np.concatenate([lab, np.full(len(l_pts), LINGERING_GHOST)])
        frame = np.concatenate([frame, l_frame])
    counts = np.bincount(frame, minlength=n_t)
    order = np.lexsort((rng.random(len(pts)), frame))
    meta = dict(recording.meta)
    meta["degrade"] = {
        "seed": int(seed),
        "occlusion_share": float(occlusion_share),
        "occlusion_share_measured": float(share),
        "bursts": int(n_bursts),
        "burst_s": [float(b) for b in burst_s],
        "copies_hidden": int(drop[~marker].sum()),
        "ghosts_per_frame": int(ghosts_per_frame),
        "ghost_frames": {k: int(np.sum(kinds == i)) for i, k in enumerate(GHOST_KINDS)},
        "lingering": int(lingering),
        "lingering_frames": int(np.sum(lab == LINGERING_GHOST)),
    }
    return Recording(
        points=np.ascontiguousarray(pts[order]),
        offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        rate=recording.rate,
        name=recording.name,
        meta=meta,
        truth=dataclasses.replace(truth, labels=lab[order].astype(np.int64)),
    )


def _bursts(rng, present, share, burst_s, rate):
    """(T, M) mask of hidden marker-frames and the number of bursts placed."""
    n_t, n_m = present.shape
    hidden = np.zeros_like(present)
    need = int(round(share * present.sum()))
    lo = max(1, int(round(burst_s[0] * rate)))
    hi = max(lo, int(round(burst_s[1] * rate)))
    done = n_bursts = 0
    while done < need:
        m = int(rng.integers(n_m))
        length = int(np.exp(rng.uniform(np.log(lo), np.log(hi + 1))))
        s = int(rng.integers(n_t))
        e = min(n_t, s + length)
        new = np.cumsum(present[s:e, m] & ~hidden[s:e, m])
        if new.size == 0 or new[-1] == 0:
            continue
        if done + new[-1] > need:  # the last burst: cut it short to hit the target
            e = s + int(np.searchsorted(new, need - done)) + 1
        hidden[s:e, m] = True
        done += int(new[e - s - 1])
        n_bursts += 1
    return hidden & present, n_bursts


def _ghosts(rng, recording, keep, per_frame):
    """(T, per_frame, 3) ghost positions and (T, per_frame) kind indices."""
    points, offsets, labels = recording.points, recording.offsets, recording.truth.labels
    n_t = len(offsets) - 1
    ghosts = np.zeros((n_t, per_frame, 3))
    kinds = np.zeros((n_t, per_frame), dtype=np.int64)
    slot_kind = np.full(per_frame, -1)
    slot_left = np.zeros(per_frame, dtype=np.int64)
    slot_marker = np.full(per_frame, -1)
    slot_pos = np.zeros((per_frame, 3))  # static position, or reflection offset
    centre, lo, hi = np.zeros(3), np.zeros(3), np.zeros(3)
    for t in range(n_t):
        a, b = offsets[t], offsets[t + 1]
        seen = keep[a:b]
        cloud, cloud_lab = points[a:b][seen], labels[a:b][seen]
        if len(cloud):
            centre, lo, hi = cloud.mean(axis=0), cloud.min(axis=0), cloud.max(axis=0)
        for g in range(per_frame):
            at = np.flatnonzero(cloud_lab == slot_marker[g]) if slot_kind[g] == 0 else []
            if slot_left[g] <= 0 or (slot_kind[g] == 0 and len(at) == 0):
                slot_kind[g], slot_left[g], slot_marker[g], slot_pos[g] = _new_ghost(
                    rng, cloud, cloud_lab, centre
                )
                at = np.flatnonzero(cloud_lab == slot_marker[g])
            k = slot_kind[g]
            if k == 0:  # reflection: moves with its marker
                ghosts[t, g] = cloud[at[0]] + slot_pos[g]
            elif k == 1:
                ghosts[t, g] = slot_pos[g]
            else:
                ghosts[t, g] = rng.uniform(lo - 0.3, hi + 0.3)
            kinds[t, g] = k
            slot_left[g] -= 1
    return ghosts, kinds


def _lingering(rng, recording, keep, n):
    """Frames and positions of ``n`` lingering ghosts (module docstring): each a smooth
    random walk of the offset from the body's centre, kept 15 to 50 cm from it."""
    points, offsets = recording.points, recording.offsets
    n_t = len(offsets) - 1
    dt = 1.0 / recording.rate
    frames, pts = [], []
    centre = np.zeros(3)
    centres = np.zeros((n_t, 3))
    for t in range(n_t):  # the body's centre, held through empty frames
        cloud = points[offsets[t] : offsets[t + 1]][keep[offsets[t] : offsets[t + 1]]]
        if len(cloud):
            centre = cloud.mean(axis=0)
        centres[t] = centre
    lo, hi = LINGER_DISTANCE
    for _ in range(n):
        d = rng.normal(size=3)
        off = d / np.linalg.norm(d) * rng.uniform(lo, hi)
        vel = np.zeros(3)
        for t in range(n_t):
            # velocity: a slow Ornstein-Uhlenbeck process (time constant 2 s)
            vel += -vel * dt / 2.0 + rng.normal(0.0, LINGER_SPEED * np.sqrt(dt), 3)
            off = off + vel * dt
            r = np.linalg.norm(off)
            if not lo <= r <= hi:
                off *= np.clip(r, lo, hi) / r
                vel *= -0.5
            if rng.random() < LINGER_SEEN:
                frames.append(t)
                pts.append(centres[t] + off)
    return np.array(frames, dtype=np.int64), np.array(pts).reshape(-1, 3)


def _new_ghost(rng, cloud, cloud_lab, centre):
    """(kind, lifetime in frames, marker followed, offset or position) of a new ghost."""
    kind = int(rng.choice(3, p=_KIND_P))
    direction = rng.normal(size=3)
    direction /= max(np.linalg.norm(direction), 1e-12)
    markers = np.flatnonzero(cloud_lab >= 0)
    if kind == 0 and len(markers):
        m = int(cloud_lab[markers[rng.integers(len(markers))]])
        return kind, int(rng.integers(3, 31)), m, direction * rng.uniform(0.02, 0.08)
    if kind == 2:
        return kind, 1, -1, np.zeros(3)
    return 1, int(rng.integers(10, 61)), -1, centre + direction * rng.uniform(0.0, 0.5)
