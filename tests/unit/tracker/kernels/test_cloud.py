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


def test_cloud_normal_equations_match_finite_differences_in_the_triangle_the_solver_reads():
    from tests.unit.tracker.kernels.poses import numeric_jacobian, read_by_solver
    from tracker.kernels.cloud import cloud_normal_equations
    from tracker.kernels.geometry import best_surface, closest_on_bone
    from tracker.kernels.kinematics import apply_increment

    arr, obs = _cloud(3)
    _, _, root, quats, rng = random_pose(3)
    obs = obs + rng.normal(0, 0.01, obs.shape)
    rot, start, end = fk(arr, root, quats)
    sk, scale, use = arr.for_kernels(), 0.03, np.ones(len(obs), dtype=np.bool_)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    cloud_normal_equations(obs, use, root, start, end, rot, sk, scale, 1.0, h, g, True)
    best = [best_surface(z, start, end, arr.widths)[0] for z in obs]  # held fixed

    def residuals(dx):
        r2, q2 = root.copy(), quats.copy()
        apply_increment(r2, q2, fk(arr, r2, q2)[0], arr.body_parent, dx, 1.0)
        _, s2, e2 = fk(arr, r2, q2)
        q = np.empty(3)
        return np.array([closest_on_bone(z, s2[s], e2[s], q) - arr.widths[s]
                         for z, s in zip(obs, best, strict=True)])  # fmt: skip

    r = residuals(np.zeros(arr.dof))
    w = 1.0 / (1.0 + (r / scale) ** 2)  # the IRLS weights of the robust cost
    jac = numeric_jacobian(residuals, arr.dof)
    np.testing.assert_allclose(g, jac.T @ (w * r), atol=1e-6)
    read = read_by_solver(arr.dof)
    np.testing.assert_allclose(h[read], (jac.T @ (w[:, None] * jac))[read], atol=1e-6)
