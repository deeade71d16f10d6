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
                    rot[b, i, j] = pr[i, 0] * local[0, j] + pr[i, 1] * local[1, j] + pr[i, 2] * local[2, j]
            start[s, 0] = end[p, 0]
            start[s, 1] = end[p, 1]
            start[s, 2] = end[p, 2]
        r = rot[b]
        for i in range(3):
            end[s, i] = start[s, i] + r[i, 0] * bones[s, 0] + r[i, 1] * bones[s, 1] + r[i, 2] * bones[s, 2]


@njit(cache=True)
def forward_kinematics_batch(roots, quats, parent, body, bones, rot, start, end):
    """:func:`forward_kinematics` for every frame: roots (T, 3), quats (T, n_bodies, 4)."""
    for t in range(roots.shape[0]):
        forward_kinematics(roots[t], quats[t], parent, body, bones, rot[t], start[t], end[t])
