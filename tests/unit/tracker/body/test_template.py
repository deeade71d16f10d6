"""Skeleton templates: the paper's dimensions, the B <-> segment mapping, validation."""

import numpy as np
import pytest

from bonebench.errors import TemplateError
from tracker.body.template import builtin_templates, load_template, template_from_dict


def test_builtin_templates_are_the_four_bodies():
    assert builtin_templates() == ["human_female", "human_male", "sheep", "tiny"]


def test_sheep_has_the_papers_dimensions():
    t = load_template("sheep")
    assert t.n_segments == 20
    assert len(t.root_segments) == 3
    assert t.n_bodies == 18
    assert t.dof == 57 == 3 + 3 * 18
    assert t.n_segment_parameters == 40
    assert t.n_parameters == 24
    assert int(t.marker_counts.sum()) == 40
    assert min(c for c in t.marker_counts) == 1  # some bones carry one marker only


@pytest.mark.parametrize("name", ["human_male", "human_female"])
def test_humans_have_18_free_parameters(name):
    t = load_template(name)
    assert t.n_parameters == 18
    assert sum(n.startswith("length_") for n in t.parameter_names) == 9
    assert 38 <= int(t.marker_counts.sum()) <= 44


def test_human_lengths_are_de_leva_per_sex():
    male, female = load_template("human_male").skeleton(), load_template("human_female").skeleton()
    idx_m, idx_f = male.template.segment_index, female.template.segment_index
    assert male.lengths[idx_m["l_thigh"]] == pytest.approx(0.4222)
    assert female.lengths[idx_f["l_thigh"]] == pytest.approx(0.3685)
    assert male.lengths[idx_m["lower_trunk"]] == pytest.approx(0.1457)
    assert female.lengths[idx_f["lower_trunk"]] == pytest.approx(0.1815)
    assert male.lengths[idx_m["upper_trunk"]] == pytest.approx(0.1707 + 0.2155)


def test_parameters_map_onto_both_sides_and_back():
    t = load_template("sheep")
    b = np.linspace(0.05, 0.5, t.n_parameters)
    sk = t.skeleton(b)
    i = t.segment_index
    k = [g.name for g in t.groups].index("femur")
    assert sk.lengths[i["l_femur"]] == sk.lengths[i["r_femur"]] == b[k]
    assert sk.widths[i["l_femur"]] == sk.widths[i["r_femur"]] == b[len(t.groups) + k]
    np.testing.assert_array_equal(sk.parameters(), b)


def test_segments_outside_every_group_keep_template_values():
    t = load_template("human_male")
    sk = t.skeleton(t.default_parameters() * 1.5)
    hand = t.segment_index["l_hand"]
    assert sk.lengths[hand] == t.segments[hand].length
    assert sk.lengths[t.segment_index["l_thigh"]] == pytest.approx(1.5 * 0.4222)


def test_asymmetric_skeleton_has_no_parameter_vector():
    t = load_template("tiny")
    sk = t.skeleton()
    sk.lengths[t.segment_index["l_arm"]] += 0.1
    with pytest.raises(ValueError, match="symmetry of group 'arm'"):
        t.parameters_of(sk)


@pytest.mark.parametrize(
    "bad, message",
    [
        ([0.5] * 5, "expects 6 parameters"),
        ([0.5] * 5 + [np.nan], "width_arm=nan"),
        ([0.5] * 5 + [-1.0], "width_arm=-1.0"),
    ],
)
def test_invalid_parameters_raise_value_error_naming_them(bad, message):
    with pytest.raises(ValueError, match=message):
        load_template("tiny").skeleton(bad)


def test_sheep_manual_guess_is_visibly_off():
    t = load_template("sheep")
    ratio = t.manual_guess_parameters() / t.default_parameters()
    assert np.max(np.abs(np.log(ratio))) > np.log(1.25)


def _tiny_dict():
    import tomllib

    from tracker.body.template import TEMPLATE_DIR

    return tomllib.loads((TEMPLATE_DIR / "tiny.toml").read_text())


def _expect_error(data, *fragments):
    with pytest.raises(TemplateError) as info:
        template_from_dict(data, source="/some/where/broken.toml")
    for f in ("broken.toml", *fragments):
        assert f in str(info.value)


def test_unknown_parent_names_file_and_segment():
    d = _tiny_dict()
    d["segment"][1]["parent"] = "torso"
    _expect_error(d, "'l_arm'", "unknown parent 'torso'")


def test_cycle_names_file_and_segment():
    d = _tiny_dict()
    d["segment"][0]["parent"] = "head"  # trunk -> head -> trunk
    _expect_error(d, "cycle")


@pytest.mark.parametrize("field", ["length", "width"])
def test_non_positive_length_or_width_names_segment(field):
    d = _tiny_dict()
    d["segment"][3][field] = 0.0
    _expect_error(d, "'head'", f"{field} must be positive")


def test_mismatched_symmetry_group_names_segment():
    d = _tiny_dict()
    d["segment"][2]["length"] = 0.45
    _expect_error(d, "group 'arm'", "'r_arm' does not mirror 'l_arm'")


def test_symmetry_group_needs_mirrored_directions():
    d = _tiny_dict()
    d["segment"][2]["direction"] = d["segment"][1]["direction"]
    _expect_error(d, "'r_arm'", "direction")


def test_missing_template_file_is_a_clear_error(tmp_path):
    with pytest.raises(TemplateError, match="no such template"):
        load_template(tmp_path / "nope.toml")


def test_malformed_toml_names_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[[segment]\nname=")
    with pytest.raises(TemplateError, match="bad.toml: not a valid TOML"):
        load_template(p)
