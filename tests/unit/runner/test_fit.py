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
