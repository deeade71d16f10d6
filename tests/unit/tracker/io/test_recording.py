"""tracker.io.recording: which points of a frame repeat another (also after pickling); the
head of a recording."""

import numpy as np

from tracker.io.recording import Recording


def test_repeated_points_marks_the_second_of_two_identical_rows_of_a_frame():
    a, b = [0.1, 0.2, 0.3], [0.5, 0.5, 0.5]
    rec = Recording.from_frames([[a, b, a], [b, a]], 100.0)
    assert rec.repeated_points.tolist() == [False, False, True, False, False]


def test_a_pickled_recording_s_repeated_points_are_read_only_as_the_original_s():
    # numba types a writeable array apart from a read-only one: a recording sent to a
    # worker must not make the frame loop compile a second time
    import pickle

    a, b = [0.1, 0.2, 0.3], [0.5, 0.5, 0.5]
    rec = Recording.from_frames([[a, b, a], [b, a]], 100.0)
    assert not rec.repeated_points.flags.writeable
    copy = pickle.loads(pickle.dumps(rec))
    assert not copy.repeated_points.flags.writeable
    assert copy.repeated_points.tolist() == rec.repeated_points.tolist()


def test_head_keeps_the_first_frames_with_their_ground_truth():
    from tracker.synthetic.simulate import simulate_recording

    rec = simulate_recording("tiny", 0, "small", 0)
    head = rec.head(50)
    assert head.n_frames == 50 and np.array_equal(head.points, rec.points[: rec.offsets[50]])
    assert np.array_equal(head.truth.labels, rec.truth.labels[: rec.offsets[50]])
    assert head.truth.root.shape[0] == 50 and head.truth.quaternions.shape[0] == 50
