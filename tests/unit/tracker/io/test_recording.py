"""tracker.io.recording: which points of a frame repeat another."""

from tracker.io.recording import Recording


def test_repeated_points_marks_the_second_of_two_identical_rows_of_a_frame():
    a, b = [0.1, 0.2, 0.3], [0.5, 0.5, 0.5]
    rec = Recording.from_frames([[a, b, a], [b, a]], 100.0)
    assert rec.repeated_points.tolist() == [False, False, True, False, False]
