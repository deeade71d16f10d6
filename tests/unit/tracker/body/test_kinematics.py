"""Forward kinematics against poses computed by hand."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracker.body.kinematics import forward_kinematics, identity_quaternions
from tracker.body.template import load_template, template_from_dict

S45 = np.sqrt(0.5)


# A T-shaped body whose poses are easy to compute by hand: trunk up 0.5 m, arms 0.4 m
# towards (0, +-0.6, -0.8), head up 0.2 m.
_BODY = {
    "segment": [
        {"name": "trunk", "direction": [0, 0, 1], "length": 0.5, "width": 0.1},
        {
            "name": "l_arm",
            "parent": "trunk",
            "direction": [0, 0.6, -0.8],
            "length": 0.4,
            "width": 0.05,
        },
        {
            "name": "r_arm",
            "parent": "trunk",
            "direction": [0, -0.6, -0.8],
            "length": 0.4,
            "width": 0.05,
        },
        {"name": "head", "parent": "trunk", "direction": [0, 0, 1], "length": 0.2, "width": 0.08},
    ]
}


@pytest.fixture(scope="module")
def tiny():
    return template_from_dict(_BODY, "t_body.toml").skeleton()


def _pose(sk, **rotations):
    q = identity_quaternions(sk.template.n_bodies)
    for name, quat in rotations.items():
        q[sk.template.body_of_segment[sk.template.segment_index[name]]] = quat
    return q


def test_rest_pose_stacks_rest_directions(tiny):
    b = forward_kinematics(tiny, np.zeros(3), _pose(tiny))
    np.testing.assert_allclose(b.end[0], [0, 0, 0.5])  # trunk
    np.testing.assert_allclose(b.start[1], [0, 0, 0.5])  # l_arm starts at the trunk's end
    np.testing.assert_allclose(b.end[1], [0, 0.24, 0.18])  # 0.4 * (0, 0.6, -0.8)
    np.testing.assert_allclose(b.end[2], [0, -0.24, 0.18])
    np.testing.assert_allclose(b.end[3], [0, 0, 0.7])


def test_root_rotation_and_translation_move_everything(tiny):
    # 90 degrees about z: (x, y, z) -> (-y, x, z)
    b = forward_kinematics(tiny, np.array([1.0, 2.0, 3.0]), _pose(tiny, trunk=[S45, 0, 0, S45]))
    np.testing.assert_allclose(b.start[0], [1, 2, 3])
    np.testing.assert_allclose(b.end[1], [1 - 0.24, 2, 3.18], atol=1e-12)
    np.testing.assert_allclose(b.end[2], [1 + 0.24, 2, 3.18], atol=1e-12)


def test_child_rotation_is_relative_to_its_parent(tiny):
    # l_arm 90 degrees about x: (0, 0.6, -0.8) -> (0, 0.8, 0.6)
    b = forward_kinematics(tiny, np.zeros(3), _pose(tiny, l_arm=[S45, S45, 0, 0]))
    np.testing.assert_allclose(b.end[1], [0, 0.32, 0.74], atol=1e-12)
    np.testing.assert_allclose(b.end[2], [0, -0.24, 0.18])  # the other arm does not move
    # now also turn the root 90 degrees about z: the arm's pose turns with it
    q = _pose(tiny, trunk=[S45, 0, 0, S45], l_arm=[S45, S45, 0, 0])
    b = forward_kinematics(tiny, np.zeros(3), q)
    np.testing.assert_allclose(b.end[1], [-0.32, 0, 0.74], atol=1e-12)


def test_grandchild_starts_at_its_parents_end():
    sk = load_template("sheep").skeleton()
    idx = sk.template.segment_index
    q = _pose(sk, thorax=[S45, 0, 0, S45])  # thorax turned 90 degrees left
    b = forward_kinematics(sk, np.zeros(3), q)
    np.testing.assert_allclose(b.start[idx["neck"]], b.end[idx["thorax"]])
    np.testing.assert_allclose(b.start[idx["head"]], b.end[idx["neck"]])
    neck_dir = (b.end[idx["neck"]] - b.start[idx["neck"]]) / sk.lengths[idx["neck"]]
    np.testing.assert_allclose(neck_dir, [0, 0.6, 0.8], atol=1e-3)  # (0.6, 0, 0.8) turned


def test_bone_lengths_survive_any_pose():
    sk = load_template("human_female").skeleton()
    rng = np.random.default_rng(0)
    q = Rotation.random(sk.template.n_bodies, random_state=1).as_quat(scalar_first=True)
    b = forward_kinematics(sk, rng.normal(size=3), q)
    np.testing.assert_allclose(np.linalg.norm(b.end - b.start, axis=1), sk.lengths)


def test_quaternions_need_not_be_unit(tiny):
    q = _pose(tiny, l_arm=[S45, S45, 0, 0]) * 3.0
    np.testing.assert_allclose(
        forward_kinematics(tiny, np.zeros(3), q).end,
        forward_kinematics(tiny, np.zeros(3), q / 3.0).end,
    )


def test_batch_of_frames_equals_frame_by_frame():
    sk = load_template("sheep").skeleton()
    n = 7
    q = Rotation.random(n * sk.template.n_bodies, random_state=2).as_quat(scalar_first=True)
    q = q.reshape(n, sk.template.n_bodies, 4)
    root = np.random.default_rng(3).normal(size=(n, 3))
    batch = forward_kinematics(sk, root, q)
    for t in range(n):
        one = forward_kinematics(sk, root[t], q[t])
        np.testing.assert_array_equal(batch.end[t], one.end)
        np.testing.assert_array_equal(batch.rotation[t], one.rotation)


def test_wrong_shapes_raise_value_error(tiny):
    with pytest.raises(ValueError, match="quaternions"):
        forward_kinematics(tiny, np.zeros(3), np.zeros((3, 4)))
