"""Analytic Jacobians of the tracker's kernels against finite differences."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracker.body.model import SkeletonArrays
from tracker.body.template import load_template
from tracker.kernels.kinematics import apply_increment, forward_kinematics, marker_positions
from tracker.kernels.pose import solve_pose
from tracker.kernels.quaternion import left_jacobian_inverse, quat_log
from tracker.kernels.solve import limit_cost, marker_normal_equations, tree_cholesky_solve
from tracker.tracking.records import new_markers
from tracker.tracking.settings import TrackerSettings, kernel_settings

EPS = 1e-6


def _setup(seed=0, name="sheep"):
    sk = load_template(name).skeleton()
    arr = SkeletonArrays.from_skeleton(sk)
    rng = np.random.default_rng(seed)
    rv = rng.normal(0, 0.4, (arr.n_bodies, 3))
    quats = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    root = rng.normal(size=3)
    return sk, arr, root, quats, rng


def _fk(arr, root, quats):
    nb, ns = arr.n_bodies, arr.n_segments
    rot, start, end = np.empty((nb, 3, 3)), np.empty((ns, 3)), np.empty((ns, 3))
    forward_kinematics(root, quats, arr.parent, arr.body, arr.bones, rot, start, end)
    return rot, start, end


def _moved(arr, root, quats, dx):
    root, quats = root.copy(), quats.copy()
    rot, _, _ = _fk(arr, root, quats)
    apply_increment(root, quats, rot, arr.body_parent, dx, 1.0)
    return root, quats


def _markers(arr, rng, n=30):
    seg = rng.integers(0, arr.n_segments, n).astype(np.int64)
    off = rng.normal(0, 0.1, (n, 3))
    return seg, off


def _residuals(arr, root, quats, seg, off, z):
    rot, start, _ = _fk(arr, root, quats)
    p = np.empty((len(seg), 3))
    marker_positions(start, rot, arr.body, seg, off, p)
    return (p - z).ravel()


def _numeric_jacobian(fun, n):
    cols = []
    for i in range(n):
        dx = np.zeros(n)
        dx[i] = EPS
        plus = fun(dx)
        dx[i] = -EPS
        cols.append((plus - fun(dx)) / (2 * EPS))
    return np.stack(cols, axis=1)


def test_marker_jacobian_matches_finite_differences():
    _, arr, root, quats, rng = _setup()
    seg, off = _markers(arr, rng)
    z = rng.normal(0, 0.5, (len(seg), 3))
    pairs = np.arange(len(seg), dtype=np.int64)
    rot, start, _ = _fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    marker_normal_equations(root, start, rot, arr.for_kernels(), seg, off, pairs, z, 0.0, h, g)
    jac = _numeric_jacobian(
        lambda dx: _residuals(arr, *_moved(arr, root, quats, dx), seg, off, z), arr.dof
    )
    r = _residuals(arr, root, quats, seg, off, z)
    np.testing.assert_allclose(g, jac.T @ r, atol=1e-6)
    np.testing.assert_allclose(h, jac.T @ jac, atol=1e-6)


def test_joint_limit_jacobian_matches_finite_differences():
    _, arr, root, quats, _ = _setup(1)
    limits = np.zeros_like(arr.limits)  # every joint outside its (empty) range
    w = 3.0

    def residual(dx):
        r2, q2 = _moved(arr, root, quats, dx)
        out = np.empty((arr.n_bodies - 1, 3))
        for b in range(1, arr.n_bodies):
            quat_log(q2[b], out[b - 1])
        return np.sqrt(w) * out.ravel()

    rot, _, _ = _fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    cost = limit_cost(quats, rot, arr.body_parent, limits, w, h, g, True)
    jac = _numeric_jacobian(residual, arr.dof)
    r = residual(np.zeros(arr.dof))
    assert cost == pytest.approx(r @ r)
    np.testing.assert_allclose(g, jac.T @ r, atol=1e-6)
    np.testing.assert_allclose(h, jac.T @ jac, atol=1e-6)


def test_left_jacobian_inverse_matches_finite_differences():
    rng = np.random.default_rng(2)
    for phi in [rng.normal(0, 1, 3), np.array([1e-6, 0, 2e-6]), np.array([0, 2.9, 0.1])]:
        jl = np.empty((3, 3))
        left_jacobian_inverse(phi, jl)
        qphi = Rotation.from_rotvec(phi)

        def log_of(u, qphi=qphi):
            return (Rotation.from_rotvec(u) * qphi).as_rotvec()

        num = _numeric_jacobian(log_of, 3)
        np.testing.assert_allclose(jl, num, atol=1e-5)


def test_pose_solve_recovers_a_known_pose():
    sk, arr, root, quats, rng = _setup(3)
    seg = np.repeat(np.arange(arr.n_segments), 3).astype(np.int64)
    off = rng.normal(0, 0.08, (len(seg), 3))
    rot, start, _ = _fk(arr, root, quats)
    z = np.empty((len(seg), 3))
    marker_positions(start, rot, arr.body, seg, off, z)
    noisy_root = root + 0.01
    noisy_q = Rotation.from_rotvec(
        Rotation.from_quat(quats, scalar_first=True).as_rotvec()
        + rng.normal(0, 0.03, (arr.n_bodies, 3))
    ).as_quat(scalar_first=True)
    free = np.full_like(arr.limits, 0.0)
    free[:, :, 0], free[:, :, 1] = -10, 10
    rot2, start2, end2 = np.empty_like(rot), np.empty_like(start), np.empty_like(start)
    kcfg = kernel_settings(TrackerSettings(n_iter=8, damping=1e-9, limit_weight=1.0), 100.0)
    pairs = np.arange(len(seg), dtype=np.int64)
    mk = new_markers(len(seg))._replace(seg=seg, off=off)
    sk_free = arr.for_kernels()._replace(limits=free)
    cost = solve_pose(noisy_root, noisy_q, sk_free, mk, pairs, z, kcfg.solve, rot2, start2, end2)
    assert cost < 1e-12
    np.testing.assert_allclose(start2, start, atol=1e-6)


def test_tree_cholesky_solves_like_a_dense_solver():
    _, arr, root, quats, rng = _setup(4)
    seg, off = _markers(arr, rng, n=60)
    z = rng.normal(0, 0.5, (len(seg), 3))
    rot, start, _ = _fk(arr, root, quats)
    h, g = np.zeros((arr.dof, arr.dof)), np.zeros(arr.dof)
    pairs = np.arange(len(seg), dtype=np.int64)
    marker_normal_equations(root, start, rot, arr.for_kernels(), seg, off, pairs, z, 0.0, h, g)
    h += 1e-3 * np.eye(arr.dof)
    expect = np.linalg.solve(h, g)
    out = np.empty(arr.dof)
    tree_cholesky_solve(h.copy(), g.copy(), arr.anc, out)
    np.testing.assert_allclose(out, expect, rtol=1e-8, atol=1e-10)
