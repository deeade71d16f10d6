"""runner.fit's pieces: scaling a template to a subject's height, and the options a racing
optimizer plugin is started with."""

from __future__ import annotations

import pytest

from runner.fit import standing_height
from tracker.body.template import load_template


def test_height_scales_a_human_template_to_the_subject():
    from runner.fit import _scale

    male = load_template("human_male")
    assert standing_height(male) == pytest.approx(1.741, abs=0.01)
    assert _scale(male, 1.80, None) == pytest.approx(1.80 / standing_height(male))


def test_a_racing_plugin_starts_a_fit_of_several_recordings_from_the_template():
    from runner.fit import _optimizer_options

    assert _optimizer_options("tests.runner_plugins:RacingOptimizer", 2) == {
        "include_default": True
    }
    assert _optimizer_options("tests.runner_plugins:RacingOptimizer", 1) == {}
    assert _optimizer_options("random", 2) == {}


def test_a_fitted_bone_far_from_the_labels_reference_is_warned_about():
    from types import SimpleNamespace

    import numpy as np

    from runner.fit import FitOutcome, _references, _warnings
    from tracker.synthetic.simulate import simulate_recording

    rec = simulate_recording("male", 0, "small", 0, markerset="dense")
    tpl = rec.truth.skeleton().template
    thigh = tpl.parameter_names.index("length_thigh")
    b = tpl.default_parameters()
    b[thigh] *= 1.5  # a fit with a thigh half as long again
    o = FitOutcome(out=None, status="finished")
    o.references = _references(SimpleNamespace(recordings=[rec]), tpl.skeleton(b))
    assert {"thigh", "shank", "forearm"} <= set(o.references)
    warned = [w for w in _warnings(o) if "the labels give" in w]
    assert len(warned) == 1 and warned[0].startswith("fitted thigh")
    assert np.isclose(o.references["thigh"]["fitted"], b[thigh])
