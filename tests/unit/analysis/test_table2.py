"""Table II (analysis.table2): the joint position difference between two skeletons of the
tiny template."""

import numpy as np
import pytest

from analysis.table2 import joint_difference, reference_pose_joints
from tracker.body.template import load_template


# ----- Table II: joint position difference -------------------------------------------------
@pytest.fixture(scope="module")
def tiny():
    return load_template("tiny")


def _with(tpl, name, delta):
    b = tpl.default_parameters()
    b[tpl.parameter_names.index(name)] += delta
    return tpl.skeleton(b)


def test_longer_leaf_bone_moves_only_its_end_joint_along_its_direction(tiny):
    # tiny joints: root, trunk end, l_arm end, r_arm end, head end; the head is a leaf
    ref, longer = tiny.skeleton(), _with(tiny, "length_head", 0.1)
    moved = reference_pose_joints(longer) - reference_pose_joints(ref)
    head = 1 + tiny.segment_index["head"]
    expect = np.zeros_like(moved)
    expect[head] = 0.1 * tiny.directions[tiny.segment_index["head"]]
    assert np.allclose(moved, expect, atol=1e-12)
    d = joint_difference(longer, ref)  # one joint of five moves by 10 cm
    assert d["mean"] == pytest.approx(2.0, abs=1e-9)
    assert d["max"] == pytest.approx(10.0, abs=1e-9)
    assert d["std"] == pytest.approx(4.0, abs=1e-9)  # sqrt(100/5 - 2**2)


def test_longer_root_bone_moves_every_joint_downstream_of_it(tiny):
    # the trunk carries both arms and the head: four of five joints move 10 cm up
    ref, longer = tiny.skeleton(), _with(tiny, "length_trunk", 0.1)
    moved = reference_pose_joints(longer) - reference_pose_joints(ref)
    assert np.allclose(moved[0], 0.0) and np.allclose(moved[1:], [0.0, 0.0, 0.1], atol=1e-12)
    d = joint_difference(longer, ref)
    assert d["mean"] == pytest.approx(8.0, abs=1e-9)
    assert d["max"] == pytest.approx(10.0, abs=1e-9)


def test_identical_skeletons_differ_by_zero_even_from_two_loads_of_the_template(tiny):
    d = joint_difference(tiny.skeleton(), load_template("tiny").skeleton())
    assert d == {"mean": 0.0, "std": 0.0, "max": 0.0}


def test_skeletons_of_different_templates_are_refused(tiny):
    with pytest.raises(ValueError, match="different templates"):
        joint_difference(tiny.skeleton(), load_template("sheep").skeleton())
