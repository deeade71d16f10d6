"""The real-data scores of tracker.tracking.evaluate on hand-made label arrays with known
answers."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tracker.tracking import evaluate as ev


def _copy_case():
    """Three frames of markers 0 and 1 and a copy of marker 0 (label -1)."""
    p0, p1 = np.array([0.1, 0.2, 0.3]), np.array([1.0, 0.0, 0.0])
    points = np.array([p0, p1, p0, p1, p0, p0, p0, p1, p0 + 1e-3])
    truth = np.array([0, 1, -1, 1, -1, 0, 0, 1, -1])  # frame 2's -1 is no copy (1 mm off)
    offsets = np.array([0, 3, 6, 9])
    return truth, points, offsets


def test_purity_known_answer():
    truth = np.array([0, 0, 0, 1, 1, -1, -2, 2])
    ids = np.array([5, 5, 6, 6, 6, 7, -1, -1])
    # id 5: {0, 0} pure; id 6: {0, 1, 1} majority 1, so the 0 is wrong; id 7: a ghost
    assert ev.labeling_purity(truth, ids) == pytest.approx(4 / 6)
    assert ev.labeled_share(truth, ids) == pytest.approx(5 / 6)
    assert np.isnan(ev.labeling_purity(truth, np.full(8, -1)))


def test_added_ghosts_vote_as_ghosts():
    # three labeled -2 ghosts on id 7 must not make it stand for the highest marker
    truth = np.array([0, 0, 1, -2, -2, -2])
    ids = np.array([5, 5, 7, 7, 7, 7])
    as_minus_one = np.where(truth < 0, -1, truth)
    assert ev.labeling_purity(truth, ids) == pytest.approx(2 / 6)
    assert ev.labeling_accuracy(truth, ids) == ev.labeling_accuracy(as_minus_one, ids)
    assert ev.labeling_accuracy(as_minus_one, ids) == pytest.approx(2 / 6)
    assert ev.ghost_unlabeled_share(truth, ids) == 0.0
    assert ev.ghost_unlabeled_share(truth, np.r_[ids[:3], -1, -1, 7]) == pytest.approx(2 / 3)
    assert np.isnan(ev.ghost_unlabeled_share(as_minus_one, ids))


def test_copies_count_as_the_marker_they_copy():
    truth, points, offsets = _copy_case()
    copies, originals = ev.copy_pairs(truth, points, offsets)
    assert list(copies) == [2, 4] and list(originals) == [0, 5]
    assert list(ev.physical_labels(truth, points, offsets)) == [0, 1, 0, 1, 0, 0, 0, 1, -1]
    # the tracker gives id 3 to marker 0's original in frame 0, to its copy in frame 1
    ids = np.array([3, 4, -1, 4, 3, -1, 3, 4, -1])
    assert ev.labeling_purity(truth, ids, points, offsets) == 1.0
    assert ev.labeling_purity(truth, ids) == pytest.approx(5 / 6)  # literal: copy is a ghost
    assert ev.labeled_share(truth, ids, points, offsets) == 1.0
    assert ev.labeled_share(truth, ids) == pytest.approx(5 / 6)
    assert ev.copy_unlabeled_share(truth, ids, points, offsets) == 1.0
    both = np.array([3, 4, 9, 4, 3, -1, 3, 4, -1])  # frame 0: the copy is a second marker
    assert ev.copy_unlabeled_share(truth, both, points, offsets) == pytest.approx(1 / 2)
    assert np.isnan(ev.copy_unlabeled_share(np.array([0, 1]), np.array([0, 1]),
                                            points[:2], np.array([0, 2])))  # fmt: skip


def test_lost_frames_from_the_trackers_terms():
    result = SimpleNamespace(
        terms={"uo": np.array([1.0, 0.1, 0.6, 0.2, 0.0]), "cov": np.array([1.0, 0, 0, 0.7, 0])}
    )
    assert list(ev.lost_frames(result)) == [True, False, True, True, False]
    assert ev.frames_without_loss(result) == pytest.approx(2 / 5)
    assert ev.frames_without_loss(result, max_unlabeled=0.7, max_uncovered=0.8) == 0.8
    empty = SimpleNamespace(terms={"uo": np.zeros(0), "cov": np.zeros(0)})
    assert ev.frames_without_loss(empty) == 1.0


def test_joint_errors_compared_in_chunks_equal_those_of_the_whole_recording(monkeypatch):
    import tracker.tracking.evaluate as evaluate
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.track import track

    rec = simulate_recording("tiny", 0, seed=0)
    res = track(rec, rec.truth.skeleton())
    whole = evaluate.truth_metrics(rec, rec.truth.skeleton(), res)
    monkeypatch.setattr(evaluate, "CHUNK_FRAMES", 7)  # many chunks, the last one short
    chunked = evaluate.truth_metrics(rec, rec.truth.skeleton(), res)
    assert chunked.keys() == whole.keys()
    for key, value in whole.items():
        assert chunked[key] == pytest.approx(value, rel=1e-12), key


def test_sides_right_tells_a_body_tracked_facing_backwards(human_recordings):
    # the true pose holds every sided marker on its own side; the same pose turned half a
    # turn about the vertical through the root holds them on the other side
    from types import SimpleNamespace

    from tracker.kernels.quaternion import quat_multiply
    from tracker.tracking.evaluate import sides_right

    rec = human_recordings[1]
    sk = rec.truth.skeleton()
    names = list(rec.truth.marker_names)
    truth = SimpleNamespace(root=rec.truth.root, quaternions=rec.truth.quaternions)
    turned_q = rec.truth.quaternions.copy()
    half_turn = np.array([0.0, 0.0, 0.0, 1.0])  # w, x, y, z: half a turn about z
    for t in range(len(turned_q)):
        quat_multiply(half_turn, turned_q[t, 0].copy(), turned_q[t, 0])
    turned = SimpleNamespace(root=rec.truth.root, quaternions=turned_q)
    assert any(n.startswith(("l_", "r_")) for n in names), names
    assert sides_right(rec, sk, truth) > 0.9
    assert sides_right(rec, sk, turned) < 0.3
