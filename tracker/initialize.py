"""Initialization at a start frame, without labels (after Schubert et al. 2015).

The skeleton is fitted into the marker cloud of one frame from several starting headings
(robust Gauss-Newton on the distance of every point to its best-fitting muscle cylinder,
Eq. 6), the best fit is refined, and every point that then lies on a cylinder surface is
attached to that segment as a marker, with its offset in the segment's frame.
"""

from __future__ import annotations

import numpy as np

from tracker import kernels
from tracker.kinematics import identity_quaternions
from tracker.model import SkeletonArrays

__all__ = ["initialize"]

N_HEADINGS = 8
COARSE_ITERATIONS = 15
FINE_ITERATIONS = 25
N_REFINED = 3
ROBUST_SCALE = 0.03  # m: points farther than this from every surface count less and less
PRIOR_WEIGHT = 1e-3  # pull of every joint towards rest, per rad^2


def _yaw(angle: float) -> np.ndarray:
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])


def initialize(arr: SkeletonArrays, obs: np.ndarray, settings):
    """Pose (root, quaternions) fitted to ``obs`` and the markers attached: segment
    indices (K,) and offsets (K, 3) in each segment's frame."""
    nb, ns = arr.n_bodies, arr.n_segments
    rot = np.empty((nb, 3, 3))
    start = np.empty((ns, 3))
    end = np.empty((ns, 3))
    quats = identity_quaternions(nb)
    root = np.zeros(3)
    if len(obs) == 0:
        return root, quats, np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    kernels.forward_kinematics(root, quats, arr.parent, arr.body, arr.bones, rot, start, end)
    rest_centre = 0.5 * (start + end).mean(axis=0)
    centroid = np.median(obs, axis=0)
    obs = np.ascontiguousarray(obs)

    def fit(r, q, iterations, joint_damping, scale):
        return kernels.fit_cloud(
            r, q, arr.parent, arr.body, arr.bones, arr.widths, arr.body_seg, arr.body_parent,
            arr.anc, arr.limits, settings.limit_weight, PRIOR_WEIGHT, obs, iterations, 1e-6,
            joint_damping, scale, rot, start, end,
        )  # fmt: skip

    # Rigid fits from several headings (joints held at rest), then the best few set free.
    rigid = []
    for k in range(N_HEADINGS):
        angle = 2 * np.pi * k / N_HEADINGS
        q = identity_quaternions(nb)
        q[0] = _yaw(angle)
        c, s = np.cos(angle), np.sin(angle)
        x, y, z = rest_centre
        r = centroid - np.array([c * x - s * y, s * x + c * y, z])
        cost = fit(r, q, COARSE_ITERATIONS, 1e6, 3 * ROBUST_SCALE)
        rigid.append((cost, r, q))
    rigid.sort(key=lambda item: item[0])
    best = None
    for _, r, q in rigid[:N_REFINED]:
        fit(r, q, FINE_ITERATIONS, 0.0, 2 * ROBUST_SCALE)
        cost = fit(r, q, FINE_ITERATIONS, 0.0, ROBUST_SCALE)
        if best is None or cost < best[0]:
            best = (cost, r, q)
    _, root, quats = best
    kernels.forward_kinematics(root, quats, arr.parent, arr.body, arr.bones, rot, start, end)

    seg, off, kept = [], [], []
    for z in obs:
        if kept and np.min(np.sum((np.array(kept) - z) ** 2, axis=1)) < settings.clearance**2:
            continue  # a duplicate or a reflection right next to a marker
        s, err = kernels.best_surface(z, start, end, arr.widths)
        if err > 1.5 * settings.surface_tolerance:
            continue
        seg.append(s)
        local = rot[arr.body[s]].T @ (z - start[s])
        kernels.on_skin(
            local, arr.bones[s], arr.widths[s], 1.0 if settings.skin_pull else 0.0, local
        )
        off.append(local)
        kept.append(z)
    return root, quats, np.array(seg, dtype=np.int64), np.array(off).reshape(-1, 3)
