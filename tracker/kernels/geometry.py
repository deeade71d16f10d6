"""Distances of points to bones and muscle cylinders (Eq. 7)."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount


@no_refcount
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


@no_refcount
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
def bone_distances(obs, start, end):
    """(n_obs, n_seg): the distance of every observation to every bone, computed once a
    frame and read by CY, the coverage and the marker bookkeeping."""
    q = np.empty(3)
    out = np.empty((obs.shape[0], start.shape[0]))
    for i in range(obs.shape[0]):
        for s in range(start.shape[0]):
            out[i, s] = closest_on_bone(obs[i], start[s], end[s], q)
    return out


@no_refcount
def cylinder_error(dist, widths, cap):
    """CY of one frame (Eq. 7) from the observations' :func:`bone_distances`: sum over
    observations of (d - W)^2 for the nearest bone, each term capped at cap^2 so that a far
    ghost counts as one miss, not as metres."""
    total = 0.0
    for i in range(dist.shape[0]):
        best_d = 1e300
        best_s = 0
        for s in range(dist.shape[1]):
            if dist[i, s] < best_d:
                best_d = dist[i, s]
                best_s = s
        e = best_d - widths[best_s]
        total += min(e * e, cap * cap)
    return total


@no_refcount
def nearest_marked_surface(dist_row, widths, limit):
    """From one observation's row of :func:`bone_distances`: the segment whose cylinder
    surface lies nearest, and that distance |d - W|, among the segments that carry markers
    (``limit`` > 0, :attr:`~tracker.body.model.SkeletonArrays.marker_limit`): a point is
    never put on a segment that its marker set leaves unmarked."""
    best = 1e300
    best_s = -1
    for s in range(dist_row.shape[0]):
        if limit[s] == 0:
            continue
        e = abs(dist_row[s] - widths[s])
        if e < best:
            best = e
            best_s = s
    return best_s, best


@no_refcount
def best_marked_surface(z, start, end, widths, limit):
    """Segment whose cylinder surface lies closest to z, and that distance |d - W|, among
    the segments that carry markers (``limit`` > 0)."""
    best = 1e300
    best_s = -1
    for s in range(start.shape[0]):
        if limit[s] == 0:
            continue
        # closest_on_bone's arithmetic, written out: no point array to allocate per call
        abx, aby, abz = end[s, 0] - start[s, 0], end[s, 1] - start[s, 1], end[s, 2] - start[s, 2]
        den = abx * abx + aby * aby + abz * abz
        u = 0.0
        if den > 0.0:
            u = (z[0] - start[s, 0]) * abx + (z[1] - start[s, 1]) * aby
            u = (u + (z[2] - start[s, 2]) * abz) / den
            u = min(1.0, max(0.0, u))
        dx = z[0] - (start[s, 0] + u * abx)
        dy = z[1] - (start[s, 1] + u * aby)
        dz = z[2] - (start[s, 2] + u * abz)
        e = abs(np.sqrt(dx * dx + dy * dy + dz * dz) - widths[s])
        if e < best:
            best = e
            best_s = s
    return best_s, best


@njit(cache=True)
def best_surface(z, start, end, widths):
    """:func:`best_marked_surface` over every segment."""
    return best_marked_surface(z, start, end, widths, np.ones(start.shape[0], dtype=np.int64))


@no_refcount
def _side_distance(z, a, b, width):
    """Distance of z to the cylinder of radius ``width`` around bone a-b, cut off at the
    bone's ends (past an end, to the rim)."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    px, py, pz = z[0] - a[0], z[1] - a[1], z[2] - a[2]
    den = abx * abx + aby * aby + abz * abz
    u = (px * abx + py * aby + pz * abz) / den if den > 0.0 else 0.0
    dx, dy, dz = px - u * abx, py - u * aby, pz - u * abz
    radial = np.sqrt(dx * dx + dy * dy + dz * dz) - width
    over = -u if u < 0.0 else (u - 1.0 if u > 1.0 else 0.0)
    return np.sqrt(over * over * den + radial * radial)


@njit(cache=True)
def nearest_side(z, start, end, widths):
    """Segment whose cylinder lies closest to z, the cylinder cut off at the bone's ends:
    past an end, the distance is to the rim. A point just below a knee lies on the
    shank's side and on the thigh's capsule cap alike; only the side tells them apart."""
    return nearest_marked_side(z, start, end, widths, np.ones(start.shape[0], dtype=np.int64))


@no_refcount
def nearest_marked_side(z, start, end, widths, limit):
    """The segment whose cylinder, cut off at the bone's ends, lies closest to z
    (:func:`nearest_side`), among the segments that carry markers (``limit`` > 0)."""
    best = 1e300
    best_s = -1
    for s in range(start.shape[0]):
        if limit[s] > 0:
            e = _side_distance(z, start[s], end[s], widths[s])
            if e < best:
                best = e
                best_s = s
    return best_s


@no_refcount
def joint_distance(z, s, c, parent, start):
    """Distance of z to the joint shared by neighbouring segments s and c (one the other's
    parent)."""
    j = start[c] if parent[c] == s else start[s]
    return np.sqrt((z[0] - j[0]) ** 2 + (z[1] - j[1]) ** 2 + (z[2] - j[2]) ** 2)
