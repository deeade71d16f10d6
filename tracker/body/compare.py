"""Compare two skeletons of one template in the root-aligned reference pose (every rotation
identity, root at the origin), so that only bone parameters differ: Table II's joint
difference, and what the skeleton pictures of the report and of ``fit`` print."""

from __future__ import annotations

import numpy as np

from tracker.body.kinematics import forward_kinematics, identity_quaternions
from tracker.body.template import Skeleton, Template

__all__ = ["joint_difference", "reference_pose_joints"]


def _same_template(a: Template, b: Template) -> bool:
    """Same tree of segments (templates loaded twice are distinct objects)."""
    if a is b:
        return True
    return (
        a.name == b.name
        and a.segment_names == b.segment_names
        and np.array_equal(a.parent_index, b.parent_index)
        and np.allclose(a.directions, b.directions)
    )


def reference_pose_joints(skeleton: Skeleton) -> np.ndarray:
    """(n_segments + 1, 3) joint positions in metres: the root (origin) and every segment's
    end, all rotations identity."""
    tpl = skeleton.template
    root = np.zeros(3)
    bones = forward_kinematics(skeleton, root, identity_quaternions(tpl.n_bodies))
    return np.concatenate([root[None, :], bones.end], axis=0)


def joint_difference(skeleton: Skeleton, reference: Skeleton) -> dict[str, float]:
    """Mean, standard deviation (over joints, ddof 0) and maximum of the distances between
    corresponding joints of two skeletons in the root-aligned reference pose, in cm."""
    if not _same_template(skeleton.template, reference.template):
        raise ValueError(
            f"joint_difference: skeletons of different templates "
            f"({skeleton.template.name!r} and {reference.template.name!r}) have no "
            f"corresponding joints"
        )
    d = np.linalg.norm(reference_pose_joints(skeleton) - reference_pose_joints(reference), axis=1)
    d = 100.0 * d
    return {"mean": float(d.mean()), "std": float(d.std()), "max": float(d.max())}
