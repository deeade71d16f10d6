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
