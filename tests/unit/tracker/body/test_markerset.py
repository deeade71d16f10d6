"""tracker.body.markerset: marker-set files, their built-ins, and their error messages."""

import numpy as np
import pytest

from tracker.body.markerset import (
    MarkerSetError,
    builtin_markersets,
    load_markerset,
    markerset_from_template,
    write_markerset,
)
from tracker.body.template import load_template

MALE = load_template("human_male")


def _file(tmp_path, text):
    path = tmp_path / "lab.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("template", ["human_male", "human_female"])
@pytest.mark.parametrize("name", ["dense", "lowerbody"])
def test_built_in_sets_fit_both_human_templates(name, template):
    mset = load_markerset(name, load_template(template))
    assert mset.counts(load_template(template)).sum() == mset.n_markers


def test_dense_set_has_about_55_markers_and_lowerbody_leaves_the_arms_unmarked():
    dense, lower = load_markerset("dense", MALE), load_markerset("lowerbody", MALE)
    assert 50 <= dense.n_markers <= 60
    unmarked = {s for s, n in zip(MALE.segment_names, lower.counts(MALE), strict=True) if n == 0}
    assert {"l_upper_arm", "r_forearm", "l_hand", "head"} <= unmarked
    assert all(len(c.markers) == 4 for c in lower.clusters)


def test_the_standard_set_is_the_templates_counts():
    mset = load_markerset("standard", MALE)
    assert np.array_equal(mset.counts(MALE), MALE.marker_counts)
    assert "standard" in builtin_markersets()


def test_a_written_set_reads_back_the_same(tmp_path):
    mset = markerset_from_template(MALE)
    back = load_markerset(write_markerset(mset, tmp_path / "m.toml", comment="two\nlines"), MALE)
    assert back.segments == mset.segments and back.template == "human_male"


def test_a_segment_the_template_lacks_is_named_with_the_file(tmp_path):
    path = _file(tmp_path, '[segments]\nl_thigh = ["A"]\nl_thig = ["B"]\n')
    with pytest.raises(MarkerSetError, match=r"lab\.toml.*'l_thig' is not in template"):
        load_markerset(path, MALE)


def test_a_marker_on_two_segments_is_named_with_its_line(tmp_path):
    path = _file(tmp_path, '[segments]\nl_thigh = ["A", "B"]\n\nl_shank = ["B"]\n')
    with pytest.raises(MarkerSetError, match=r"lab\.toml, line 4: marker 'B' is on both"):
        load_markerset(path)


def test_a_placement_outside_the_bone_is_named_with_its_line(tmp_path):
    path = _file(tmp_path, '[segments]\nl_shank = ["M"]\n[place.M]\naxial = 1.5\n')
    with pytest.raises(MarkerSetError, match=r"line 3: \[place\.M\]: axial must be a fraction"):
        load_markerset(path)


def test_an_unknown_key_and_a_broken_file_are_named(tmp_path):
    with pytest.raises(MarkerSetError, match=r"line 1: unknown key 'segmnts'"):
        load_markerset(_file(tmp_path, '[segmnts]\nl_shank = ["M"]\n'))
    with pytest.raises(MarkerSetError, match=r"lab\.toml: not a valid TOML file"):
        load_markerset(_file(tmp_path, "[segments\n"))
    with pytest.raises(MarkerSetError, match=r"nosuch\.toml: no such marker-set file"):
        load_markerset(tmp_path / "nosuch.toml")


def test_a_cluster_across_segments_is_refused(tmp_path):
    text = '[segments]\nl_shank = ["A", "B"]\nl_thigh = ["C"]\n[cluster.p]\nmarkers = ["A", "C"]\n'
    with pytest.raises(MarkerSetError, match=r"line 4: \[cluster\.p\]: 2 to 4 markers, all on one"):
        load_markerset(_file(tmp_path, text))
