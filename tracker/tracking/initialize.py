"""Initialization at a start frame, without labels (after Schubert et al. 2015).

The skeleton is fitted into the marker cloud of one frame from several starting headings
(robust Gauss-Newton on the distance of every point to its best-fitting muscle cylinder,
Eq. 6), the best few are refined, and every point that then lies on a cylinder surface is
attached to that segment as a marker, with its offset in the segment's frame.
:func:`fits` returns every refined fit, best first (the best one turned by half a turn
among them); :func:`initialize` attaches the markers for the best.
"""

from __future__ import annotations

import numpy as np

from tracker.body.kinematics import identity_quaternions
from tracker.body.model import SkeletonArrays
from tracker.kernels.cloud import fit_cloud, fit_rigid
from tracker.kernels.geometry import best_marked_surface
from tracker.kernels.kinematics import forward_kinematics
from tracker.kernels.markers import on_skin
from tracker.tracking.records import CloudFit

__all__ = ["facings", "fits", "initialize"]


def _yaw(angle: float) -> np.ndarray:
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])


def initialize(arr: SkeletonArrays, obs: np.ndarray, settings, guess=None):
    """Pose (root, quaternions) fitted to ``obs`` and the markers attached: segment
    indices (K,) and offsets (K, 3) in each segment's frame. ``guess`` (root, quaternions)
    is a further starting pose: the one tracked so far, when the tracker starts again.
    ``settings`` is a :class:`~tracker.tracking.settings.TrackerSettings`."""
    nb, ns = arr.n_bodies, arr.n_segments
    rot = np.empty((nb, 3, 3))
    start = np.empty((ns, 3))
    end = np.empty((ns, 3))
    if len(obs) == 0:
        empty = np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        return np.zeros(3), identity_quaternions(nb), *empty
    _, root, quats = fits(arr, obs, settings, guess)[0]
    return root, quats, *_attach(arr, obs, root, quats, settings, rot, start, end)


def facings(arr: SkeletonArrays, obs: np.ndarray, settings) -> list[tuple]:
    """Starts (root, quaternions, segments, offsets) for the (non-empty) cloud ``obs``: the
    best fit, then the best fit facing the other way (heading more than a quarter turn
    off), when there is one. One frame hardly tells the two apart (see :func:`fits`); the
    tracker follows both for a moment and keeps the one that tracks better."""
    nb, ns = arr.n_bodies, arr.n_segments
    rot, start, end = np.empty((nb, 3, 3)), np.empty((ns, 3)), np.empty((ns, 3))
    found = fits(arr, obs, settings)
    ahead = _heading(found[0][2][0])
    chosen = [found[0]]
    chosen += [c for c in found if abs(_angle_between(_heading(c[2][0]), ahead)) > np.pi / 2][:1]
    return [(r, q, *_attach(arr, obs, r, q, settings, rot, start, end)) for _, r, q in chosen]


def fits(arr: SkeletonArrays, obs: np.ndarray, settings, guess=None) -> list[tuple]:
    """Fits of the skeleton into the (non-empty) cloud ``obs`` as (cost, root, quaternions),
    lowest robust cylinder cost first.

    Rigid fits from several headings (joints held at rest), then the best few of each
    facing set free (the facing the best rigid fit has, and the other half of the headings).
    A body seen in one frame is nearly as well explained facing the other way (muscle
    cylinders are round; only joint limits and the feet tell front from back: with the
    fitted templates, 9 of 36 degraded starts of the real C3D files fit best facing
    backwards, left and right swapped), so both facings get the same effort, and the
    tracker follows the best of each for a moment (:func:`facings`). A body fitted a few
    centimetres too high or too low can settle with its legs' points on the wrong side of
    their cylinders, so the best fit is also tried moved down and up, and kept if that
    halves its cost (sheep default recording 3: 8 cm lower found the true pose, cost
    0.00034 -> 0.00007, root 7.8 -> 0.5 cm off; without the halving rule, real files lost
    track more often). ``guess`` is fitted as well: a body in an unusual pose (lying,
    upside down) is not found from upright headings, and a held trunk is often right
    while a limb is lost."""
    nb, ns = arr.n_bodies, arr.n_segments
    rot = np.empty((nb, 3, 3))
    start = np.empty((ns, 3))
    end = np.empty((ns, 3))
    rest = identity_quaternions(nb)
    forward_kinematics(np.zeros(3), rest, arr.parent, arr.body, arr.bones, rot, start, end)
    # where the points' median should sit on the body at rest: the middle of the segments
    # that carry markers (a lower-body marker set's points centre on the legs)
    marked = arr.marker_limit > 0 if np.any(arr.marker_limit > 0) else np.ones(ns, dtype=bool)
    rest_centre = 0.5 * (start[marked] + end[marked]).mean(axis=0)
    centroid = np.median(obs, axis=0)
    obs = np.ascontiguousarray(obs)
    sk, cfg = arr.for_kernels(), settings
    robust = cfg.robust_scale

    def fit(r, q, iterations, scale, rigid=False):
        how = CloudFit(
            limit_weight=cfg.limit_weight, prior_weight=cfg.prior_weight, n_iter=iterations,
            damping=cfg.start_damping, scale=scale, max_step=cfg.start_max_step,
        )  # fmt: skip
        return (fit_rigid if rigid else fit_cloud)(r, q, sk, obs, how, rot, start, end)

    def rigid_fit(angle):
        q = identity_quaternions(nb)
        q[0] = _yaw(angle)
        c, s = np.cos(angle), np.sin(angle)
        x, y, z = rest_centre
        r = centroid - np.array([c * x - s * y, s * x + c * y, z])
        return fit(r, q, cfg.coarse_iterations, cfg.rigid_scale * robust, rigid=True), r, q

    def free_fit(r, q):
        fit(r, q, cfg.fine_iterations, cfg.coarse_scale * robust)
        return fit(r, q, cfg.fine_iterations, robust), r, q

    n = cfg.n_headings
    rigid = sorted((rigid_fit(2 * np.pi * k / n) for k in range(n)), key=lambda c: c[0])
    # the best few of each facing are set free: the facing the rigid fits prefer and the
    # other half of the headings, so that the two compete with equal effort
    ahead = _heading(rigid[0][2][0])
    facing = [abs(_angle_between(_heading(q[0]), ahead)) <= np.pi / 2 for _, _, q in rigid]
    same = [c for c, f in zip(rigid, facing, strict=True) if f][: cfg.n_refined]
    other = [c for c, f in zip(rigid, facing, strict=True) if not f][: cfg.n_refined]
    out = sorted((free_fit(r, q) for _, r, q in same + other), key=lambda c: c[0])
    best = out[0]
    for dz in (-cfg.shift, cfg.shift):
        r, q = best[1].copy(), best[2].copy()
        r[2] += dz
        moved = free_fit(r, q)
        if moved[0] < cfg.shift_gain * best[0]:
            out.append(moved)
    if guess is not None:
        r, q = guess[0].copy(), guess[1].copy()
        fit(r, q, cfg.fine_iterations, cfg.guess_scale * robust)
        out.append(free_fit(r, q))
    return sorted(out, key=lambda c: c[0])


def _heading(q: np.ndarray) -> float:
    """Yaw of the root's x axis, radians."""
    w, x, y, z = q
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _angle_between(a: float, b: float) -> float:
    return float((a - b + np.pi) % (2 * np.pi) - np.pi)


def _attach(arr, obs, root, quats, settings, rot, start, end):
    """Markers for the pose: every point on the cylinder surface of a segment that carries
    markers, clear of the points already taken (segment indices and offsets in the
    segment's frame)."""
    forward_kinematics(root, quats, arr.parent, arr.body, arr.bones, rot, start, end)
    seg, off, kept = [], [], []
    for z in obs:
        if kept and np.min(np.sum((np.array(kept) - z) ** 2, axis=1)) < settings.clearance**2:
            continue  # a duplicate or a reflection right next to a marker
        s, err = best_marked_surface(z, start, end, arr.widths, arr.marker_limit)
        if err > settings.attach_tolerance * settings.surface_tolerance:
            continue
        seg.append(s)
        local = rot[arr.body[s]].T @ (z - start[s])
        on_skin(local, arr.bones[s], arr.widths[s], 1.0 if settings.skin_pull else 0.0, local)
        off.append(local)
        kept.append(z)
    return np.array(seg, dtype=np.int64), np.array(off).reshape(-1, 3)
