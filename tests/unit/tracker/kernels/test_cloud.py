"""tracker.kernels.cloud: the start-frame fit into the unlabeled cloud (Eq. 6)."""

import numpy as np

from tests.unit.tracker.kernels.poses import fk, random_pose
from tracker.kernels.cloud import fit_cloud
from tracker.tracking.records import CloudFit


def _fit(arr, obs, n_iter):
    root, quats = np.zeros(3), np.tile([1.0, 0.0, 0.0, 0.0], (arr.n_bodies, 1))
    root[:] = np.median(obs, axis=0)
    how = CloudFit(limit_weight=10.0, prior_weight=1e-3, n_iter=n_iter, damping=1e-6,
                   joint_damping=0.0, scale=0.03, max_step=0.3)  # fmt: skip
    rot, start, end = fk(arr, root, quats)
    cost = fit_cloud(root, quats, arr.for_kernels(), obs, how, rot, start, end)
    return cost, root, quats


def _cloud(seed=0):
    """Points on the bones of a random pose, pushed out to their cylinders' surfaces."""
    _, arr, root, quats, rng = random_pose(seed)
    _, start, end = fk(arr, root, quats)
    u = rng.uniform(0.2, 0.8, (arr.n_segments, 3))
    pts = start[:, None] + u[..., None] * (end - start)[:, None]
    side = rng.normal(size=pts.shape)
    side /= np.linalg.norm(side, axis=2, keepdims=True)
    return arr, (pts + arr.widths[:, None, None] * side).reshape(-1, 3)


def test_a_start_fit_lowers_the_cloud_cost():
    arr, obs = _cloud()
    before, _, _ = _fit(arr, obs, 0)
    after, _, _ = _fit(arr, obs, 20)
    assert after < 0.5 * before
