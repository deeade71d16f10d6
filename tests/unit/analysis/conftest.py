"""Shared by the analysis tests."""

import pytest

from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.track import track


@pytest.fixture(scope="module")
def tracked():
    """The tiny recording tracked with its true skeleton and with one 1.5 times too big."""
    rec = simulate_recording("tiny", 0, "small", 0)
    true_sk = rec.truth.skeleton()
    tpl = true_sk.template
    wrong_sk = tpl.skeleton(tpl.default_parameters() * 1.5)
    return rec, true_sk, track(rec, true_sk), wrong_sk, track(rec, wrong_sk)
