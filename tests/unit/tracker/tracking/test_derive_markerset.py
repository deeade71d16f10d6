"""tracker.tracking.derive_markerset: a marker set from one labeled trial."""

import numpy as np
import pytest

from tracker.io.recording import GroundTruth, Recording
from tracker.tracking.derive_markerset import derive_markerset


def test_the_derived_set_puts_nearly_every_marker_on_its_true_segment(default_recording):
    rec = default_recording("male", 1)
    tpl = rec.truth.skeleton().template
    derived = derive_markerset(rec, tpl.skeleton()).markerset
    names = tpl.segment_names
    true = {
        m: names[s] for m, s in zip(rec.truth.marker_names, rec.truth.marker_segment, strict=True)
    }
    right = sum(derived.segment_of().get(m) == s for m, s in true.items())
    assert right >= 0.9 * len(true), derived.segments
    assert derived.n_markers == len(true)


def test_a_trial_without_labels_is_refused_by_name():
    rec = Recording.from_frames([np.zeros((3, 3))], 100.0, name="blank",
                                truth=GroundTruth(np.full(3, -1), ()))  # fmt: skip
    from tracker.body.template import load_template

    with pytest.raises(ValueError, match="blank: no labeled markers"):
        derive_markerset(rec, load_template("human_male").skeleton())
