"""The compiled hot loops of the tracker and the simulator, all in one place.

Plain array functions (no objects) so numba compiles them once and caches them on disk.
Conventions: quaternions are (w, x, y, z), unit length expected (normalised here anyway);
segment arrays are in topological order (a parent before its children), as
:class:`tracker.template.Template` guarantees.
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
def cholesky_solve(h, g, out):
    """Solve h x = g for symmetric positive definite h (overwritten by its factor)."""
    n = h.shape[0]
    for j in range(n):
        s = h[j, j]
        for k in range(j):
            s -= h[j, k] * h[j, k]
        if s <= 1e-300:
            s = 1e-300
        d = np.sqrt(s)
        h[j, j] = d
        for i in range(j + 1, n):
            s = h[i, j]
            for k in range(j):
                s -= h[i, k] * h[j, k]
            h[i, j] = s / d
    for i in range(n):  # L y = g
        s = g[i]
        for k in range(i):
            s -= h[i, k] * out[k]
        out[i] = s / h[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        s = out[i]
        for k in range(i + 1, n):
            s -= h[k, i] * out[k]
        out[i] = s / h[i, i]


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
def limit_cost(quats, rot, body_parent, limits, weight, h, g, accumulate):
    """Quadratic joint-limit cost l(C_t) (rotation vector outside its range), and its
    Gauss-Newton terms added into h and g when ``accumulate``."""
    rv = np.empty(3)
    jl = np.empty((3, 3))
    a = np.empty((3, 3))
    e = np.empty(3)
    cost = 0.0
    for b in range(1, quats.shape[0]):
        quat_log(quats[b], rv)
        active = False
        for i in range(3):
            e[i] = 0.0
            if rv[i] > limits[b, i, 1]:
                e[i] = rv[i] - limits[b, i, 1]
                active = True
            elif rv[i] < limits[b, i, 0]:
                e[i] = rv[i] - limits[b, i, 0]
                active = True
        if not active:
            continue
        cost += weight * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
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
    root, start, rot, body, body_seg, anc, mk_seg, mk_off, pair_mk, pair_z, h, g
):
    """Sum of squared residuals p_k(C) - z of the associated pairs, and J^T J, J^T r.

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
        cost += rx * rx + ry * ry + rz * rz
        m = 0
        while m < depth and anc[b, m] >= 0:
            _joint_centre(anc[b, m], root, start, body_seg, c)
            v[m, 0], v[m, 1], v[m, 2] = p[0] - c[0], p[1] - c[1], p[2] - c[2]
            m += 1
        g[0] += rx
        g[1] += ry
        g[2] += rz
        h[0, 0] += 1.0
        h[1, 1] += 1.0
        h[2, 2] += 1.0
        for i in range(m):
            oi = 3 + 3 * anc[b, i]
            vx, vy, vz = v[i, 0], v[i, 1], v[i, 2]
            # J_a^T r = v x r
            g[oi] += vy * rz - vz * ry
            g[oi + 1] += vz * rx - vx * rz
            g[oi + 2] += vx * ry - vy * rx
            # translation-rotation block: J_t^T J_a = -[v]x
            h[0, oi + 1] += vz
            h[0, oi + 2] -= vy
            h[1, oi] -= vz
            h[1, oi + 2] += vx
            h[2, oi] += vy
            h[2, oi + 1] -= vx
            for j in range(m):
                oj = 3 + 3 * anc[b, j]
                # J_a^T J_b = (v_a . v_b) I - v_b v_a^T
                dot = vx * v[j, 0] + vy * v[j, 1] + vz * v[j, 2]
                for x in range(3):
                    for y in range(3):
                        h[oi + x, oj + y] -= v[j, x] * v[i, y]
                    h[oi + x, oj + x] += dot
    # mirror the translation-rotation blocks
    for i in range(3):
        for j in range(3, h.shape[0]):
            h[j, i] = h[i, j]
    return cost


@njit(cache=True)
def solve_pose(
    root,
    quats,
    parent,
    body,
    bones,
    body_seg,
    body_parent,
    anc,
    limits,
    limit_weight,
    mk_seg,
    mk_off,
    pair_mk,
    pair_z,
    n_iter,
    damping,
    rot,
    start,
    end,
):
    """Gauss-Newton with fixed damping on f-hat (marker residuals + l(C_t)); updates root
    and quats in place and returns f-hat at the final configuration."""
    n = 3 + 3 * quats.shape[0]
    h = np.empty((n, n))
    g = np.empty(n)
    dx = np.empty(n)
    for _ in range(n_iter):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h[:, :] = 0.0
        g[:] = 0.0
        marker_normal_equations(
            root, start, rot, body, body_seg, anc, mk_seg, mk_off, pair_mk, pair_z, h, g
        )
        limit_cost(quats, rot, body_parent, limits, limit_weight, h, g, True)
        for i in range(n):
            h[i, i] += damping
            g[i] = -g[i]
        cholesky_solve(h, g, dx)
        apply_increment(root, quats, rot, body_parent, dx, 1.0)
    forward_kinematics(root, quats, parent, body, bones, rot, start, end)
    h[:, :] = 0.0
    g[:] = 0.0
    cost = marker_normal_equations(
        root, start, rot, body, body_seg, anc, mk_seg, mk_off, pair_mk, pair_z, h, g
    )
    return cost + limit_cost(quats, rot, body_parent, limits, limit_weight, h, g, False)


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
def fit_cloud(
    root,
    quats,
    parent,
    body,
    bones,
    widths,
    body_seg,
    body_parent,
    anc,
    limits,
    limit_weight,
    prior_weight,
    obs,
    n_iter,
    damping,
    scale,
    rot,
    start,
    end,
):
    """Fit a pose to an unlabeled cloud: robust Gauss-Newton on the distance of every
    observation to the best-fitting cylinder surface, with joint limits and a weak pull of
    every joint towards rest. Updates root and quats in place; returns the robust cost."""
    n = 3 + 3 * quats.shape[0]
    depth = anc.shape[1]
    h = np.empty((n, n))
    g = np.empty(n)
    dx = np.empty(n)
    jac = np.empty(n)
    q = np.empty(3)
    c = np.empty(3)
    nrm = np.empty(3)
    rv = np.empty(3)
    jl = np.empty((3, 3))
    cost = 0.0
    for it in range(n_iter + 1):
        forward_kinematics(root, quats, parent, body, bones, rot, start, end)
        h[:, :] = 0.0
        g[:] = 0.0
        cost = 0.0
        for i in range(obs.shape[0]):
            s, _ = best_surface(obs[i], start, end, widths)
            d = closest_on_bone(obs[i], start[s], end[s], q)
            r = d - widths[s]
            w = 1.0 / (1.0 + (r / scale) ** 2)
            cost += scale * scale * np.log1p((r / scale) ** 2)
            if it == n_iter or d < 1e-9:
                continue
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
        if it == n_iter:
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
            h[i, i] += damping
            g[i] = -g[i]
        cholesky_solve(h, g, dx)
        step = 0.0
        for i in range(n):
            step = max(step, abs(dx[i]))
        apply_increment(root, quats, rot, body_parent, dx, min(1.0, 0.3 / max(step, 1e-12)))
    return cost
