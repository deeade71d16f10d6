"""tracker.io.frame_view: one tracked frame as plain arrays, stored and read back."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.io.frame_view import FrameView, frame_view


@pytest.fixture(scope="module")
def view():
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.track import track

    rec = simulate_recording("tiny", 0, "small", 0)
    skeleton = rec.truth.skeleton()
    result = track(rec, skeleton)
    t = rec.n_frames // 2
    return frame_view(rec, result, t, skeleton), result.identities[
        rec.offsets[t] : rec.offsets[t + 1]
    ]


def test_a_frame_view_keeps_the_identities_of_its_observations_through_storage(view):
    v, ids = view
    assert np.array_equal(v.identities, ids) and np.array_equal(v.free, ids < 0)
    back = FrameView.from_arrays(*v.as_arrays())
    assert np.array_equal(back.identities, ids)
    assert np.array_equal(back.bones[0], v.bones[0]) and back.frame == v.frame


def test_a_frame_view_stored_without_identities_reads_back_without_them(view):
    meta, arrays = view[0].as_arrays()
    del arrays["identities"]  # figure data written before identities were kept
    assert FrameView.from_arrays(meta, arrays).identities is None
