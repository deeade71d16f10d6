"""Importing Acclaim skeleton files (ASF) as templates: axes, units, groups, limits, errors."""

import dataclasses
import math
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bonebench.errors import TemplateError
from tests.conftest import DATA
from tracker.body.asf import read_asf
from tracker.body.kinematics import forward_kinematics, identity_quaternions
from tracker.body.template import load_template
from tracker.body.template_file import write_template
from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.evaluate import labeling_accuracy
from tracker.tracking.track import track

EXAMPLE = DATA / "example.asf"
UNIT = 0.0254 / 0.45  # metres per file unit of a CMU-style file (length 0.45)


@pytest.fixture(scope="module")
def tpl():
    return read_asf(EXAMPLE)


def _segment(tpl, name):
    return tpl.segments[tpl.segment_index[name]]


def _asf(tmp_path, bones: str, hierarchy: str, units="length 0.45\n  angle deg", name="t.asf"):
    """A small ASF file: the bone blocks and hierarchy lines as given."""
    text = (
        f":version 1.10\n:name test\n:units\n  mass 1.0\n  {units}\n"
        ":root\n  order TX TY TZ RX RY RZ\n"
        f"  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n{bones}"
        f":hierarchy\n  begin\n{hierarchy}  end\n"
    )
    path = tmp_path / name
    path.write_text(text)
    return path


def _bone(name, direction, length, axis="0 0 0", dof="", limits=""):
    lines = [f"  begin\n    name {name}\n    direction {direction}\n    length {length}"]
    lines.append(f"    axis {axis} XYZ")
    if dof:
        lines.append(f"    dof {dof}")
    if limits:
        lines.append(f"    limits {limits}")
    return "\n".join(lines) + "\n  end\n"


# ----- the example file -------------------------------------------------------------
def test_hierarchy_with_root_children_as_root_segments(tpl):
    assert tpl.n_segments == 22
    assert tpl.root_segments == ("lhipjoint", "rhipjoint", "lowerback")
    parent = {s.name: s.parent for s in tpl.segments}
    expect = {
        "lfemur": "lhipjoint", "ltibia": "lfemur", "lfoot": "ltibia", "rfoot": "rtibia",
        "upperback": "lowerback", "thorax": "upperback", "lowerneck": "thorax",
        "upperneck": "lowerneck", "head": "upperneck", "lclavicle": "thorax",
        "rclavicle": "thorax", "lhumerus": "lclavicle", "lradius": "lhumerus",
        "lhand": "lradius", "rhand": "rradius",
    }  # fmt: skip
    assert {k: parent[k] for k in expect} == expect
    assert tpl.dof == 3 + 3 * (22 - 3 + 1)


def test_directions_are_in_bonebench_axes(tpl):
    femur = _segment(tpl, "lfemur").direction
    np.testing.assert_allclose(
        femur, [0.0, math.sin(math.radians(20)), -math.cos(math.radians(20))], atol=1e-6
    )
    assert _segment(tpl, "rfemur").direction[1] < 0  # the right leg to -y
    hip = _segment(tpl, "lhipjoint").direction  # ASF (0.62, -0.70, 0.35): left, down, forward
    np.testing.assert_allclose(
        hip, np.array([0.35, 0.62, -0.70]) / np.linalg.norm([0.35, 0.62, -0.70])
    )
    assert _segment(tpl, "lfoot").direction[0] > 0.9  # toes forward (+x)
    assert _segment(tpl, "lowerback").direction[2] > 0.99  # up
    np.testing.assert_array_equal(_segment(tpl, "lhumerus").direction, [0.0, 1.0, 0.0])  # T pose
    np.testing.assert_array_equal(_segment(tpl, "rhumerus").direction, [0.0, -1.0, 0.0])


def test_lengths_are_metres_and_pairs_are_averaged(tpl):
    assert _segment(tpl, "ltibia").length == pytest.approx(7.55 * UNIT, rel=1e-12)
    assert _segment(tpl, "head").length == pytest.approx(1.8 * UNIT, rel=1e-12)
    # the file's femurs differ (7.45 and 7.35): the pair shares their mean
    assert _segment(tpl, "lfemur").length == _segment(tpl, "rfemur").length
    assert _segment(tpl, "lfemur").length == pytest.approx(7.40 * UNIT, rel=1e-12)
    assert 0.8 < _segment(tpl, "lfemur").length + _segment(tpl, "ltibia").length < 0.9
    cm = read_asf(EXAMPLE, length_unit=0.01)  # a file in centimetres, whatever :units says
    assert _segment(cm, "ltibia").length == pytest.approx(0.0755, rel=1e-12)


def test_left_right_pairs_share_one_group(tpl):
    groups = {g.name: g.segments for g in tpl.groups}
    for stem in ("hipjoint", "femur", "tibia", "foot", "clavicle", "humerus", "radius", "hand"):
        assert groups[stem] == (f"l{stem}", f"r{stem}")
    for single in ("lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head"):
        assert groups[single] == (single,)
    assert tpl.n_parameters == 2 * 14
    assert "length_femur" in tpl.parameter_names


def test_widths_come_from_bone_name_keywords(tpl):
    male = load_template("human_male")
    assert _segment(tpl, "lfemur").width == _segment(male, "l_thigh").width
    assert _segment(tpl, "ltibia").width == _segment(male, "l_shank").width
    assert _segment(tpl, "lhumerus").width == _segment(male, "l_upper_arm").width
    assert _segment(tpl, "head").width == _segment(male, "head").width
    mine = read_asf(EXAMPLE, widths={"femur": 0.1, "head": 0.12})
    assert _segment(mine, "rfemur").width == 0.1 and _segment(mine, "head").width == 0.12


def test_limits_project_each_dof_on_the_parent_axes(tpl):
    # the knee turns about local x of axis (0 0 20): bonebench (0, cos 20, sin 20)
    c, s = math.cos(math.radians(20)), math.sin(math.radians(20))
    knee = np.degrees(_segment(tpl, "ltibia").limits)
    np.testing.assert_allclose(knee, [[-1, 1], [-10 * c, 170 * c], [-10 * s, 170 * s]], atol=1e-4)
    # a spine frame aligned with the file axes: ASF rx ry rz are bonebench y z x
    back = np.degrees(_segment(tpl, "upperback").limits)
    np.testing.assert_allclose(back, [[-30, 30], [-20, 45], [-30, 30]], atol=1e-9)
    # the right side is the mirror image: x and z ranges negate, y stays
    left, right = _segment(tpl, "lfemur").limits, _segment(tpl, "rfemur").limits
    np.testing.assert_array_equal(right[1], left[1])
    np.testing.assert_array_equal(right[[0, 2]], -left[[0, 2], ::-1])
    assert all(_segment(tpl, r).limits.sum() == 0 for r in tpl.root_segments)


def test_a_knee_limit_is_the_rotation_it_describes(tpl):
    # at the ASF limit theta, the knee's turn relative to the thigh is C Rx(theta) C^-1,
    # in bonebench axes; its rotation vector must sit on the imported box's edge
    p = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], dtype=float)
    frame = Rotation.from_euler("z", 20, degrees=True).as_matrix()
    box = np.degrees(_segment(tpl, "ltibia").limits)
    for theta, edge in ((170.0, 1), (-10.0, 0)):
        turn = p @ frame @ Rotation.from_euler("x", theta, degrees=True).as_matrix() @ frame.T @ p.T
        rotvec = np.degrees(Rotation.from_matrix(turn).as_rotvec())
        np.testing.assert_allclose(rotvec[1:], box[1:, edge], atol=1e-3)


def test_the_imported_skeleton_builds_and_stands(tpl):
    sk = tpl.skeleton()
    bones = forward_kinematics(sk, np.zeros(3), identity_quaternions(tpl.n_bodies))
    ankle = bones.end[tpl.segment_index["ltibia"]]
    assert ankle[1] > 0.2 and -1.0 < ankle[2] < -0.8  # CMU's legs-apart rest pose
    head = bones.end[tpl.segment_index["head"]]
    assert 0.6 < head[2] < 0.8 and abs(head[1]) < 1e-12


def test_imported_template_round_trips_through_a_file(tpl, tmp_path):
    back = load_template(write_template(tpl, tmp_path / "example.toml"))
    np.testing.assert_array_equal(back.default_parameters(), tpl.default_parameters())
    np.testing.assert_array_equal(back.limits, tpl.limits)
    assert back.groups == tpl.groups


def test_imported_template_tracks_a_synthetic_recording(tpl):
    """Measured: about 81% of observations labeled (and labeled right) on this 3 s take,
    against 98% with the subject's own template; the truth is set aside because the
    recording's own skeleton, which track() would score against, is another template."""
    rec = simulate_recording("male", 0, "small", 0, duration=3.0)
    start = rec.truth.manual_start_frame
    res = track(dataclasses.replace(rec, truth=None), tpl.skeleton(), start_frame=start)
    first = rec.offsets[start]
    ids, labels = res.identities[first:], rec.truth.labels[first:]
    assert np.mean(ids >= 0) > 0.5
    assert labeling_accuracy(labels, ids) > 0.5
    assert res.frames_tracked == rec.n_frames - start and np.isfinite(res.loss)


# ----- options ----------------------------------------------------------------------
def test_short_bones_merge_into_their_children(tmp_path):
    bones = (
        _bone("pelvis", "0 1 0", 0)  # zero length: gone, its child starts at the root
        + _bone("spine", "0 1 0", 8, dof="rx ry rz")
        + _bone("nub", "1 0 0", 0.1, dof="rx")  # 6 mm: merged into the head
        + _bone("head", "0 1 0", 3, dof="rx ry rz")
        + _bone("tip", "0 0 1", 0.05)  # a short leaf: dropped
    )
    path = _asf(
        tmp_path,
        bones,
        "    root pelvis\n    pelvis spine\n    spine nub\n    nub head\n    head tip\n",
    )
    t = read_asf(path)
    assert t.segment_names == ("spine", "head")
    assert t.root_segments == ("spine",)
    head = _segment(t, "head")
    np.testing.assert_allclose(
        head.direction * head.length, [0, 0.1 * UNIT, 3 * UNIT]
    )  # nub + head
    assert "leaves dropped): pelvis, nub, tip" in t.description


def test_exclude_and_no_symmetry(tmp_path):
    t = read_asf(EXAMPLE, exclude=["lhand", "rhand", "lowerneck"])
    assert {"lhand", "rhand", "lowerneck", "upperneck", "head"}.isdisjoint(t.segment_names)
    free = read_asf(EXAMPLE, symmetric=False)
    assert all(len(g.segments) == 1 for g in free.groups) and len(free.groups) == 22
    assert _segment(free, "lfemur").length == pytest.approx(7.45 * UNIT)
    with pytest.raises(ValueError, match="unknown bones"):
        read_asf(EXAMPLE, exclude=["tail"])


def test_a_pair_that_does_not_mirror_stays_two_bones(tmp_path):
    bones = (
        _bone("lhip", "1 -1 0", 2) + _bone("rhip", "-1 -1 0", 2)
        + _bone("lleg", "0 -1 0", 8, dof="rx") + _bone("rleg", "-0.5 -1 0", 8, dof="rx")
        + _bone("lfoot", "0 0 1", 2) + _bone("rfoot", "0 0 1", 2)
    )  # fmt: skip
    hierarchy = "    root lhip rhip\n    lhip lleg\n    rhip rleg\n    lleg lfoot\n    rleg rfoot\n"
    t = read_asf(_asf(tmp_path, bones, hierarchy))
    groups = {g.name: g.segments for g in t.groups}
    assert groups["hip"] == ("lhip", "rhip")
    assert groups["lleg"] == ("lleg",) and groups["rleg"] == ("rleg",)  # 27 degrees apart
    assert groups["lfoot"] == ("lfoot",)  # its parents are no pair any more
    assert "lleg/rleg" in t.description


def test_radians_and_other_axes(tmp_path):
    bones = _bone("spine", "0 1 0", 5) + _bone("arm", "1 0 0", 5, dof="rx", limits="(-0.5 1.0)")
    hierarchy = "    root spine\n    spine arm\n"
    t = read_asf(_asf(tmp_path, bones, hierarchy, units="length 0.45\n  angle rad"))
    np.testing.assert_allclose(_segment(t, "arm").limits[1], [-0.5, 1.0], atol=1e-5)  # ASF x = y
    z_up = read_asf(_asf(tmp_path, bones, hierarchy, name="z.asf"), axes="xyz")
    np.testing.assert_array_equal(_segment(z_up, "spine").direction, [0.0, 1.0, 0.0])
    for bad in ("xxy", "yxz", "up"):
        with pytest.raises(ValueError, match="axes"):
            read_asf(EXAMPLE, axes=bad)


# ----- errors -----------------------------------------------------------------------
def _lines(path):
    return path.read_text().splitlines()


def _line_of(path, text):
    return next(i for i, line in enumerate(_lines(path), 1) if text in line)


def test_missing_hierarchy_names_file_and_line(tmp_path):
    text = EXAMPLE.read_text()
    path = tmp_path / "nohier.asf"
    path.write_text(text[: text.index(":hierarchy")])
    with pytest.raises(
        TemplateError, match=rf"nohier\.asf: line {len(_lines(path))}: .*:hierarchy"
    ):
        read_asf(path)


def test_unknown_parent_names_file_and_line(tmp_path):
    path = tmp_path / "parent.asf"
    path.write_text(EXAMPLE.read_text().replace("    lradius lhand", "    lwrist lhand"))
    line = _line_of(path, "lwrist lhand")
    with pytest.raises(
        TemplateError, match=rf"parent\.asf: line {line}: .*unknown parent 'lwrist'"
    ):
        read_asf(path)


def test_non_numeric_length_names_file_and_line(tmp_path):
    path = tmp_path / "length.asf"
    path.write_text(EXAMPLE.read_text().replace("length 7.55", "length long", 1))
    line = _line_of(path, "length long")
    with pytest.raises(
        TemplateError, match=rf"length\.asf: line {line}: bone 'ltibia' length: 'long'"
    ):
        read_asf(path)


BAD = [  # (text in the example, replacement, text on the line named (+ offset), message)
    (
        "    thorax lowerneck",
        "    thorax lowernek",
        ("thorax lowernek", 0),
        "unknown bone 'lowernek'",
    ),
    (
        "limits (-10.0 170.0)",
        "limits (-10 170) (0 1)",
        ("(-10 170) (0 1)", 0),
        "2 limits for 1 dof",
    ),
    ("limits (-10.0 170.0)", "limits (170 -10)", ("limits (170 -10)", 0), "low 170.0 above high"),
    ("dof rx\n", "dof rq\n", ("dof rq", 0), "unknown dof 'rq'"),
    ("    rradius rhand\n", "", ("name rhand", -2), "'rhand' is not in :hierarchy"),
    ("     name rhand\n", "     name rhand\n  begin\n", ("name rhand", 1), "begin inside bone"),
    ("axis 0 0 20  XYZ", "axis 0 0 20  XYQ", ("XYQ", 0), "not a permutation of XYZ"),
]


@pytest.mark.parametrize("old, new, where, message", BAD)
def test_other_parse_errors_name_file_and_line(tmp_path, old, new, where, message):
    path = tmp_path / "bad.asf"
    text = EXAMPLE.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    line = _line_of(path, where[0]) + where[1]
    with pytest.raises(TemplateError, match=rf"bad\.asf: line {line}: .*{re.escape(message)}"):
        read_asf(path)


def test_missing_file_is_a_template_error(tmp_path):
    with pytest.raises(TemplateError, match="no such ASF file"):
        read_asf(tmp_path / "none.asf")
