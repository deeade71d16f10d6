"""tracker.kernels.cloud: the start-frame fit into the unlabeled cloud (Eq. 6)."""

import numpy as np

from tests.unit.tracker.kernels.poses import fk, random_pose
from tracker.kernels.cloud import fit_cloud
from tracker.tracking.records import CloudFit


def _fit(arr, obs, n_iter):
    root, quats = np.zeros(3), np.tile([1.0, 0.0, 0.0, 0.0], (arr.n_bodies, 1))
    root[:] = np.median(obs, axis=0)
    how = CloudFit(limit_weight=10.0, prior_weight=1e-3, n_iter=n_iter, damping=1e-6,
                   scale=0.03, max_step=0.3)  # fmt: skip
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


def _rigid(arr, obs, root, quats, n_iter):
    from tracker.kernels.cloud import fit_rigid

    how = CloudFit(limit_weight=10.0, prior_weight=1e-3, n_iter=n_iter, damping=1e-6,
                   scale=0.09, max_step=0.3)  # fmt: skip
    rot, start, end = fk(arr, root, quats)
    return fit_rigid(root, quats, arr.for_kernels(), obs, how, rot, start, end)


def test_a_rigid_fit_moves_the_root_alone_and_lowers_the_cloud_cost():
    arr, obs = _cloud(1)
    _, _, root, quats, _ = random_pose(1)
    root, held = root + np.array([0.05, -0.04, 0.03]), quats.copy()
    before = _rigid(arr, obs, root.copy(), quats.copy(), 0)
    after = _rigid(arr, obs, root, quats, 15)
    assert after < 0.5 * before
    np.testing.assert_array_equal(quats[1:], held[1:])  # every joint exactly as it was
    assert not np.allclose(quats[0], held[0])


def test_a_rigid_fit_takes_the_steps_of_the_full_fit_with_the_joints_damped_still():
    """The 6 x 6 solve is the tree's solve in the limit of infinitely stiff joints."""
    from tracker.kernels.solve import tree_cholesky_solve

    arr, obs = _cloud(2)
    _, _, root, quats, _ = random_pose(2)
    root = root + 0.03
    r6, q6 = root.copy(), quats.copy()
    _rigid(arr, obs, r6, q6, 1)
    # one Gauss-Newton step of the full cloud cost with the joints' damping at 1e9
    from tracker.kernels.cloud import cloud_normal_equations
    from tracker.kernels.kinematics import apply_increment

    rot, start, end = fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    use = np.ones(len(obs), dtype=np.bool_)
    cloud_normal_equations(obs, use, root, start, end, rot, arr.for_kernels(), 0.09, 1.0, h, g,
                           True)  # fmt: skip
    h[np.diag_indices(arr.dof)] += np.where(np.arange(arr.dof) < 6, 1e-6, 1e9)
    dx = np.empty(arr.dof)
    tree_cholesky_solve(h, -g, arr.for_kernels().anc, dx)
    step = min(1.0, 0.3 / np.abs(dx).max())
    apply_increment(root, quats, rot, arr.body_parent, dx, step)
    np.testing.assert_allclose(r6, root, atol=1e-6)
    np.testing.assert_allclose(q6[0], quats[0], atol=1e-6)
