"""Forward kinematics, marker positions and pose increments."""

import numpy as np
from numba import njit

from tracker.kernels import no_refcount
from tracker.kernels.quaternion import quat_product, quat_to_matrix, rotation_quaternion


@no_refcount
def forward_kinematics(root, quats, parent, body, bones, rot, start, end):
    """Joint positions of one configuration.

    root (3,), quats (n_bodies, 4) local rotations (body 0 is the root, in world),
    parent (n_seg,) parent segment or -1, body (n_seg,) rotating body of each segment,
    bones (n_seg, 3) rest direction times length. Writes rot (n_bodies, 3, 3) world
    rotations, start and end (n_seg, 3) joint positions.
    """
    quat_to_matrix(quats[0], rot[0])
    for s in range(parent.shape[0]):
        b = body[s]
        p = parent[s]
        if p < 0:
            start[s, 0] = root[0]
            start[s, 1] = root[1]
            start[s, 2] = root[2]
        else:
            # world = parent's world times local, in place: column j of the product needs
            # column j of the local rotation only (a segment's body is never its parent's)
            quat_to_matrix(quats[b], rot[b])
            pr = rot[body[p]]
            for j in range(3):
                l0, l1, l2 = rot[b, 0, j], rot[b, 1, j], rot[b, 2, j]
                for i in range(3):
                    rot[b, i, j] = pr[i, 0] * l0 + pr[i, 1] * l1 + pr[i, 2] * l2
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


@no_refcount
def apply_increment(root, quats, rot, body_parent, dx, scale):
    """Move a configuration by ``scale * dx``: dx[:3] translates the root, dx[3+3b:6+3b]
    rotates body b's subtree about its joint by a world-frame rotation vector. ``rot``
    holds the world rotations the increment was linearised at."""
    for i in range(3):
        root[i] += scale * dx[i]
    for b in range(quats.shape[0]):
        w0, w1, w2 = scale * dx[3 + 3 * b], scale * dx[4 + 3 * b], scale * dx[5 + 3 * b]
        if w0 == 0.0 and w1 == 0.0 and w2 == 0.0:
            continue
        if b == 0:
            u0, u1, u2 = w0, w1, w2
        else:  # to the parent's frame: L_b <- exp(W_p^T w) L_b
            p = rot[body_parent[b]]
            u0 = p[0, 0] * w0 + p[1, 0] * w1 + p[2, 0] * w2
            u1 = p[0, 1] * w0 + p[1, 1] * w1 + p[2, 1] * w2
            u2 = p[0, 2] * w0 + p[1, 2] * w1 + p[2, 2] * w2
        e0, e1, e2, e3 = rotation_quaternion(u0, u1, u2)
        q = quats[b]
        q0, q1, q2, q3 = quat_product(e0, e1, e2, e3, q[0], q[1], q[2], q[3])
        n = np.sqrt(q0**2 + q1**2 + q2**2 + q3**2)
        q[0], q[1], q[2], q[3] = q0 / n, q1 / n, q2 / n, q3 / n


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
