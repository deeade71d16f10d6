"""Pieces of the Gauss-Newton pose solves: the tree-sparse Cholesky, the joint-limit cost
l(C_t), and the marker residuals' cost and normal equations."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount
from tracker.kernels.kinematics import joint_centres
from tracker.kernels.quaternion import left_jacobian_inverse_rows, rotation_vector


@no_refcount
def _chain_length(j, anc):
    """How many unknown blocks body j's row couples with: its ancestors and the root
    translation; none for the translation (j = -1)."""
    if j < 0:
        return 0
    m = 0
    for q in range(1, anc.shape[1]):
        if anc[j, q] < 0:
            break
        m += 1
    return m + 1


@no_refcount
def _chain_offset(j, q, m, anc):
    """Offset in the unknowns of the q-th of body j's ``m`` chain blocks: its ancestors
    nearest first, then the root translation (0)."""
    return 0 if q == m - 1 else 3 + 3 * anc[j, q + 1]


@no_refcount
def tree_cholesky_solve(h, g, anc, out):
    """Solve h x = g where h has the tree's sparsity: block (a, b) is non-zero only when
    body a is an ancestor of body b or the reverse; the root translation (first three
    unknowns) couples with everything. Eliminating leaves first creates no fill-in, so the
    cost is sum over bodies of depth^2 3x3 blocks instead of a dense (3 + 3 n)^3 / 6.
    Reads only the blocks with an ancestor (or the translation) as row and a descendant as
    column, and the lower triangle of each diagonal block (bodies are numbered parents
    first, so these are the upper off-diagonal blocks); overwrites them with the factor.
    ``out`` holds the forward substitution's y until the back substitution overwrites each
    node's share with x (``out`` may be ``g``)."""
    nb = anc.shape[0]
    # node j: body j at 3 + 3 j, or the root translation (j = -1) at 0; the ancestors of body j are
    # anc[j, 1:] followed by the translation (see _chain_offset).
    y = out
    for i in range(g.shape[0]):
        y[i] = g[i]
    for step in range(nb + 1):
        j = nb - 1 - step  # bodies from the deepest index down, the translation (-1) last
        oj = 0 if j < 0 else 3 + 3 * j
        # 3x3 Cholesky of the diagonal block (lower, in place)
        for c in range(3):
            sdiag = h[oj + c, oj + c]
            for k in range(c):
                sdiag -= h[oj + c, oj + k] ** 2
            sdiag = np.sqrt(max(sdiag, 1e-300))
            h[oj + c, oj + c] = sdiag
            for r in range(c + 1, 3):
                v = h[oj + r, oj + c]
                for k in range(c):
                    v -= h[oj + r, oj + k] * h[oj + c, oj + k]
                h[oj + r, oj + c] = v / sdiag
        # the factor's diagonal block, and the forward substitution for this node:
        # y_j = L_jj^-1 y_j (then y_a -= L_aj y_j below, as each L_aj is made)
        l00, l10, l11 = h[oj, oj], h[oj + 1, oj], h[oj + 1, oj + 1]
        l20, l21, l22 = h[oj + 2, oj], h[oj + 2, oj + 1], h[oj + 2, oj + 2]
        y0 = y[oj] / l00
        y1 = (y[oj + 1] - l10 * y0) / l11
        y2 = (y[oj + 2] - l20 * y0 - l21 * y1) / l22
        y[oj], y[oj + 1], y[oj + 2] = y0, y1, y2
        m = _chain_length(j, anc)
        # L_aj = H_aj L_jj^-T (rows of the ancestor block, solved against L_jj)
        for q in range(m):
            oa = _chain_offset(j, q, m, anc)
            for r in range(3):
                x0 = h[oa + r, oj] / l00
                x1 = (h[oa + r, oj + 1] - x0 * l10) / l11
                x2 = (h[oa + r, oj + 2] - x0 * l20 - x1 * l21) / l22
                h[oa + r, oj], h[oa + r, oj + 1], h[oa + r, oj + 2] = x0, x1, x2
                y[oa + r] = y[oa + r] - x0 * y0 - x1 * y1 - x2 * y2
        # H_ba -= L_bj L_aj^T for ancestor pairs, a eliminated before b (stored at rows b).
        # The L blocks (column block j) stay fixed meanwhile, so they are read once into
        # scalars; each entry still sums its three products in the same order.
        for q in range(m):
            oa = _chain_offset(j, q, m, anc)
            a00, a01, a02 = h[oa, oj], h[oa, oj + 1], h[oa, oj + 2]
            a10, a11, a12 = h[oa + 1, oj], h[oa + 1, oj + 1], h[oa + 1, oj + 2]
            a20, a21, a22 = h[oa + 2, oj], h[oa + 2, oj + 1], h[oa + 2, oj + 2]
            for p in range(q, m):
                ob = _chain_offset(j, p, m, anc)
                for r in range(3):
                    b0, b1, b2 = h[ob + r, oj], h[ob + r, oj + 1], h[ob + r, oj + 2]
                    h[ob + r, oa] -= 0.0 + b0 * a00 + b1 * a01 + b2 * a02
                    if oa != ob or r >= 1:
                        h[ob + r, oa + 1] -= 0.0 + b0 * a10 + b1 * a11 + b2 * a12
                    if oa != ob or r == 2:
                        h[ob + r, oa + 2] -= 0.0 + b0 * a20 + b1 * a21 + b2 * a22
    # back substitution, root first: x_j = L_jj^-T (y_j - sum_a L_aj^T x_a)
    for jj in range(-1, nb):
        oj = 0 if jj < 0 else 3 + 3 * jj
        m = _chain_length(jj, anc)
        v0, v1, v2 = y[oj], y[oj + 1], y[oj + 2]
        for q in range(m):
            oa = _chain_offset(jj, q, m, anc)
            x0, x1, x2 = out[oa], out[oa + 1], out[oa + 2]
            v0 = v0 - h[oa, oj] * x0 - h[oa + 1, oj] * x1 - h[oa + 2, oj] * x2
            v1 = v1 - h[oa, oj + 1] * x0 - h[oa + 1, oj + 1] * x1 - h[oa + 2, oj + 1] * x2
            v2 = v2 - h[oa, oj + 2] * x0 - h[oa + 1, oj + 2] * x1 - h[oa + 2, oj + 2] * x2
        out[oj + 2] = v2 / h[oj + 2, oj + 2]
        out[oj + 1] = (v1 - h[oj + 2, oj + 1] * out[oj + 2]) / h[oj + 1, oj + 1]
        out[oj] = (v0 - h[oj + 1, oj] * out[oj + 1] - h[oj + 2, oj] * out[oj + 2]) / h[oj, oj]


@no_refcount
def _excess(r, lim):
    """How far r lies outside the range lim = (low, high); 0 inside."""
    if r > lim[1]:
        return r - lim[1]
    if r < lim[0]:
        return r - lim[0]
    return 0.0


@no_refcount
def _violation(r0, r1, r2, lim):
    """Per-axis excess of rotation vector (r0, r1, r2) over its (3, 2) limits, and its sum
    of squares, as (sum, e0, e1, e2)."""
    e0, e1, e2 = _excess(r0, lim[0]), _excess(r1, lim[1]), _excess(r2, lim[2])
    return 0.0 + e0 * e0 + e1 * e1 + e2 * e2, e0, e1, e2


@no_refcount
def _surely_within(q, lim):
    """Whether quaternion q's rotation vector certainly lies inside its (3, 2) limits, told
    without the arctangent that computing it takes (the slowest step of l(C_t)). With w >= 0,
    component i of the vector is 2 atan2(s, w) x_i / s (s = |(x, y, z)|), and atan(t) <= t
    puts it between 0 and 2 x_i / w. A bound widened far beyond rounding that lies inside
    the limits means no excess; anything else is left to the exact test."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    if w < 0.5:  # beyond about 120 degrees the bound is loose: not worth it
        return False
    widen = 2.0 * (1.0 + 1e-9) / w
    for i, v in ((0, x), (1, y), (2, z)):
        far = widen * v
        if v >= 0.0:
            if lim[i, 0] > 0.0 or far >= lim[i, 1]:
                return False
        elif lim[i, 1] < 0.0 or far <= lim[i, 0]:
            return False
    return True


@no_refcount
def limit_cost(quats, rot, body_parent, limits, weight, h, g, accumulate):
    """Quadratic joint-limit cost l(C_t) (rotation vector outside its range), and its
    Gauss-Newton terms added into h and g when ``accumulate``."""
    cost = 0.0
    for b in range(1, quats.shape[0]):
        q, lim = quats[b], limits[b]
        if _surely_within(q, lim):
            continue
        r0, r1, r2 = rotation_vector(q[0], q[1], q[2], q[3])
        viol, e0, e1, e2 = _violation(r0, r1, r2, lim)
        th = np.sqrt(r0**2 + r1**2 + r2**2)
        if viol > 0.0 and th > 0.5 * np.pi:
            # near half a turn the same rotation is also (th - 2 pi) about the same axis:
            # measure the limits on whichever branch lies nearer the allowed box
            k = 1.0 - 2.0 * np.pi / th
            a0, a1, a2 = k * r0, k * r1, k * r2
            if _violation(a0, a1, a2, lim)[0] < viol:
                r0, r1, r2 = a0, a1, a2
                viol, e0, e1, e2 = _violation(r0, r1, r2, lim)
        if viol == 0.0:
            continue
        cost += weight * viol
        if not accumulate:
            continue
        jl = left_jacobian_inverse_rows(r0, r1, r2)
        p = rot[body_parent[b]]
        for i in range(3):  # each component, weighted by its excess e_i
            ei = e0 if i == 0 else (e1 if i == 1 else e2)
            if ei != 0.0:
                add_joint_row_terms(joint_row(jl, i, p), ei, weight, 3 + 3 * b, h, g)
    return cost


@no_refcount
def joint_row(jl, i, p):
    """Row i of J_l^{-1} W_p^T, as a tuple: how component i of a joint's rotation vector
    moves with a small turn of its body (``jl``: the nine entries of
    :func:`~tracker.kernels.quaternion.left_jacobian_inverse_rows`, ``p``: the parent
    body's rotation W_p)."""
    j0, j1, j2 = jl[3 * i], jl[3 * i + 1], jl[3 * i + 2]
    return (
        j0 * p[0, 0] + j1 * p[0, 1] + j2 * p[0, 2],
        j0 * p[1, 0] + j1 * p[1, 1] + j2 * p[1, 2],
        j0 * p[2, 0] + j1 * p[2, 1] + j2 * p[2, 2],
    )


@no_refcount
def add_joint_row_terms(a, residual, weight, o, h, g):
    """Gauss-Newton terms of ``weight * residual**2`` for a residual with gradient row
    ``a`` (3,) on the three unknowns from ``o``: ``weight a residual`` into g,
    ``weight a a^T`` into h."""
    for j in range(3):
        g[o + j] += weight * a[j] * residual
        for k in range(3):
            h[o + j, o + k] += weight * a[j] * a[k]


@njit(cache=True)
def marker_normal_equations(root, start, rot, sk, mk_seg, mk_off, pair_mk, pair_z, huber, h, g):
    """Sum of squared residuals p_k(C) - z of the associated pairs, and J^T W J, J^T W r
    with Huber weights W (threshold ``huber`` metres; 0 for plain least squares); ``sk`` is
    the skeleton's :class:`~tracker.body.model.KernelSkeleton`.

    A marker on body b moves with the root translation and the rotations of b and its
    ancestors a: d p = dx + sum_a dw_a x (p - c_a), c_a the joint of a. Blocks are filled
    only along that ancestor chain: the normal equations are as sparse as the tree.
    """
    body, body_seg, anc = sk.body, sk.body_seg, sk.anc
    depth = anc.shape[1]
    v = np.empty((depth, 3))
    c = joint_centres(root, start, body_seg)
    p = np.empty(3)
    cost = 0.0
    for n in range(pair_mk.shape[0]):
        k = pair_mk[n]
        s = mk_seg[k]
        b = body[s]
        r = rot[b]
        o = mk_off[k]
        for i in range(3):
            p[i] = start[s, i] + r[i, 0] * o[0] + r[i, 1] * o[1] + r[i, 2] * o[2]
        rx, ry, rz = p[0] - pair_z[n, 0], p[1] - pair_z[n, 1], p[2] - pair_z[n, 2]
        r2 = rx * rx + ry * ry + rz * rz
        cost += r2
        w = 1.0
        if huber > 0.0 and r2 > huber * huber:
            w = huber / np.sqrt(r2)
        rx, ry, rz = w * rx, w * ry, w * rz
        m = 0
        while m < depth and anc[b, m] >= 0:
            a = anc[b, m]
            v[m, 0], v[m, 1], v[m, 2] = p[0] - c[a, 0], p[1] - c[a, 1], p[2] - c[a, 2]
            m += 1
        g[0] += rx
        g[1] += ry
        g[2] += rz
        h[0, 0] += w
        h[1, 1] += w
        h[2, 2] += w
        for i in range(m):
            oi = 3 + 3 * anc[b, i]
            vx, vy, vz = v[i, 0], v[i, 1], v[i, 2]
            # J_a^T r = v x r
            g[oi] += vy * rz - vz * ry
            g[oi + 1] += vz * rx - vx * rz
            g[oi + 2] += vx * ry - vy * rx
            # translation-rotation block: J_t^T J_a = -[v]x
            h[0, oi + 1] += w * vz
            h[0, oi + 2] -= w * vy
            h[1, oi] -= w * vz
            h[1, oi + 2] += w * vx
            h[2, oi] += w * vy
            h[2, oi + 1] -= w * vx
            for j in range(i + 1):  # the blocks tree_cholesky_solve reads (see there)
                oj = 3 + 3 * anc[b, j]
                # J_a^T J_b = (v_a . v_b) I - v_b v_a^T
                jx, jy, jz = v[j, 0], v[j, 1], v[j, 2]
                wd = w * (vx * jx + vy * jy + vz * jz)
                for x, jv in ((0, jx), (1, jy), (2, jz)):
                    wj = w * jv
                    h[oi + x, oj] -= wj * vx
                    h[oi + x, oj + 1] -= wj * vy
                    h[oi + x, oj + 2] -= wj * vz
                    h[oi + x, oj + x] += wd
    # mirror the translation-rotation blocks (the rotation blocks of a body and its
    # ancestors are filled with the ancestor as row, the descendant as column, only)
    for i in range(3):
        for j in range(3, h.shape[0]):
            h[j, i] = h[i, j]
    return cost


@no_refcount
def step_scale(dx, max_shift, max_turn):
    """Shrink a step so no body turns more than ``max_turn`` rad and the root moves at most
    ``max_shift`` m."""
    worst = np.sqrt(dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2) / max_shift
    for b in range(3, dx.shape[0], 3):
        worst = max(worst, np.sqrt(dx[b] ** 2 + dx[b + 1] ** 2 + dx[b + 2] ** 2) / max_turn)
    return 1.0 if worst <= 1.0 else 1.0 / worst


@no_refcount
def marker_cost(start, rot, body, mk_seg, mk_off, pair_mk, pair_z, huber):
    """Robust (Huber) cost of the marker residuals, for accepting or rejecting a step."""
    cost = 0.0
    for n in range(pair_mk.shape[0]):
        k = pair_mk[n]
        s = mk_seg[k]
        r = rot[body[s]]
        o = mk_off[k]
        r2 = 0.0
        for i in range(3):
            d = start[s, i] + r[i, 0] * o[0] + r[i, 1] * o[1] + r[i, 2] * o[2] - pair_z[n, i]
            r2 += d * d
        if huber > 0.0 and r2 > huber * huber:
            cost += 2.0 * huber * np.sqrt(r2) - huber * huber
        else:
            cost += r2
    return cost
