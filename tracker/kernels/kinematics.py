"""Forward kinematics, marker positions and pose increments."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount
from tracker.kernels.quaternion import quat_exp, quat_multiply, quat_to_matrix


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
def joint_centres(root, start, body_seg):
    """(n_bodies, 3): the joint every body turns about (the root for body 0). Computed once
    per call of a normal-equation kernel and read in its loops: a compiled helper called
    per marker and ancestor cost two thirds of that kernel in reference counts."""
    out = np.empty((body_seg.shape[0], 3))
    out[0, 0], out[0, 1], out[0, 2] = root[0], root[1], root[2]
    for b in range(1, body_seg.shape[0]):
        s = body_seg[b]
        out[b, 0], out[b, 1], out[b, 2] = start[s, 0], start[s, 1], start[s, 2]
    return out


@no_refcount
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


@no_refcount
def to_local(z, origin, r, out):
    for i in range(3):
        out[i] = (
            r[0, i] * (z[0] - origin[0])
            + r[1, i] * (z[1] - origin[1])
            + r[2, i] * (z[2] - origin[2])
        )
