"""The tracker's quality on whole simulated recordings tracked with the true skeleton."""

import pytest

from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.track import track

# Measured (simulator version 4, benchmark version 6): labeling accuracy where it misses
# 98%. None does: sheep recording 0, 97.96% with version 5, reaches 98.10% since a marker
# can move to a bone no marker holds (tracker.kernels.markers.moves_with_neighbour).
LABELING_MISSED: dict[tuple[str, int], str] = {}


def _gt_case(dataset, index):
    missed = LABELING_MISSED.get((dataset, index))
    if missed is None:
        return pytest.param(dataset, index)
    return pytest.param(dataset, index, marks=pytest.mark.xfail(strict=True, reason=missed))


@pytest.mark.parametrize(
    ("dataset", "index"), [_gt_case(d, i) for d in ("sheep", "female", "male") for i in range(4)]
)
def test_ground_truth_skeleton_labels_and_follows_every_default_recording(
    default_recording, dataset, index
):
    rec = default_recording(dataset, index)
    res = track(rec, rec.truth.skeleton())
    assert res.truth["labeling_accuracy"] >= 0.98
    assert res.truth["root_within_5cm"] >= 0.99
    assert res.truth["frames_lost"] == 0


@pytest.mark.parametrize("dataset", ["sheep", "female", "male"])
def test_full_length_recording_is_tracked_without_losing_the_body(dataset):
    rec = simulate_recording(dataset, 0, "full", seed=0)
    assert rec.n_frames >= 6000
    res = track(rec, rec.truth.skeleton())
    assert res.truth["root_within_5cm"] >= 0.99
    assert res.reinitializations == 0
