"""The tracker's quality on whole simulated recordings tracked with the true skeleton.

The labeling bar is a statistical one over many recordings rather than a level pinned per
recording with a list of known misses: the 12 default-profile recordings of seed 0 (4 per
dataset, about 20 s at 100 Hz each; ``bonebench bench labeling`` runs the same check over
36, too slow for the suite)."""

import numpy as np
import pytest

from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.track import track

DEFAULT = [(d, i) for d in ("sheep", "female", "male") for i in range(4)]  # n = 12, seed 0

# Labeling accuracy over the 12 (measured today: mean 0.9916, standard deviation 0.0050,
# lowest 0.9810 on sheep 0, then 0.9840 on female 2; all 12 at 0.98 or more):
# - the mean at least 0.99. The mean of 12 moves far less than one recording (0.0050 /
#   sqrt(12), about 0.0015), so a change that costs 0.2 points of accuracy on average, or
#   2 points on one recording, fails it; a change that moves single recordings by a few
#   tenths of a point either way does not.
# - at least 11 of 12 reach 0.98 (the per-recording level of the issue), so the mean
#   cannot hide one recording going bad; and none below 0.97, far under every one today.
LABELING_MEAN, LABELING_LEVEL, LABELING_REACH, LABELING_FLOOR = 0.99, 0.98, 11, 0.97


@pytest.mark.parametrize(("dataset", "index"), DEFAULT)
def test_ground_truth_skeleton_follows_every_default_recording(tracked_default, dataset, index):
    truth = tracked_default(dataset, index).truth
    assert truth["root_within_5cm"] >= 0.99
    assert truth["frames_lost"] == 0
    assert truth["labeling_accuracy"] >= LABELING_FLOOR


def test_ground_truth_skeleton_labels_the_default_recordings_well_on_average(tracked_default):
    acc = {f"{d}_{i}": tracked_default(d, i).truth["labeling_accuracy"] for d, i in DEFAULT}
    values = np.array(list(acc.values()))
    assert np.mean(values) >= LABELING_MEAN, acc
    assert np.sum(values >= LABELING_LEVEL) >= LABELING_REACH, acc


@pytest.mark.parametrize("dataset", ["sheep", "female", "male"])
def test_full_length_recording_is_tracked_without_losing_the_body(dataset):
    rec = simulate_recording(dataset, 0, "full", seed=0)
    assert rec.n_frames >= 6000
    res = track(rec, rec.truth.skeleton())
    assert res.truth["root_within_5cm"] >= 0.99
    assert res.reinitializations == 0


def _at_rate(job):
    dataset, index, rate = job
    rec = simulate_recording(dataset, index, "small", seed=0, rate=rate)
    truth = track(rec, rec.truth.skeleton()).truth
    return truth["labeling_accuracy"], truth["root_within_5cm"]


def test_recordings_at_60_and_240_hz_track_as_well_as_at_100_hz():
    """Gates and windows are set in seconds: the same three small recordings (one per body,
    simulated at each rate) label as well at 60 and 240 Hz as at 100 Hz, on average within
    one point of accuracy (measured: 0.994, 0.993, 0.998), and the body is never lost."""
    from tests.conftest import map_on_both_cores

    rates = (60.0, 100.0, 240.0)
    jobs = [(d, 0, r) for r in rates for d in ("sheep", "female", "male")]
    rows = dict(zip(jobs, map_on_both_cores(_at_rate, jobs), strict=True))
    mean = {r: np.mean([acc for (_, _, q), (acc, _) in rows.items() if q == r]) for r in rates}
    assert min(root for _, root in rows.values()) >= 0.99, rows
    assert mean[60.0] >= mean[100.0] - 0.01 and mean[240.0] >= mean[100.0] - 0.01, mean
