"""The compiled hot loops of the tracker and the simulator, all in one place.

Plain array functions (no objects) so numba compiles them once and caches them on disk.
Conventions: quaternions are (w, x, y, z), unit length expected (normalised here anyway);
segment arrays are in topological order (a parent before its children), as
:class:`tracker.body.template.Template` guarantees.
"""

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False)
def quat_to_matrix(q, out):
    """Rotation matrix of quaternion ``q`` (normalised on the fly) into ``out`` (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n if n > 0.0 else 0.0
    out[0, 0] = 1.0 - s * (y * y + z * z)
    out[0, 1] = s * (x * y - w * z)
    out[0, 2] = s * (x * z + w * y)
    out[1, 0] = s * (x * y + w * z)
    out[1, 1] = 1.0 - s * (x * x + z * z)
    out[1, 2] = s * (y * z - w * x)
    out[2, 0] = s * (x * z - w * y)
    out[2, 1] = s * (y * z + w * x)
    out[2, 2] = 1.0 - s * (x * x + y * y)


@njit(cache=True)
def forward_kinematics(root, quats, parent, body, bones, rot, start, end):
    """Joint positions of one configuration.

    root (3,), quats (n_bodies, 4) local rotations (body 0 is the root, in world),
    parent (n_seg,) parent segment or -1, body (n_seg,) rotating body of each segment,
    bones (n_seg, 3) rest direction times length. Writes rot (n_bodies, 3, 3) world
    rotations, start and end (n_seg, 3) joint positions.
    """
    local = np.empty((3, 3))
    quat_to_matrix(quats[0], rot[0])
    for s in range(parent.shape[0]):
        b = body[s]
        p = parent[s]
        if p < 0:
            start[s, 0] = root[0]
            start[s, 1] = root[1]
            start[s, 2] = root[2]
        else:
            quat_to_matrix(quats[b], local)
            pr = rot[body[p]]
            for i in range(3):
                for j in range(3):
                    rot[b, i, j] = (
                        pr[i, 0] * local[0, j] + pr[i, 1] * local[1, j] + pr[i, 2] * local[2, j]
                    )
            start[s, 0] = end[p, 0]
            start[s, 1] = end[p, 1]
            start[s, 2] = end[p, 2]
        r = rot[b]
        for i in range(3):
            end[s, i] = (
                start[s, i] + r[i, 0] * bones[s, 0] + r[i, 1] * bones[s, 1] + r[i, 2] * bones[s, 2]
            )


@njit(cache=True)
def forward_kinematics_batch(roots, quats, parent, body, bones, rot, start, end):
    """:func:`forward_kinematics` for every frame: roots (T, 3), quats (T, n_bodies, 4)."""
    for t in range(roots.shape[0]):
        forward_kinematics(roots[t], quats[t], parent, body, bones, rot[t], start[t], end[t])


@njit(cache=True)
def point_segment_distance(p, a, b):
    """Distance of point p to the line segment from a to b (the bone)."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    apx, apy, apz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    den = abx * abx + aby * aby + abz * abz
    u = 0.0
    if den > 0.0:
        u = (apx * abx + apy * aby + apz * abz) / den
        u = min(1.0, max(0.0, u))
    dx, dy, dz = apx - u * abx, apy - u * aby, apz - u * abz
    return np.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def segment_segment_distance(p1, q1, p2, q2):
    """Smallest distance between segments p1-q1 and p2-q2 (clamped closest points)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = d1 @ d1
    e = d2 @ d2
    f = d2 @ r
    eps = 1e-12
    if a <= eps and e <= eps:
        s, t = 0.0, 0.0
    elif a <= eps:
        s, t = 0.0, min(1.0, max(0.0, f / e))
    else:
        c = d1 @ r
        if e <= eps:
            t, s = 0.0, min(1.0, max(0.0, -c / a))
        else:
            b = d1 @ d2
            den = a * e - b * b
            s = min(1.0, max(0.0, (b * f - c * e) / den)) if den > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, min(1.0, max(0.0, -c / a))
            elif t > 1.0:
                t, s = 1.0, min(1.0, max(0.0, (b - c) / a))
    diff = (p1 + s * d1) - (p2 + t * d2)
    return np.sqrt(diff @ diff)


@njit(cache=True)
def count_seeing_cameras(
    pos, normal, seg, start, end, widths, cams, axes, cos_fov, max_range, min_facing, out
):
    """How many cameras see each marker: (T, M) counts into ``out``.

    A camera sees a marker when it lies in the camera's field of view and range, the skin
    around the marker faces the camera, and no bone cylinder other than the ones the marker
    sits inside lies between them.
    """
    n_t, n_m = pos.shape[0], pos.shape[1]
    n_c, n_s = cams.shape[0], start.shape[1]
    for t in range(n_t):
        for m in range(n_m):
            p = pos[t, m]
            nrm = normal[t, m]
            inside = np.zeros(n_s, dtype=np.bool_)
            for j in range(n_s):
                if j == seg[m] or point_segment_distance(p, start[t, j], end[t, j]) < widths[j]:
                    inside[j] = True
            count = 0
            for c in range(n_c):
                v = cams[c] - p
                dist = np.sqrt(v @ v)
                if dist > max_range or dist <= 0.0:
                    continue
                v = v / dist
                if -(v @ axes[c]) < cos_fov or v @ nrm < min_facing:
                    continue
                blocked = False
                for j in range(n_s):
                    if inside[j]:
                        continue
                    if segment_segment_distance(p, cams[c], start[t, j], end[t, j]) < widths[j]:
                        blocked = True
                        break
                if not blocked:
                    count += 1
            out[t, m] = count


# ----- rotations ------------------------------------------------------------------------
@njit(cache=True)
def quat_multiply(a, b, out):
    """Hamilton product a * b into ``out`` (w, x, y, z)."""
    w1, x1, y1, z1 = a[0], a[1], a[2], a[3]
    w2, x2, y2, z2 = b[0], b[1], b[2], b[3]
    out[0] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    out[1] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    out[2] = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    out[3] = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2


@njit(cache=True)
def quat_exp(u, out):
    """Unit quaternion of rotation vector ``u``."""
    th = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    if th < 1e-12:
        out[0], out[1], out[2], out[3] = 1.0, 0.5 * u[0], 0.5 * u[1], 0.5 * u[2]
    else:
        s = np.sin(0.5 * th) / th
        out[0], out[1], out[2], out[3] = np.cos(0.5 * th), s * u[0], s * u[1], s * u[2]
    n = np.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2 + out[3] ** 2)
    for i in range(4):
        out[i] /= n


@njit(cache=True)
def quat_log(q, out):
    """Rotation vector (angle in [0, pi]) of quaternion ``q``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = np.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        out[0], out[1], out[2] = 2.0 * x, 2.0 * y, 2.0 * z
        return
    k = 2.0 * np.arctan2(s, w) / s
    out[0], out[1], out[2] = k * x, k * y, k * z


@njit(cache=True)
def left_jacobian_inverse(phi, out):
    """J_l^{-1}(phi) of SO(3): log(exp(u) exp(phi)) = phi + J_l^{-1}(phi) u + O(u^2)."""
    th2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    th = np.sqrt(th2)
    if th < 1e-4:
        c = 1.0 / 12.0 + th2 / 720.0
    else:
        c = (1.0 - 0.5 * th / np.tan(0.5 * th)) / th2
    px, py, pz = phi[0], phi[1], phi[2]
    # I - 0.5 [phi]x + c [phi]x^2, with [phi]x^2 = phi phi^T - th2 I
    out[0, 0] = 1.0 + c * (px * px - th2)
    out[1, 1] = 1.0 + c * (py * py - th2)
    out[2, 2] = 1.0 + c * (pz * pz - th2)
    out[0, 1] = 0.5 * pz + c * px * py
    out[1, 0] = -0.5 * pz + c * px * py
    out[0, 2] = -0.5 * py + c * px * pz
    out[2, 0] = 0.5 * py + c * px * pz
    out[1, 2] = 0.5 * px + c * py * pz
    out[2, 1] = -0.5 * px + c * py * pz


@njit(cache=True)
def apply_increment(root, quats, rot, body_parent, dx, scale):
    """Move a configuration by ``scale * dx``: dx[:3] translates the root, dx[3+3b:6+3b]
    rotates body b's subtree about its joint by a world-frame rotation vector. ``rot``
    holds the world rotations the increment was linearised at."""
    q = np.empty(4)
    e = np.empty(4)
    u = np.empty(3)
    for i in range(3):
        root[i] += scale * dx[i]
    for b in range(quats.shape[0]):
        w0, w1, w2 = scale * dx[3 + 3 * b], scale * dx[4 + 3 * b], scale * dx[5 + 3 * b]
        if w0 == 0.0 and w1 == 0.0 and w2 == 0.0:
            continue
        if b == 0:
            u[0], u[1], u[2] = w0, w1, w2
        else:  # to the parent's frame: L_b <- exp(W_p^T w) L_b
            p = rot[body_parent[b]]
            for i in range(3):
                u[i] = p[0, i] * w0 + p[1, i] * w1 + p[2, i] * w2
        quat_exp(u, e)
        quat_multiply(e, quats[b], q)
        n = np.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
        for i in range(4):
            quats[b, i] = q[i] / n


@njit(cache=True)
def _ancestor_offsets(j, anc, chain):
    """Offsets in the unknowns of body j's ancestors, nearest first, then the root
    translation (0); the translation (j = -1) has none. Returns how many."""
    if j < 0:
        return 0
    m = 0
    for q in range(1, anc.shape[1]):
        if anc[j, q] < 0:
            break
        chain[m] = 3 + 3 * anc[j, q]
        m += 1
    chain[m] = 0
    return m + 1


@njit(cache=True)
def tree_cholesky_solve(h, g, anc, out):
    """Solve h x = g where h has the tree's sparsity: block (a, b) is non-zero only when
    body a is an ancestor of body b or the reverse; the root translation (first three
    unknowns) couples with everything. Eliminating leaves first creates no fill-in, so the
    cost is sum over bodies of depth^2 3x3 blocks instead of a dense (3 + 3 n)^3 / 6.
    h (its lower blocks) is overwritten by the factor."""
    nb = anc.shape[0]
    depth = anc.shape[1]
    # node j: body j at 3 + 3 j, or the root translation (j = -1) at 0; the ancestors of body j are
    # anc[j, 1:] followed by the translation (see _ancestor_offsets).
    chain = np.empty(depth + 1, dtype=np.int64)
    y = np.empty(g.shape[0])
    y[:] = g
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
        m = _ancestor_offsets(j, anc, chain)
        # L_aj = H_aj L_jj^-T  (rows of the ancestor block, solved against L_jj)
        for q in range(m):
            oa = chain[q]
            for r in range(3):
                for c in range(3):
                    v = h[oa + r, oj + c]
                    for k in range(c):
                        v -= h[oa + r, oj + k] * h[oj + c, oj + k]
                    h[oa + r, oj + c] = v / h[oj + c, oj + c]
        # H_ba -= L_bj L_aj^T for ancestor pairs, a eliminated before b (stored at rows b)
        for q in range(m):
            oa = chain[q]
            for p in range(q, m):
                ob = chain[p]
                for r in range(3):
                    for c in range(3):
                        if oa == ob and c > r:
                            continue
                        v = 0.0
                        for k in range(3):
                            v += h[ob + r, oj + k] * h[oa + c, oj + k]
                        h[ob + r, oa + c] -= v
        # forward substitution for this node: y_j = L_jj^-1 y_j; y_a -= L_aj y_j
        for r in range(3):
            v = y[oj + r]
            for k in range(r):
                v -= h[oj + r, oj + k] * y[oj + k]
            y[oj + r] = v / h[oj + r, oj + r]
        for q in range(m):
            oa = chain[q]
            for r in range(3):
                for k in range(3):
                    y[oa + r] -= h[oa + r, oj + k] * y[oj + k]
    # back substitution, root first: x_j = L_jj^-T (y_j - sum_a L_aj^T x_a)
    for jj in range(-1, nb):
        oj = 0 if jj < 0 else 3 + 3 * jj
        m = _ancestor_offsets(jj, anc, chain)
        for r in range(3):
            v = y[oj + r]
            for q in range(m):
                oa = chain[q]
                for k in range(3):
                    v -= h[oa + k, oj + r] * out[oa + k]
            y[oj + r] = v
        for r in range(2, -1, -1):
            v = y[oj + r]
            for k in range(r + 1, 3):
                v -= h[oj + k, oj + r] * out[oj + k]
            out[oj + r] = v / h[oj + r, oj + r]


# ----- the tracker's pose solve (Gauss-Newton on marker residuals + joint limits) -------
@njit(cache=True)
def _joint_centre(b, root, start, body_seg, out):
    if b == 0:
        out[0], out[1], out[2] = root[0], root[1], root[2]
    else:
        s = body_seg[b]
        out[0], out[1], out[2] = start[s, 0], start[s, 1], start[s, 2]


@njit(cache=True)
def marker_positions(start, rot, body, mk_seg, mk_off, out):
    """World position of every marker: its segment's start plus the rotated offset."""
    for k in range(mk_seg.shape[0]):
        s = mk_seg[k]
        if s < 0:
            continue
        r = rot[body[s]]
        o = mk_off[k]
        for i in range(3):
            out[k, i] = start[s, i] + r[i, 0] * o[0] + r[i, 1] * o[1] + r[i, 2] * o[2]


@njit(cache=True)
def _violation(rv, lim, e):
    """Per-axis excess of rotation vector rv over its (3, 2) limits into e; sum of squares."""
    total = 0.0
    for i in range(3):
        e[i] = 0.0
        if rv[i] > lim[i, 1]:
            e[i] = rv[i] - lim[i, 1]
        elif rv[i] < lim[i, 0]:
            e[i] = rv[i] - lim[i, 0]
        total += e[i] * e[i]
    return total


@njit(cache=True)
def limit_cost(quats, rot, body_parent, limits, weight, h, g, accumulate):
    """Quadratic joint-limit cost l(C_t) (rotation vector outside its range), and its
    Gauss-Newton terms added into h and g when ``accumulate``."""
    rv = np.empty(3)
    alt = np.empty(3)
    jl = np.empty((3, 3))
    a = np.empty((3, 3))
    e = np.empty(3)
    cost = 0.0
    for b in range(1, quats.shape[0]):
        quat_log(quats[b], rv)
        viol = _violation(rv, limits[b], e)
        th = np.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
        if viol > 0.0 and th > 0.5 * np.pi:
            # near half a turn the same rotation is also (th - 2 pi) about the same axis:
            # measure the limits on whichever branch lies nearer the allowed box
            k = 1.0 - 2.0 * np.pi / th
            for i in range(3):
                alt[i] = k * rv[i]
            if _violation(alt, limits[b], a[0]) < viol:
                rv[:] = alt
                viol = _violation(rv, limits[b], e)
        if viol == 0.0:
            continue
        cost += weight * viol
        if not accumulate:
            continue
        left_jacobian_inverse(rv, jl)
        p = rot[body_parent[b]]
        for i in range(3):  # a = J_l^{-1} W_p^T
            for j in range(3):
                a[i, j] = jl[i, 0] * p[j, 0] + jl[i, 1] * p[j, 1] + jl[i, 2] * p[j, 2]
        o = 3 + 3 * b
        for i in range(3):
            if e[i] == 0.0:
                continue
            for j in range(3):
                g[o + j] += weight * a[i, j] * e[i]
                for k in range(3):
                    h[o + j, o + k] += weight * a[i, j] * a[i, k]
    return cost


@njit(cache=True)
def marker_normal_equations(
    root, start, rot, body, body_seg, anc, mk_seg, mk_off, pair_mk, pair_z, huber, h, g
):
    """Sum of squared residuals p_k(C) - z of the associated pairs, and J^T W J, J^T W r
    with Huber weights W (threshold ``huber`` metres; 0 for plain least squares).

    A marker on body b moves with the root translation and the rotations of b and its
    ancestors a: d p = dx + sum_a dw_a x (p - c_a), c_a the joint of a. Blocks are filled
    only along that ancestor chain: the normal equations are as sparse as the tree.
    """
    depth = anc.shape[1]
    v = np.empty((depth, 3))
    c = np.empty(3)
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
            _joint_centre(anc[b, m], root, start, body_seg, c)
            v[m, 0], v[m, 1], v[m, 2] = p[0] - c[0], p[1] - c[1], p[2] - c[2]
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
            for j in range(m):
                oj = 3 + 3 * anc[b, j]
                # J_a^T J_b = (v_a . v_b) I - v_b v_a^T
                dot = vx * v[j, 0] + vy * v[j, 1] + vz * v[j, 2]
                for x in range(3):
                    for y in range(3):
                        h[oi + x, oj + y] -= w * v[j, x] * v[i, y]
                    h[oi + x, oj + x] += w * dot
    # mirror the translation-rotation blocks
    for i in range(3):
        for j in range(3, h.shape[0]):
            h[j, i] = h[i, j]
    return cost


@njit(cache=True)
def _step_scale(dx):
    """Shrink a step so no body turns more than 0.3 rad and the root moves at most 0.1 m."""
    worst = np.sqrt(dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2) / 0.1
    for b in range(3, dx.shape[0], 3):
        worst = max(worst, np.sqrt(dx[b] ** 2 + dx[b + 1] ** 2 + dx[b + 2] ** 2) / 0.3)
    return 1.0 if worst <= 1.0 else 1.0 / worst


@njit(cache=True)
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


@njit(cache=True)
def solve_pose(
    root, quats, parent, body, bones, body_seg, body_parent, anc, limits, limit_weight,
    mk_seg, mk_off, pair_mk, pair_z, n_iter, damping, huber, rot, start, end,
):  # fmt: skip
    """Levenberg-Marquardt on the marker residuals (Huber-weighted) plus l(C_t) (see
    :func:`refit_pose`, here without unlabeled points). Updates root and quats in place and
    returns f-hat (plain squared residuals plus l(C_t)) at the result."""
    none = np.zeros((0, 3))
    refit_pose(
        root, quats, parent, body, bones, bones[:, 0], body_seg, body_parent, anc, limits,
        limit_weight, mk_seg, mk_off, pair_mk, pair_z, huber, none,
        np.zeros(0, dtype=np.bool_), 0.0, 1.0, n_iter, damping, rot, start, end,
    )  # fmt: skip
    h = np.empty((1, 1))
    g = np.empty(1)
    plain = marker_cost(start, rot, body, mk_seg, mk_off, pair_mk, pair_z, 0.0)
    return plain + limit_cost(quats, rot, body_parent, limits, limit_weight, h, g, False)


# ----- cylinders: Eq. 7 and the start-frame fit -----------------------------------------
@njit(cache=True)
def closest_on_bone(z, a, b, q):
    """Closest point q on bone a-b to z; returns the distance."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    den = abx * abx + aby * aby + abz * abz
    u = 0.0
    if den > 0.0:
        u = ((z[0] - a[0]) * abx + (z[1] - a[1]) * aby + (z[2] - a[2]) * abz) / den
        u = min(1.0, max(0.0, u))
    q[0], q[1], q[2] = a[0] + u * abx, a[1] + u * aby, a[2] + u * abz
    dx, dy, dz = z[0] - q[0], z[1] - q[1], z[2] - q[2]
    return np.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def cylinder_error(obs, start, end, widths, cap):
    """CY of one frame (Eq. 7): sum over observations of (d - W)^2 for the nearest bone,
    each term capped at cap^2 so that a far ghost counts as one miss, not as metres."""
    q = np.empty(3)
    total = 0.0
    for i in range(obs.shape[0]):
        best_d = 1e300
        best_s = 0
        for s in range(start.shape[0]):
            d = closest_on_bone(obs[i], start[s], end[s], q)
            if d < best_d:
                best_d = d
                best_s = s
        e = best_d - widths[best_s]
        total += min(e * e, cap * cap)
    return total


@njit(cache=True)
def best_surface(z, start, end, widths):
    """Segment whose cylinder surface lies closest to z, and that distance |d - W|."""
    q = np.empty(3)
    best = 1e300
    best_s = -1
    for s in range(start.shape[0]):
        e = abs(closest_on_bone(z, start[s], end[s], q) - widths[s])
        if e < best:
            best = e
            best_s = s
    return best_s, best


@njit(cache=True)
def nearest_side(z, start, end, widths):
    """Segment whose cylinder lies closest to z, the cylinder cut off at the bone's ends:
    past an end, the distance is to the rim. A point just below a knee lies on the
    shank's side and on the thigh's capsule cap alike; only the side tells them apart."""
    best = 1e300
    best_s = -1
    for s in range(start.shape[0]):
        abx, aby, abz = end[s, 0] - start[s, 0], end[s, 1] - start[s, 1], end[s, 2] - start[s, 2]
        px, py, pz = z[0] - start[s, 0], z[1] - start[s, 1], z[2] - start[s, 2]
        den = abx * abx + aby * aby + abz * abz
        u = (px * abx + py * aby + pz * abz) / den if den > 0.0 else 0.0
        dx, dy, dz = px - u * abx, py - u * aby, pz - u * abz
        radial = np.sqrt(dx * dx + dy * dy + dz * dz) - widths[s]
        over = -u if u < 0.0 else (u - 1.0 if u > 1.0 else 0.0)
        e = np.sqrt(over * over * den + radial * radial)
        if e < best:
            best = e
            best_s = s
    return best_s


@njit(cache=True)
def cloud_normal_equations(
    obs, use, root, start, end, rot, widths, body, body_seg, anc, scale, weight, h, g, accumulate
):  # fmt: skip
    """Robust cost of unlabeled observations against their best-fitting cylinder surface,
    rho(d - W) = scale^2 log(1 + ((d - W) / scale)^2), times ``weight``; with
    ``accumulate``, its Gauss-Newton terms (IRLS weights) are added into h and g.
    Moving a bone rigidly moves its closest point q: d(d) = -n . (dx + sum_a dw_a x (q - c_a))."""
    n = h.shape[0]
    depth = anc.shape[1]
    jac = np.empty(n)
    q = np.empty(3)
    c = np.empty(3)
    nrm = np.empty(3)
    cost = 0.0
    for i in range(obs.shape[0]):
        if not use[i]:
            continue
        s, _ = best_surface(obs[i], start, end, widths)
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
        while m < depth and anc[b, m] >= 0:
            a = anc[b, m]
            _joint_centre(a, root, start, body_seg, c)
            wx, wy, wz = q[0] - c[0], q[1] - c[1], q[2] - c[2]
            o = 3 + 3 * a  # -(w x n)
            jac[o] = -(wy * nrm[2] - wz * nrm[1])
            jac[o + 1] = -(wz * nrm[0] - wx * nrm[2])
            jac[o + 2] = -(wx * nrm[1] - wy * nrm[0])
            m += 1
        for x in range(n):
            if jac[x] == 0.0:
                continue
            g[x] += w * jac[x] * r
            for y in range(n):
                h[x, y] += w * jac[x] * jac[y]
    return cost


@njit(cache=True)
def fit_cloud(
    root, quats, parent, body, bones, widths, body_seg, body_parent, anc, limits, limit_weight,
    prior_weight, obs, n_iter, damping, joint_damping, scale, rot, start, end,
):  # fmt: skip
    """Fit a pose to an unlabeled cloud: robust Gauss-Newton on the distance of every
    observation to the best-fitting cylinder surface, with joint limits and a weak pull of
    every joint towards rest. ``joint_damping`` (added for all but the root's six degrees of
    freedom) can hold the joints still for a rigid fit. Updates root and quats in place;
    returns the robust cost."""
    n = 3 + 3 * quats.shape[0]
    h = np.empty((n, n))
    g = np.empty(n)
    dx = np.empty(n)
    rv = np.empty(3)
    jl = np.empty((3, 3))
    use = np.ones(obs.shape[0], dtype=np.bool_)
    cost = 0.0
    for it in range(n_iter + 1):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h[:, :] = 0.0
        g[:] = 0.0
        last = it == n_iter
        cost = cloud_normal_equations(
            obs, use, root, start, end, rot, widths, body, body_seg, anc, scale, 1.0, h, g,
            not last,
        )  # fmt: skip
        if last:
            break
        limit_cost(quats, rot, body_parent, limits, limit_weight, h, g, True)
        for b in range(1, quats.shape[0]):  # weak prior: joints near rest
            quat_log(quats[b], rv)
            left_jacobian_inverse(rv, jl)
            p = rot[body_parent[b]]
            o = 3 + 3 * b
            for i in range(3):
                for j in range(3):
                    aij = jl[i, 0] * p[j, 0] + jl[i, 1] * p[j, 1] + jl[i, 2] * p[j, 2]
                    g[o + j] += prior_weight * aij * rv[i]
                    for k in range(3):
                        aik = jl[i, 0] * p[k, 0] + jl[i, 1] * p[k, 1] + jl[i, 2] * p[k, 2]
                        h[o + j, o + k] += prior_weight * aij * aik
        for i in range(n):
            h[i, i] += damping if i < 6 else damping + joint_damping
            g[i] = -g[i]
        tree_cholesky_solve(h, g, anc, dx)
        step = 0.0
        for i in range(n):
            step = max(step, abs(dx[i]))
        apply_increment(root, quats, rot, body_parent, dx, min(1.0, 0.3 / max(step, 1e-12)))
    return cost


@njit(cache=True)
def refit_pose(
    root, quats, parent, body, bones, widths, body_seg, body_parent, anc, limits, limit_weight,
    mk_seg, mk_off, pair_mk, pair_z, huber, obs, free, cloud_weight, scale, n_iter, damping,
    rot, start, end,
):  # fmt: skip
    """Levenberg-Marquardt on the labeled markers' residuals (Huber-weighted) plus l(C_t)
    plus ``cloud_weight`` times the cylinder-surface distance of the unlabeled observations
    (``free``), which pulls a limb that lost its markers back into the points nothing
    explains, so they can be re-acquired. A step is taken only if it lowers the cost, else
    the damping grows. Updates root and quats in place; returns the cost."""
    n = 3 + 3 * quats.shape[0]
    h = np.empty((n, n))
    h0 = np.empty((n, n))
    g = np.empty(n)
    g0 = np.empty(n)
    dx = np.empty(n)
    t_root = np.empty(3)
    t_quats = np.empty_like(quats)
    lam = damping

    def total(r_, q_):
        forward_kinematics(r_, q_, parent, body, bones, rot, start, end)
        c = marker_cost(start, rot, body, mk_seg, mk_off, pair_mk, pair_z, huber)
        c += limit_cost(q_, rot, body_parent, limits, limit_weight, h, g, False)
        return c + cloud_normal_equations(
            obs, free, r_, start, end, rot, widths, body, body_seg, anc, scale, cloud_weight,
            h, g, False,
        )  # fmt: skip

    cost = total(root, quats)
    for _ in range(n_iter):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h0[:, :] = 0.0
        g0[:] = 0.0
        marker_normal_equations(
            root, start, rot, body, body_seg, anc, mk_seg, mk_off, pair_mk, pair_z, huber, h0, g0
        )
        limit_cost(quats, rot, body_parent, limits, limit_weight, h0, g0, True)
        cloud_normal_equations(
            obs, free, root, start, end, rot, widths, body, body_seg, anc, scale, cloud_weight,
            h0, g0, True,
        )  # fmt: skip
        accepted = False
        for _attempt in range(5):
            h[:, :] = h0
            for i in range(n):
                h[i, i] += lam
                g[i] = -g0[i]
            tree_cholesky_solve(h, g, anc, dx)
            t_root[:] = root
            t_quats[:, :] = quats
            forward_kinematics(root, quats, parent, body, bones, rot, start, end)
            apply_increment(t_root, t_quats, rot, body_parent, dx, _step_scale(dx))
            trial = total(t_root, t_quats)
            if trial <= cost:
                root[:] = t_root
                quats[:, :] = t_quats
                cost = trial
                lam = max(damping, lam / 4.0)
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            break
    forward_kinematics(root, quats, parent, body, bones, rot, start, end)
    return cost


# ----- marker bookkeeping after each frame's solve ----------------------------------------
FREE, TENTATIVE, CONFIRMED = 0, 1, 2


@njit(cache=True)
def on_skin(offset, bone, width, pull, out):
    """Move a marker offset a share ``pull`` of the way onto its bone's cylinder (radius =
    muscle width): markers sit on the skin (paper, Section IV), so the skeleton settles
    inside the cloud rather than wherever the start frame put it."""
    ln = np.sqrt(bone[0] ** 2 + bone[1] ** 2 + bone[2] ** 2)
    along = (offset[0] * bone[0] + offset[1] * bone[1] + offset[2] * bone[2]) / ln
    rad = np.empty(3)
    for i in range(3):
        rad[i] = offset[i] - along * bone[i] / ln
    r = np.sqrt(rad[0] ** 2 + rad[1] ** 2 + rad[2] ** 2)
    f = 1.0 if (pull <= 0.0 or r < 1e-9) else 1.0 - pull + pull * width / r
    for i in range(3):
        out[i] = along * bone[i] / ln + rad[i] * f


@njit(cache=True)
def _local(z, origin, r, out):
    for i in range(3):
        out[i] = (
            r[0, i] * (z[0] - origin[0])
            + r[1, i] * (z[1] - origin[1])
            + r[2, i] * (z[2] - origin[2])
        )


@njit(cache=True)
def _free_slot(mk_state, mk_last, t, recycle_after):
    """A free slot, else the confirmed marker lost longest (beyond ``recycle_after``)."""
    best, best_last = -1, t - recycle_after
    for k in range(mk_state.shape[0]):
        if mk_state[k] == FREE:
            return k
    for k in range(mk_state.shape[0]):
        if mk_state[k] == CONFIRMED and mk_last[k] < best_last:
            best, best_last = k, mk_last[k]
    return best


RIGID_FLOOR = 0.005  # m rms: a marker that moves less in its own bone's frame stays
FUNCTIONAL_FLOOR = 0.003  # m rms, and the share of that the distance to the joint may
FUNCTIONAL_RATIO = 0.1  # change (mean squares), for the test against an unseen bone


@njit(cache=True)
def _joint_distance(z, s, c, parent, start):
    """Distance of z to the joint shared by neighbouring segments s and c (one the other's
    parent)."""
    j = start[c] if parent[c] == s else start[s]
    return np.sqrt((z[0] - j[0]) ** 2 + (z[1] - j[1]) ** 2 + (z[2] - j[2]) ** 2)


@njit(cache=True)
def moves_with_neighbour(
    k, z, local, s, parent, body, bones, start, end, rot, widths, mk_off, mk_nb, mk_nb_off,
    mk_rig, seen, rate, rigid_ratio, rigid_frames, tolerance,
):  # fmt: skip
    """Whether marker k (on segment s, seen at z, ``local`` in s's frame) should move to
    a neighbouring segment across a joint: a marker belongs to the bone it moves with
    (Schubert et al. 2015). Near a joint both bones' cylinders fit it alike, but only in
    its own bone's frame does it stay put as the joint turns. Tracks, per marker, the mean
    squared change of its position in both frames (mk_rig: own, other, frames, test).

    A neighbour with no marker seen lately (``seen``) is not tracked, so its frame tells
    nothing; a marker rigid in it keeps its distance to the joint the two bones share,
    though, while it turns in s's frame (a functional test, as for joint centres). That
    neighbour is tried first, across the joint nearer the marker, and the marker takes its
    position in that bone's frame as it is; the skin pull then brings the bone to it."""
    nb = mk_nb[k]
    if nb < 0:
        b = bones[s]
        ln2 = b[0] ** 2 + b[1] ** 2 + b[2] ** 2
        u = (local[0] * b[0] + local[1] * b[1] + local[2] * b[2]) / ln2
        best = 1e300
        for c in range(parent.shape[0]):  # an unseen bone across the nearer joint
            if (
                seen[c] == 0
                and body[c] != body[s]
                and ((parent[c] == s and u >= 0.5) or (c == parent[s] and u < 0.5))
            ):
                rho = _joint_distance(z, s, c, parent, start)
                bc = bones[c]
                reach = np.sqrt(bc[0] ** 2 + bc[1] ** 2 + bc[2] ** 2) + widths[c]
                if rho < reach and rho < best:
                    best, nb = rho, c
        if nb >= 0:
            mk_nb[k] = nb
            mk_nb_off[k, 0] = best
            mk_rig[k, 0] = mk_rig[k, 1] = mk_rig[k, 2] = 0.0
            mk_rig[k, 3] = 1.0
            return False
        q = np.empty(3)  # the bone across the nearer joint that turns against s
        for c in range(parent.shape[0]):
            if (c == parent[s] or parent[c] == s) and body[c] != body[s]:
                e = abs(closest_on_bone(z, start[c], end[c], q) - widths[c])
                if e < best:
                    best, nb = e, c
        if nb < 0:
            return False
        mk_nb[k] = nb
        _local(z, start[nb], rot[body[nb]], mk_nb_off[k])
        mk_rig[k, 0] = mk_rig[k, 1] = mk_rig[k, 2] = mk_rig[k, 3] = 0.0
        return False
    own = 0.0
    other = 0.0
    for x in range(3):
        own += (local[x] - mk_off[k, x]) ** 2
    functional = mk_rig[k, 3] > 0.5
    if functional and seen[nb] > 0:  # another marker holds it now: test in its frame
        mk_nb[k] = -1
        return False
    if functional:
        rho = _joint_distance(z, s, nb, parent, start)
        other = (rho - mk_nb_off[k, 0]) ** 2
        mk_nb_off[k, 0] += rate * (rho - mk_nb_off[k, 0])
    else:
        there = np.empty(3)
        _local(z, start[nb], rot[body[nb]], there)
        for x in range(3):
            other += (there[x] - mk_nb_off[k, x]) ** 2
            mk_nb_off[k, x] += rate * (there[x] - mk_nb_off[k, x])
    w = 1.0 / rigid_frames
    mk_rig[k, 0] += w * (own - mk_rig[k, 0])
    mk_rig[k, 1] += w * (other - mk_rig[k, 1])
    mk_rig[k, 2] += 1.0
    floor, ratio = RIGID_FLOOR, rigid_ratio
    if functional:
        floor, ratio = FUNCTIONAL_FLOOR, FUNCTIONAL_RATIO
    if not (
        mk_rig[k, 2] >= rigid_frames
        and mk_rig[k, 0] > floor**2
        and mk_rig[k, 1] < ratio * mk_rig[k, 0]
    ):
        return False
    if functional:
        _local(z, start[nb], rot[body[nb]], mk_nb_off[k])
        return True
    q = np.empty(3)  # and it lies on that bone's cylinder as well
    return abs(closest_on_bone(z, start[nb], end[nb], q) - widths[nb]) < tolerance


@njit(cache=True)
def update_markers(
    t, obs, pair_obs, pair_mk, body, bones, widths, start, end, rot, mk_seg, mk_off, mk_state,
    mk_hits, mk_last, mk_alt, mk_alt_n, mk_id, mk_anchor, n_ids, offset_rate, skin_pull,
    confirm_hits, switch_margin, switch_frames, surface_tolerance, clearance, recycle_after,
    max_slide, seg_markers, pred, parent, mk_nb, mk_nb_off, mk_rig, rigid_ratio, rigid_frames,
):  # fmt: skip
    """After the solve of frame t: offsets follow the skin, a marker moves to another
    segment when that one keeps fitting it better or to the bone across its nearer joint
    when it moves with that one (Schubert et al. 2015), markers never
    confirmed are dropped, and points that lie on a cylinder surface, clear of every
    labeled point, become new (tentative) markers. Returns the next free marker id."""
    local = np.empty(3)
    seen = np.zeros(start.shape[0], dtype=np.int64)  # confirmed markers seen lately
    for k in range(mk_state.shape[0]):
        if mk_state[k] == CONFIRMED and mk_last[k] > t - recycle_after:
            seen[mk_seg[k]] += 1
    for n in range(pair_obs.shape[0]):
        i, k = pair_obs[n], pair_mk[n]
        s = mk_seg[k]
        z = obs[i]
        _local(z, start[s], rot[body[s]], local)
        if mk_state[k] == CONFIRMED:
            if moves_with_neighbour(
                k, z, local, s, parent, body, bones, start, end, rot, widths, mk_off, mk_nb,
                mk_nb_off, mk_rig, seen, offset_rate, rigid_ratio, rigid_frames,
                surface_tolerance,
            ):  # fmt: skip
                c = mk_nb[k]
                seen[s] -= 1
                seen[c] += 1
                s = mk_seg[k] = c
                mk_nb[k] = -1
                for x in range(3):
                    mk_off[k, x] = mk_nb_off[k, x]
                    mk_anchor[k, x] = mk_nb_off[k, x]
                    local[x] = mk_nb_off[k, x]
                mk_alt_n[k] = 0
        rate = offset_rate if mk_state[k] == CONFIRMED else 0.5
        for x in range(3):
            local[x] = mk_off[k, x] + rate * (local[x] - mk_off[k, x])
        # skin slides, but only so far from where the marker was put on: a limb held in a
        # wrong pose cannot drag its markers' offsets along with it
        slide = 0.0
        for x in range(3):
            slide += (local[x] - mk_anchor[k, x]) ** 2
        if slide > max_slide * max_slide:
            f = max_slide / np.sqrt(slide)
            for x in range(3):
                local[x] = mk_anchor[k, x] + f * (local[x] - mk_anchor[k, x])
        on_skin(local, bones[s], widths[s], skin_pull, mk_off[k])
        mk_hits[k] += 1
        mk_last[k] = t
        if mk_state[k] == TENTATIVE and mk_hits[k] >= confirm_hits:
            mk_state[k] = CONFIRMED
        best, err = best_surface(z, start, end, widths)
        own = abs(point_segment_distance(z, start[s], end[s]) - widths[s])
        if best != s and own - err > switch_margin:
            if mk_alt[k] == best:
                mk_alt_n[k] += 1
            else:
                mk_alt[k] = best
                mk_alt_n[k] = 1
            if mk_alt_n[k] >= switch_frames:
                mk_seg[k] = best
                mk_nb[k] = -1
                _local(z, start[best], rot[body[best]], mk_off[k])
                mk_anchor[k] = mk_off[k]
                mk_alt_n[k] = 0
        elif mk_alt_n[k] > 0:
            mk_alt_n[k] -= 1
    for k in range(mk_state.shape[0]):
        if mk_state[k] == TENTATIVE and mk_last[k] < t - 5:
            mk_state[k] = FREE
            mk_seg[k] = -1

    taken = np.zeros(obs.shape[0], dtype=np.bool_)
    for n in range(pair_obs.shape[0]):
        taken[pair_obs[n]] = True
    marker_positions(start, rot, body, mk_seg, mk_off, pred)
    c2 = clearance * clearance
    made = np.zeros(obs.shape[0], dtype=np.bool_)
    for i in range(obs.shape[0]):
        if taken[i]:
            continue
        z = obs[i]
        clear = True
        for j in range(obs.shape[0]):
            if (taken[j] or made[j]) and j != i:
                d = (obs[j, 0] - z[0]) ** 2 + (obs[j, 1] - z[1]) ** 2 + (obs[j, 2] - z[2]) ** 2
                if d < c2:
                    clear = False
                    break
        if clear:
            for k in range(mk_seg.shape[0]):
                if mk_seg[k] >= 0:
                    d = (
                        (pred[k, 0] - z[0]) ** 2
                        + (pred[k, 1] - z[1]) ** 2
                        + (pred[k, 2] - z[2]) ** 2
                    )
                    if d < c2:
                        clear = False
                        break
        if not clear:
            continue
        s, err = best_surface(z, start, end, widths)
        if err > surface_tolerance:
            continue
        # a segment takes at most one marker more than the template puts on it (counting
        # markers seen lately): the rest are reflections and ghosts
        on_segment = 0
        for k in range(mk_seg.shape[0]):
            if mk_seg[k] == s and mk_last[k] > t - recycle_after:
                on_segment += 1
        if on_segment > seg_markers[s]:
            continue
        slot = _free_slot(mk_state, mk_last, t, recycle_after)
        if slot < 0:
            break
        mk_seg[slot] = s
        mk_state[slot] = TENTATIVE
        mk_hits[slot] = 1
        mk_last[slot] = t
        _local(z, start[s], rot[body[s]], local)
        on_skin(local, bones[s], widths[s], 1.0 if skin_pull > 0.0 else 0.0, mk_off[slot])
        mk_anchor[slot] = mk_off[slot]
        for x in range(3):
            pred[slot, x] = z[x]
        mk_alt[slot] = -1
        mk_alt_n[slot] = 0
        mk_nb[slot] = -1
        mk_id[slot] = n_ids
        n_ids += 1
        made[i] = True
    return n_ids


# ----- one frame of tracking: prediction, then everything after the assignment -----------
@njit(cache=True)
def predict_frame(root, quats, prev_root, prev_quats, moving, sk, mk, obs, rot, start, end, pred):
    """Extrapolate C_t at constant velocity (bodies not seen last frame hold their pose
    relative to the parent), predict every marker, and return the squared distances of
    observations to the markers in use, (n_obs, n_in_use), with the slots in use."""
    q = np.empty(4)
    d = np.empty(4)
    conj = np.empty(4)
    for i in range(3):
        r = 2.0 * root[i] - prev_root[i]
        prev_root[i] = root[i]
        root[i] = r
    for b in range(quats.shape[0]):
        if moving[b]:
            conj[0] = prev_quats[b, 0]
            conj[1], conj[2], conj[3] = -prev_quats[b, 1], -prev_quats[b, 2], -prev_quats[b, 3]
            quat_multiply(conj, quats[b], d)
            quat_multiply(quats[b], d, q)
            n = np.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
        else:
            q[:] = quats[b]
            n = 1.0
        for i in range(4):
            prev_quats[b, i] = quats[b, i]
            quats[b, i] = q[i] / n
    forward_kinematics(root, quats, sk.parent, sk.body, sk.bones, rot, start, end)
    marker_positions(start, rot, sk.body, mk.seg, mk.off, pred)
    in_use = np.flatnonzero(mk.seg >= 0)
    d2 = np.empty((obs.shape[0], in_use.shape[0]))
    for i in range(obs.shape[0]):
        for j in range(in_use.shape[0]):
            k = in_use[j]
            d2[i, j] = min(
                1.0,
                (obs[i, 0] - pred[k, 0]) ** 2
                + (obs[i, 1] - pred[k, 1]) ** 2
                + (obs[i, 2] - pred[k, 2]) ** 2,
            )
    return d2, in_use


@njit(cache=True)
def finish_frame(
    t, obs, pair_obs, pair_mk, root, quats, prev_root, prev_quats, moving, sk, mk, cfg,
    rot, start, end, pred, base, identities, terms, state,
):  # fmt: skip
    """Everything after the association of frame t: solve C_t (pairs still farther than
    the gate after the solve were wrong: solve again without them), pull uncovered limbs
    into unlabeled points now and then, update the markers, and write the frame's f-hat,
    CY, UO, COV and identities. ``state`` holds [last refit frame, next marker id]."""
    r0 = root.copy()
    q0 = quats.copy()
    fhat = 0.0
    for attempt in range(2):
        pz = np.empty((pair_obs.shape[0], 3))
        for n in range(pair_obs.shape[0]):
            pz[n] = obs[pair_obs[n]]
        fhat = solve_pose(
            root, quats, sk.parent, sk.body, sk.bones, sk.body_seg, sk.body_parent, sk.anc,
            sk.limits, cfg.limit_weight, mk.seg, mk.off, pair_mk, pz, cfg.n_iter, cfg.damping,
            cfg.huber, rot, start, end,
        )  # fmt: skip
        marker_positions(start, rot, sk.body, mk.seg, mk.off, pred)
        good = np.empty(pair_obs.shape[0], dtype=np.bool_)
        for n in range(pair_obs.shape[0]):
            k, i = pair_mk[n], pair_obs[n]
            e = (pred[k, 0] - obs[i, 0]) ** 2 + (pred[k, 1] - obs[i, 1]) ** 2
            good[n] = e + (pred[k, 2] - obs[i, 2]) ** 2 < cfg.gate * cfg.gate
        if good.all() or attempt == 1:
            if not good.all():
                pair_obs, pair_mk = pair_obs[good], pair_mk[good]
            break
        pair_obs, pair_mk = pair_obs[good], pair_mk[good]
        root[:] = r0
        quats[:, :] = q0
    if pair_mk.shape[0] < cfg.min_pairs:  # nothing to go on: hold still rather than drift
        prev_root[:] = root
        prev_quats[:, :] = quats
    moving[:] = False
    for n in range(pair_mk.shape[0]):
        b = sk.body[mk.seg[pair_mk[n]]]
        for m in range(sk.anc.shape[1]):
            if sk.anc[b, m] < 0:
                break
            moving[sk.anc[b, m]] = True

    ns = start.shape[0]
    if t - state[0] >= cfg.refit_every and obs.shape[0] > pair_obs.shape[0]:
        # unlabeled points near the body (within refit_reach of a cylinder surface) that no
        # marker explains: a limb is probably off; pull it towards them
        free = np.ones(obs.shape[0], dtype=np.bool_)
        for n in range(pair_obs.shape[0]):
            free[pair_obs[n]] = False
        near = 0
        for i in range(obs.shape[0]):
            if free[i]:
                _, err = best_surface(obs[i], start, end, sk.widths)
                if err < cfg.refit_reach:
                    near += 1
                else:
                    free[i] = False
        if near > 0:
            pz = np.empty((pair_obs.shape[0], 3))
            for n in range(pair_obs.shape[0]):
                pz[n] = obs[pair_obs[n]]
            refit_pose(
                root, quats, sk.parent, sk.body, sk.bones, sk.widths, sk.body_seg,
                sk.body_parent, sk.anc, sk.limits, cfg.limit_weight, mk.seg, mk.off, pair_mk,
                pz, cfg.huber, obs, free, cfg.cloud_weight, 0.03, cfg.refit_iterations,
                cfg.damping, rot, start, end,
            )  # fmt: skip
            state[0] = t
    state[1] = update_markers(
        t, obs, pair_obs, pair_mk, sk.body, sk.bones, sk.widths, start, end, rot, mk.seg,
        mk.off, mk.state, mk.hits, mk.last, mk.alt, mk.alt_n, mk.ids, mk.anchor, state[1],
        cfg.offset_rate, cfg.skin_pull, cfg.confirm_hits, cfg.switch_margin, cfg.switch_frames,
        cfg.surface_tolerance, cfg.clearance, cfg.recycle, cfg.max_slide, sk.markers, pred,
        sk.parent, mk.nb, mk.nb_off, mk.rig, cfg.rigid_ratio, cfg.rigid_frames,
    )  # fmt: skip

    labeled = 0
    for n in range(pair_mk.shape[0]):
        k = pair_mk[n]
        if mk.state[k] == CONFIRMED:
            identities[base + pair_obs[n]] = mk.ids[k]
            labeled += 1
    covered = np.zeros(ns, dtype=np.bool_)
    for k in range(mk.seg.shape[0]):
        if mk.state[k] == CONFIRMED and mk.last[k] > t - cfg.memory:
            covered[mk.seg[k]] = True
    terms[t, 0] = fhat
    terms[t, 1] = cylinder_error(obs, start, end, sk.widths, cfg.cy_cap)
    terms[t, 2] = 1.0 - labeled / obs.shape[0] if obs.shape[0] else 0.0
    terms[t, 3] = 1.0 - covered.sum() / ns
    return pair_mk.shape[0]
