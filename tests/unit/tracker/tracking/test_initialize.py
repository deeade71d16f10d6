"""tracker.tracking.initialize: the start fits (both headings, lower starts, the pose held)."""

import numpy as np


def test_start_fits_include_the_body_turned_half_way(human_recordings):
    # front and back are nearly alike to round cylinders: the tracker must get to try both
    from tracker.body.model import SkeletonArrays
    from tracker.tracking.initialize import _heading, fits
    from tracker.tracking.track import TrackerSettings

    rec = human_recordings[1]
    arr = SkeletonArrays.from_skeleton(rec.truth.skeleton())
    found = fits(arr, rec.frame(rec.truth.manual_start_frame or 0), TrackerSettings())
    headings = np.array([_heading(q[0]) for _, _, q in found])
    turn = np.abs((headings[1:] - headings[0] + np.pi) % (2 * np.pi) - np.pi)
    assert [c for c, _, _ in found] == sorted(c for c, _, _ in found)
    assert turn.max() > np.pi / 2


def test_a_start_fit_settled_too_high_is_found_again_lower(default_recording):
    # sheep recording 3's start: the fits from the headings sit 7.8 cm high with the hind
    # legs' points on the wrong side of their cylinders; 8 cm lower finds the true pose
    from tracker.body.model import SkeletonArrays
    from tracker.tracking.initialize import fits
    from tracker.tracking.track import TrackerSettings

    rec = default_recording("sheep", 3)
    t = rec.truth.manual_start_frame
    arr = SkeletonArrays.from_skeleton(rec.truth.skeleton())
    _, root, _ = fits(arr, rec.frame(t), TrackerSettings())[0]
    assert np.linalg.norm(root - rec.truth.root[t]) < 0.02


def test_a_restart_can_keep_the_pose_it_held(human_recordings, tracked_default):
    # the pose held so far competes with the fresh fits: given the true pose, the fit
    # starting from it is kept (it explains the cloud best) and stays near the truth
    from tracker.body.model import SkeletonArrays
    from tracker.tracking.initialize import fits
    from tracker.tracking.track import TrackerSettings

    rec = human_recordings[1]
    res = tracked_default("male", 0)  # rec tracked with its true skeleton
    t = rec.n_frames // 2
    held = (res.root[t].copy(), res.quaternions[t].copy())
    arr = SkeletonArrays.from_skeleton(rec.truth.skeleton())
    without = fits(arr, rec.frame(t), TrackerSettings())
    with_held = fits(arr, rec.frame(t), TrackerSettings(), guess=held)
    assert len(with_held) == len(without) + 1
    assert with_held[0][0] <= without[0][0]
    assert np.linalg.norm(with_held[0][1] - held[0]) < 0.05


def test_facings_are_the_best_fit_and_the_best_facing_the_other_way(human_recordings):
    # the tracker follows both for a moment; each comes with its markers attached
    from tracker.body.model import SkeletonArrays
    from tracker.tracking.initialize import _angle_between, _heading, facings, fits
    from tracker.tracking.track import TrackerSettings

    rec = human_recordings[1]
    arr = SkeletonArrays.from_skeleton(rec.truth.skeleton())
    cloud = rec.frame(rec.truth.manual_start_frame or 0)
    best = fits(arr, cloud, TrackerSettings())[0]
    (root, quats, seg, off), (_, turned, seg2, _) = facings(arr, cloud, TrackerSettings())
    assert np.array_equal(root, best[1]) and np.array_equal(quats, best[2])
    assert abs(_angle_between(_heading(turned[0]), _heading(quats[0]))) > np.pi / 2
    assert len(seg) == len(off) > 0.8 * len(cloud) and len(seg2) > 0
