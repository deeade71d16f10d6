"""Writing templates back to TOML (exact round trips, fitted skeletons) and scaling them."""

import math

import numpy as np
import pytest

from tracker.body.template import Skeleton, builtin_templates, load_template
from tracker.body.template_file import scale_template, write_template


def assert_same_template(a, b):
    """Every field the loader fills, compared to the bit."""
    assert a.name == b.name
    assert a.description == b.description
    assert a.segment_names == b.segment_names
    for sa, sb in zip(a.segments, b.segments, strict=True):
        assert sa.parent == sb.parent, sa.name
        assert sa.length == sb.length and sa.width == sb.width, sa.name
        assert sa.markers == sb.markers, sa.name
        np.testing.assert_array_equal(sa.direction, sb.direction, err_msg=sa.name)
        np.testing.assert_array_equal(sa.limits, sb.limits, err_msg=sa.name)
    assert a.groups == b.groups
    assert a.manual_guess == b.manual_guess
    np.testing.assert_array_equal(a.default_parameters(), b.default_parameters())
    np.testing.assert_array_equal(a.limits, b.limits)
    if a.manual_guess:
        np.testing.assert_array_equal(a.manual_guess_parameters(), b.manual_guess_parameters())


@pytest.mark.parametrize("name", builtin_templates())
def test_every_builtin_template_round_trips_exactly(name, tmp_path):
    t = load_template(name)
    path = write_template(t, tmp_path / f"{name}.toml")
    assert path == tmp_path / f"{name}.toml"
    assert_same_template(t, load_template(path))


def test_written_file_says_who_wrote_it_and_from_what(tmp_path):
    text = write_template(load_template("tiny"), tmp_path / "t.toml").read_text()
    head = text.splitlines()[:3]
    assert all(line.startswith("#") for line in head)
    assert "written by bonebench" in head[0]
    assert "'tiny'" in head[1] and "tiny.toml" in head[1]


def test_header_names_a_builtin_template_without_this_machines_path(tmp_path):
    head = write_template(load_template("tiny"), tmp_path / "a.toml").read_text().splitlines()
    assert "built in, tracker/body/templates/tiny.toml" in head[1] and "/work" not in head[1]
    second = write_template(load_template(tmp_path / "a.toml"), tmp_path / "b.toml")
    assert str(tmp_path / "a.toml") in second.read_text().splitlines()[1]  # a user's file


def test_a_fitted_skeleton_becomes_a_template_with_its_parameters(tmp_path):
    t = load_template("sheep")
    rng = np.random.default_rng(0)
    b = t.default_parameters() * rng.uniform(0.8, 1.2, t.n_parameters)
    sk = t.skeleton(b)
    fitted = load_template(write_template(t, tmp_path / "fitted.toml", skeleton=sk))
    np.testing.assert_array_equal(fitted.default_parameters(), t.parameters_of(sk))
    np.testing.assert_array_equal(fitted.skeleton().lengths, sk.lengths)
    np.testing.assert_array_equal(fitted.skeleton().widths, sk.widths)
    assert fitted.groups == t.groups
    np.testing.assert_array_equal(fitted.limits, t.limits)
    assert fitted.manual_guess == t.manual_guess  # the guess is the template's, not the fit's


def test_segments_outside_groups_take_the_skeletons_values_too(tmp_path):
    t = load_template("human_male")
    sk = t.skeleton()
    lengths, widths = sk.lengths.copy(), sk.widths.copy()
    lengths[t.segment_index["l_hand"]] = 0.1
    written = load_template(write_template(t, tmp_path / "m.toml", Skeleton(t, lengths, widths)))
    assert written.skeleton().lengths[t.segment_index["l_hand"]] == 0.1


def test_skeleton_of_another_template_or_asymmetric_is_refused(tmp_path):
    t = load_template("tiny")
    with pytest.raises(ValueError, match="does not fit template 'tiny'"):
        write_template(t, tmp_path / "x.toml", skeleton=load_template("sheep").skeleton())
    sk = t.skeleton()
    sk.lengths[t.segment_index["l_arm"]] += 0.1
    with pytest.raises(ValueError, match="symmetry of group 'arm'"):
        write_template(t, tmp_path / "x.toml", skeleton=sk)
    assert not (tmp_path / "x.toml").exists()


def test_name_and_description_survive_any_characters(tmp_path):
    text = '\nstarts with a newline, "quotes", """three""", back\\slash,\ttab, \x01, émigré\n'
    path = write_template(
        load_template("tiny"), tmp_path / "d.toml", name='my "tiny"', description=text
    )
    back = load_template(path)
    assert back.name == 'my "tiny"'
    assert back.description == text


def test_scaling_multiplies_every_length_and_width():
    t = load_template("human_male")
    big = scale_template(t, 1.1)
    np.testing.assert_allclose(big.default_parameters(), 1.1 * t.default_parameters(), rtol=1e-15)
    np.testing.assert_allclose(big.skeleton().lengths, 1.1 * t.skeleton().lengths, rtol=1e-15)
    np.testing.assert_allclose(big.skeleton().widths, 1.1 * t.skeleton().widths, rtol=1e-15)
    np.testing.assert_array_equal(big.limits, t.limits)
    np.testing.assert_array_equal(big.directions, t.directions)
    assert big.groups == t.groups and big.name == t.name
    assert "Scaled by 1.1" in big.description


def test_scaling_scales_the_manual_guess_and_writes_back(tmp_path):
    t = load_template("sheep")
    big = scale_template(t, 1.1)
    np.testing.assert_allclose(
        big.manual_guess_parameters(), 1.1 * t.manual_guess_parameters(), rtol=1e-15
    )
    assert_same_template(big, load_template(write_template(big, tmp_path / "big.toml")))


@pytest.mark.parametrize("factor", [0, -1.5, math.nan, math.inf, "big", None, True])
def test_bad_scale_factor_is_a_value_error_naming_it(factor):
    with pytest.raises(ValueError, match=f"got {factor!r}"):
        scale_template(load_template("tiny"), factor)
