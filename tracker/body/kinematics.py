"""Forward kinematics of the hierarchical skeleton model (paper, Section III-A).

A configuration C_t is a root translation plus one unit quaternion (w, x, y, z) per
rotating body: body 0 is the root (shared by all root segments, rotation in world), every
other body is one segment rotating relative to its parent. The result gives every bone as
a 3-D line segment from its start joint to its end joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracker.body.template import Skeleton
from tracker.kernels.kinematics import forward_kinematics as fk_frame
from tracker.kernels.kinematics import forward_kinematics_batch as fk_batch

__all__ = ["Bones", "forward_kinematics", "identity_quaternions"]


@dataclass(frozen=True)
class Bones:
    """World geometry of a skeleton in one or many configurations.

    ``start`` and ``end`` are (..., n_segments, 3) joint positions, ``rotation`` is
    (..., n_bodies, 3, 3) world rotation of every body; a leading frame axis when the
    configuration had one.
    """

    start: np.ndarray
    end: np.ndarray
    rotation: np.ndarray


def identity_quaternions(n_bodies: int, n_frames: int | None = None) -> np.ndarray:
    shape = (n_bodies, 4) if n_frames is None else (n_frames, n_bodies, 4)
    q = np.zeros(shape)
    q[..., 0] = 1.0
    return q


def forward_kinematics(skeleton: Skeleton, root, quaternions) -> Bones:
    """Bones of ``skeleton`` for root (3,) and quaternions (n_bodies, 4), or a batch of
    frames: root (T, 3) and quaternions (T, n_bodies, 4)."""
    tpl = skeleton.template
    root = np.ascontiguousarray(root, dtype=np.float64)
    quats = np.ascontiguousarray(quaternions, dtype=np.float64)
    batch = root.ndim == 2
    expect = (tpl.n_bodies, 4)
    if quats.shape[-2:] != expect or quats.ndim != root.ndim + 1 or root.shape[-1] != 3:
        raise ValueError(
            f"template {tpl.name!r}: expected root (..., 3) and quaternions (..., {expect[0]}, 4), "
            f"got {root.shape} and {quats.shape}"
        )
    bones = tpl.directions * skeleton.lengths[:, None]
    lead = root.shape[:-1]
    rot = np.empty((*lead, tpl.n_bodies, 3, 3))
    start = np.empty((*lead, tpl.n_segments, 3))
    end = np.empty_like(start)
    kernel = fk_batch if batch else fk_frame
    kernel(root, quats, tpl.parent_index, tpl.body_of_segment, bones, rot, start, end)
    return Bones(start, end, rot)
