"""The unlabeled cloud's cylinder cost (Eq. 6) and the start-frame fit."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount
from tracker.kernels.geometry import best_marked_surface, closest_on_bone
from tracker.kernels.kinematics import apply_increment, forward_kinematics, joint_centres
from tracker.kernels.quaternion import left_jacobian_inverse_rows, rotation_vector
from tracker.kernels.solve import (
    add_joint_row_terms,
    joint_row,
    limit_cost,
    tree_cholesky_solve,
)


@njit(cache=True)
def cloud_normal_equations(obs, use, root, start, end, rot, sk, scale, weight, h, g, accumulate):
    """Robust cost of unlabeled observations against their best-fitting cylinder surface,
    rho(d - W) = scale^2 log(1 + ((d - W) / scale)^2), times ``weight``; with
    ``accumulate``, its Gauss-Newton terms (IRLS weights) are added into h and g.
    Moving a bone rigidly moves its closest point q: d(d) = -n . (dx + sum_a dw_a x (q - c_a))."""
    if obs.shape[0] == 0:  # the per-frame solve's case: nothing to allocate or add
        return 0.0
    widths, body, body_seg, anc = sk.widths, sk.body, sk.body_seg, sk.anc
    n = h.shape[0]
    depth = anc.shape[1]
    jac = np.empty(n)
    nz = np.empty(3 + 3 * depth, dtype=np.int64)  # the unknowns a point's row can touch
    q = np.empty(3)
    c = joint_centres(root, start, body_seg)
    nrm = np.empty(3)
    cost = 0.0
    for i in range(obs.shape[0]):
        if not use[i]:
            continue
        s, _ = best_marked_surface(obs[i], start, end, widths, sk.marker_limit)
        d = closest_on_bone(obs[i], start[s], end[s], q)
        r = d - widths[s]
        cost += weight * scale * scale * np.log1p((r / scale) ** 2)
        if not accumulate or d < 1e-9:
            continue
        w = weight / (1.0 + (r / scale) ** 2)
        for k in range(3):
            nrm[k] = (obs[i, k] - q[k]) / d
        jac[:] = 0.0
        jac[0], jac[1], jac[2] = -nrm[0], -nrm[1], -nrm[2]
        b = body[s]
        m = 0
        nz[0], nz[1], nz[2] = 0, 1, 2
        while m < depth and anc[b, m] >= 0:
            a = anc[b, m]
            wx, wy, wz = q[0] - c[a, 0], q[1] - c[a, 1], q[2] - c[a, 2]
            o = 3 + 3 * a  # -(w x n)
            jac[o] = -(wy * nrm[2] - wz * nrm[1])
            jac[o + 1] = -(wz * nrm[0] - wx * nrm[2])
            jac[o + 2] = -(wx * nrm[1] - wy * nrm[0])
            nz[3 + 3 * m], nz[4 + 3 * m], nz[5 + 3 * m] = o, o + 1, o + 2
            m += 1
        # J^T W J along the chain only (every other entry of the row is zero, and adding
        # w jac[x] * 0 changes no entry of h), and of it only what tree_cholesky_solve reads:
        # blocks with the ancestor as row, the lower triangle of diagonal blocks. nz holds
        # the translation, then the chain's blocks nearest first (highest offset first), so
        # for a row in chain block p = a // 3 >= 1 those are the columns 3 .. a; for a
        # translation row, 0 .. a and every rotation.
        nnz = 3 + 3 * m
        for a in range(nnz):
            x = nz[a]
            if jac[x] == 0.0:
                continue
            g[x] += w * jac[x] * r
            if a < 3:
                for e in range(a + 1):
                    y = nz[e]
                    h[x, y] += w * jac[x] * jac[y]
            for e in range(3, nnz if a < 3 else a + 1):
                y = nz[e]
                h[x, y] += w * jac[x] * jac[y]
    return cost


@njit(cache=True)
def rigid_normal_equations(obs, root, start, end, sk, scale, h, g):
    """:func:`cloud_normal_equations` for the root's six degrees of freedom alone (the
    joints held): translation, then rotation about the root, into the 6 x 6 h and g."""
    q = np.empty(3)
    nrm = np.empty(3)
    jac = np.empty(6)
    cost = 0.0
    for i in range(obs.shape[0]):
        s, _ = best_marked_surface(obs[i], start, end, sk.widths, sk.marker_limit)
        d = closest_on_bone(obs[i], start[s], end[s], q)
        r = d - sk.widths[s]
        cost += scale * scale * np.log1p((r / scale) ** 2)
        if d < 1e-9:
            continue
        w = 1.0 / (1.0 + (r / scale) ** 2)
        for k in range(3):
            nrm[k] = (obs[i, k] - q[k]) / d
        wx, wy, wz = q[0] - root[0], q[1] - root[1], q[2] - root[2]
        jac[0], jac[1], jac[2] = -nrm[0], -nrm[1], -nrm[2]
        jac[3] = -(wy * nrm[2] - wz * nrm[1])
        jac[4] = -(wz * nrm[0] - wx * nrm[2])
        jac[5] = -(wx * nrm[1] - wy * nrm[0])
        for a in range(6):
            g[a] += w * jac[a] * r
            for e in range(a + 1):
                h[a, e] += w * jac[a] * jac[e]
    return cost


@no_refcount
def _solve_small(h, g, out):
    """Solve the small symmetric positive definite h x = g (lower triangle read) by a
    dense Cholesky; h is overwritten."""
    n = h.shape[0]
    for c in range(n):
        v = h[c, c]
        for k in range(c):
            v -= h[c, k] * h[c, k]
        h[c, c] = np.sqrt(max(v, 1e-300))
        for r in range(c + 1, n):
            v = h[r, c]
            for k in range(c):
                v -= h[r, k] * h[c, k]
            h[r, c] = v / h[c, c]
    for r in range(n):
        v = g[r]
        for k in range(r):
            v -= h[r, k] * out[k]
        out[r] = v / h[r, r]
    for r in range(n - 1, -1, -1):
        v = out[r]
        for k in range(r + 1, n):
            v -= h[k, r] * out[k]
        out[r] = v / h[r, r]


@njit(cache=True)
def fit_rigid(root, quats, sk, obs, fit, rot, start, end):
    """:func:`fit_cloud` with every joint held as it is: Gauss-Newton on the root's six
    degrees of freedom only, a 6 x 6 solve per iteration instead of the whole tree's (the
    joint limits and the pull to rest do not change). Updates root and quats[0] in place;
    returns the robust cost."""
    parent, body, bones, body_parent = sk.parent, sk.body, sk.bones, sk.body_parent
    h = np.empty((6, 6))
    g = np.empty(6)
    d6 = np.empty(6)
    dx = np.zeros(3 + 3 * quats.shape[0])
    cost = 0.0
    for it in range(fit.n_iter + 1):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h[:, :] = 0.0
        g[:] = 0.0
        cost = rigid_normal_equations(obs, root, start, end, sk, fit.scale, h, g)
        if it == fit.n_iter:
            break
        for i in range(6):
            h[i, i] += fit.damping
            g[i] = -g[i]
        _solve_small(h, g, d6)
        step = 0.0
        for i in range(6):
            dx[i] = d6[i]
            step = max(step, abs(d6[i]))
        apply_increment(
            root, quats, rot, body_parent, dx, min(1.0, fit.max_step / max(step, 1e-12))
        )
    return cost


@njit(cache=True)
def fit_cloud(root, quats, sk, obs, fit, rot, start, end):
    """Fit a pose to an unlabeled cloud (Eq. 6): robust Gauss-Newton on the distance of
    every observation to the best-fitting cylinder surface, with joint limits and a weak
    pull of every joint towards rest. ``fit`` is a :class:`~tracker.tracking.records.CloudFit`.
    Updates root and quats in place; returns the robust cost."""
    parent, body, bones, body_parent, anc = sk.parent, sk.body, sk.bones, sk.body_parent, sk.anc
    limits, limit_weight, prior_weight = sk.limits, fit.limit_weight, fit.prior_weight
    n_iter, damping, scale = fit.n_iter, fit.damping, fit.scale
    n = 3 + 3 * quats.shape[0]
    h = np.empty((n, n))
    g = np.empty(n)
    dx = np.empty(n)
    use = np.ones(obs.shape[0], dtype=np.bool_)
    cost = 0.0
    for it in range(n_iter + 1):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h[:, :] = 0.0
        g[:] = 0.0
        last = it == n_iter
        cost = cloud_normal_equations(
            obs, use, root, start, end, rot, sk, scale, 1.0, h, g, not last
        )
        if last:
            break
        limit_cost(quats, rot, body_parent, limits, limit_weight, h, g, True)
        for b in range(1, quats.shape[0]):  # weak prior: joints near rest
            q = quats[b]
            r0, r1, r2 = rotation_vector(q[0], q[1], q[2], q[3])
            jl = left_jacobian_inverse_rows(r0, r1, r2)
            p = rot[body_parent[b]]
            for i, ri in ((0, r0), (1, r1), (2, r2)):
                add_joint_row_terms(joint_row(jl, i, p), ri, prior_weight, 3 + 3 * b, h, g)
        for i in range(n):
            h[i, i] += damping
            g[i] = -g[i]
        tree_cholesky_solve(h, g, anc, dx)
        step = 0.0
        for i in range(n):
            step = max(step, abs(dx[i]))
        apply_increment(
            root, quats, rot, body_parent, dx, min(1.0, fit.max_step / max(step, 1e-12))
        )
    return cost
