"""tracker.kernels.solve: the analytic marker and joint-limit Jacobians against finite
differences, and the tree Cholesky against a dense solver."""

import numpy as np
import pytest

from tests.unit.tracker.kernels.poses import fk, numeric_jacobian, random_pose, read_by_solver
from tracker.kernels.kinematics import apply_increment, marker_positions
from tracker.kernels.quaternion import quat_log
from tracker.kernels.solve import limit_cost, marker_normal_equations, tree_cholesky_solve


def _moved(arr, root, quats, dx):
    root, quats = root.copy(), quats.copy()
    rot, _, _ = fk(arr, root, quats)
    apply_increment(root, quats, rot, arr.body_parent, dx, 1.0)
    return root, quats


def _markers(arr, rng, n=30):
    seg = rng.integers(0, arr.n_segments, n).astype(np.int64)
    off = rng.normal(0, 0.1, (n, 3))
    return seg, off


def _residuals(arr, root, quats, seg, off, z):
    rot, start, _ = fk(arr, root, quats)
    p = np.empty((len(seg), 3))
    marker_positions(start, rot, arr.body, seg, off, p)
    return (p - z).ravel()


def test_marker_jacobian_matches_finite_differences_in_the_triangle_the_solver_reads():
    _, arr, root, quats, rng = random_pose()
    seg, off = _markers(arr, rng)
    z = rng.normal(0, 0.5, (len(seg), 3))
    pairs = np.arange(len(seg), dtype=np.int64)
    rot, start, _ = fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    marker_normal_equations(root, start, rot, arr.for_kernels(), seg, off, pairs, z, 0.0, h, g)
    jac = numeric_jacobian(
        lambda dx: _residuals(arr, *_moved(arr, root, quats, dx), seg, off, z), arr.dof
    )
    r = _residuals(arr, root, quats, seg, off, z)
    np.testing.assert_allclose(g, jac.T @ r, atol=1e-6)
    read = read_by_solver(arr.dof)
    np.testing.assert_allclose(h[read], (jac.T @ jac)[read], atol=1e-6)


def test_joint_limit_jacobian_matches_finite_differences():
    _, arr, root, quats, _ = random_pose(1)
    limits = np.zeros_like(arr.limits)  # every joint outside its (empty) range
    w = 3.0

    def residual(dx):
        r2, q2 = _moved(arr, root, quats, dx)
        out = np.empty((arr.n_bodies - 1, 3))
        for b in range(1, arr.n_bodies):
            quat_log(q2[b], out[b - 1])
        return np.sqrt(w) * out.ravel()

    rot, _, _ = fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    cost = limit_cost(quats, rot, arr.body_parent, limits, w, h, g, True)
    jac = numeric_jacobian(residual, arr.dof)
    r = residual(np.zeros(arr.dof))
    assert cost == pytest.approx(r @ r)
    np.testing.assert_allclose(g, jac.T @ r, atol=1e-6)
    np.testing.assert_allclose(h, jac.T @ jac, atol=1e-6)


def test_tree_cholesky_solves_like_a_dense_solver():
    _, arr, root, quats, rng = random_pose(4)
    seg, off = _markers(arr, rng, n=60)
    z = rng.normal(0, 0.5, (len(seg), 3))
    rot, start, _ = fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    pairs = np.arange(len(seg), dtype=np.int64)
    marker_normal_equations(root, start, rot, arr.for_kernels(), seg, off, pairs, z, 0.0, h, g)
    h += 1e-3 * np.eye(arr.dof)
    read = read_by_solver(arr.dof)  # what the normal equations fill
    full = np.where(read, h, h.T)
    expect = np.linalg.solve(full, g)
    out = np.empty(arr.dof)
    tree_cholesky_solve(h.copy(), g.copy(), arr.anc, out)
    np.testing.assert_allclose(out, expect, rtol=1e-8, atol=1e-10)


def test_the_quick_limit_test_only_passes_rotations_that_lie_within_their_limits():
    """limit_cost skips the arctangent for a body the bound puts inside its limits: on
    random rotations and limits, every such body's exact rotation vector is inside, and
    the bound is not so loose that it never applies."""
    from scipy.spatial.transform import Rotation

    from tracker.kernels.solve import _surely_within

    rng = np.random.default_rng(3)
    quick = 0
    for _ in range(4000):
        rv = rng.normal(0, 0.6, 3)
        q = Rotation.from_rotvec(rv).as_quat(scalar_first=True) * rng.uniform(0.5, 2.0)
        width = np.abs(rng.normal(0, 0.8, (3, 2)))
        lim = np.stack([-width[:, 0], width[:, 1]], axis=1)  # joint limits hold 0 (rest)
        if _surely_within(q, lim):
            quick += 1
            exact = np.empty(3)
            quat_log(q, exact)
            assert np.all(exact >= lim[:, 0]) and np.all(exact <= lim[:, 1])
    assert quick > 500
