"""The tracker: labeling, robustness, the loss terms and the command."""

import json

import numpy as np
import pytest

from bonebench.cli import main
from tracker.io.recording import Recording, save_recording
from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.track import TERMS, track


@pytest.fixture(scope="module")
def tiny():
    return simulate_recording("tiny", 0, seed=0)


def _with_frames(rec, edit):
    """A copy of ``rec`` whose frames (and truth labels) are rewritten by edit(t, pts, labels)."""
    frames, labels = [], []
    for t in range(rec.n_frames):
        pts, lab = edit(t, rec.frame(t).copy(), rec.frame_labels(t).copy())
        frames.append(pts)
        labels.append(lab)
    truth = rec.truth.__class__(
        **{**rec.truth.__dict__, "labels": np.concatenate(labels).astype(np.int64)}
    )
    return Recording.from_frames(frames, rec.rate, name=rec.name, meta=rec.meta, truth=truth)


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


def test_same_inputs_give_the_same_result_bit_for_bit(tiny):
    a = track(tiny, tiny.truth.skeleton())
    b = track(tiny, tiny.truth.skeleton())
    np.testing.assert_array_equal(a.root, b.root)
    np.testing.assert_array_equal(a.identities, b.identities)
    assert a.loss == b.loss


def test_eq4_is_alpha_dot_mean_terms_and_eq3_is_mean_fhat(tiny):
    eq4 = track(tiny, tiny.truth.skeleton(), objective="eq4")
    eq3 = track(tiny, tiny.truth.skeleton(), objective="eq3")
    means = [eq4.components[k] for k in TERMS]
    assert eq4.loss == pytest.approx(float(np.dot(eq4.alpha, means)))
    assert eq3.loss == pytest.approx(eq4.components["fhat"])


def test_frames_before_a_late_start_count_as_unlabeled_and_uncovered(tiny):
    res = track(tiny, tiny.truth.skeleton(), start_frame=100)
    assert res.frame_range == (0, tiny.n_frames)
    assert np.all(res.terms["uo"][:100] == 1.0) and np.all(res.terms["cov"][:100] == 1.0)
    assert np.all(np.isnan(res.root[:100])) and np.all(np.isfinite(res.root[100:]))
    early = track(tiny, tiny.truth.skeleton(), start_frame=0)
    assert res.loss > early.loss


@pytest.mark.parametrize(
    "bad, message",
    [(np.nan, "finite and positive"), (-0.1, "finite and positive")],
)
def test_invalid_skeleton_is_a_value_error_not_a_crash(tiny, bad, message):
    sk = tiny.truth.skeleton()
    sk.widths[0] = bad
    with pytest.raises(ValueError, match=message):
        track(tiny, sk)


def test_unknown_objective_and_start_frame_out_of_range_are_value_errors(tiny):
    with pytest.raises(ValueError, match="objective"):
        track(tiny, tiny.truth.skeleton(), objective="eq5")
    with pytest.raises(ValueError, match="start frame"):
        track(tiny, tiny.truth.skeleton(), start_frame=tiny.n_frames)


def test_frames_without_observations_are_tracked_through(tiny):
    gap = _with_frames(tiny, lambda t, p, lab: (p[:0], lab[:0]) if 100 <= t < 130 else (p, lab))
    res = track(gap, gap.truth.skeleton())
    assert np.all(np.isfinite(res.root))
    assert res.truth["labeling_accuracy"] > 0.95
    assert np.all(res.terms["uo"][100:130] == 0.0)  # nothing observed, nothing unlabeled


def _add_points(rec, make):
    """Append points make(pts, labels) (true label -1) to every frame."""
    return _with_frames(
        rec, lambda t, p, lab: (np.concatenate([p, make(p, lab)]),
                                np.concatenate([lab, np.full(len(make(p, lab)), -1)]))
    )  # fmt: skip


def _copies(p, lab):
    """Exact copies of three markers, as HDM05's *0, *1, *2."""
    return p[np.flatnonzero(lab >= 0)[:3]]


def test_repeated_points_marks_the_second_of_two_identical_rows_of_a_frame():
    a, b = [0.1, 0.2, 0.3], [0.5, 0.5, 0.5]
    rec = Recording.from_frames([[a, b, a], [b, a]], 100.0)
    assert rec.repeated_points.tolist() == [False, False, True, False, False]


def test_an_exact_copy_of_a_marker_never_becomes_a_second_marker(tiny):
    dup = _add_points(tiny, _copies)
    res = track(dup, dup.truth.skeleton())
    assert np.all(res.identities[dup.repeated_points] == -1)
    assert dup.repeated_points.sum() == 3 * dup.n_frames


def test_duplicated_points_are_tracked_through_and_raise_uo(tiny):
    dup = _add_points(tiny, _copies)
    res = track(dup, dup.truth.skeleton())
    clean = track(tiny, tiny.truth.skeleton())
    assert res.truth["root_within_5cm"] > 0.95
    assert res.components["uo"] > clean.components["uo"] + 0.1


def test_a_reflection_next_to_a_marker_does_not_steal_its_identity(tiny):
    from tracker.tracking.evaluate import labeling_accuracy

    def reflection(p, lab):
        real = np.flatnonzero(lab == 0)
        return p[real] + np.array([0.03, 0.0, 0.0])

    rec = _add_points(tiny, reflection)
    res = track(rec, rec.truth.skeleton())
    real = rec.truth.labels >= 0
    assert labeling_accuracy(rec.truth.labels[real], res.identities[real]) > 0.95


def test_body_leaving_the_volume_and_coming_back_is_found_again(tiny):
    def away(t, p, lab):
        if 120 <= t < 180:
            return p[:0], lab[:0]
        return p, lab

    rec = _with_frames(tiny, away)
    res = track(rec, rec.truth.skeleton())
    assert res.reinitializations == len(res.restart_frames) >= 1
    assert 180 <= res.restart_frames[0] < 200  # where the body came back
    after = slice(rec.offsets[200], rec.offsets[-1])
    assert np.mean(res.identities[after] >= 0) > 0.8
    assert np.all(np.isfinite(res.root))


def test_track_command_prints_one_json_object(tmp_path, tiny, capsys):
    path = save_recording(tiny, tmp_path / "tiny.npz")
    code = main(["track", "--template", "tiny", "--ground-truth", "--recording", str(path),
                 "--json", "--save", str(tmp_path / "res.npz")])  # fmt: skip
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["frames_tracked"] == tiny.n_frames and out["loss"] > 0
    assert (tmp_path / "res.npz").exists()


def test_track_command_with_wrong_parameter_names_names_them(tmp_path, tiny, capsys):
    path = save_recording(tiny, tmp_path / "tiny.npz")
    params = tmp_path / "p.json"
    params.write_text(json.dumps({"length_leg": 0.5}))
    code = main(["track", "--template", "tiny", "--params", str(params), "--recording", str(path)])
    assert code == 2
    assert "length_leg" in capsys.readouterr().err


def test_a_lost_marker_does_not_displace_a_pair_within_the_gate():
    # marker 0 is lost (its point is gone) and predicted 12 cm from marker 1's point; the
    # plain Hungarian method must pair both markers and pairs 0 with that point, 1 with a
    # point 6 cm off: both beyond the 5 cm gate, so nothing is labeled
    from tracker.kernels.assign import gated_pairs

    pred = np.array([[0.12, 0.0, 0.0], [0.0, 0.0, 0.0]])
    obs = np.array([[0.0, 0.0, 0.0], [-0.06, 0.0, 0.0], [3.0, 0.0, 0.0]])
    d2 = np.minimum(((obs[:, None] - pred[None]) ** 2).sum(axis=2), 1.0)
    rows, cols = gated_pairs(d2, 0.05)
    assert rows.tolist() == [0] and cols.tolist() == [1]


def _hock_marker(moves_with_metatarsus, metatarsus_seen=True, frames=300):
    """A marker put on the tibia just below the hock while the hock flexes back and forth;
    returns the frame it moves to the metatarsus, or None. With ``metatarsus_seen`` False
    no marker holds the metatarsus: the tracker keeps it in its start pose while the true
    one flexes."""
    from tracker.body.model import KernelSkeleton
    from tracker.kernels.kinematics import to_local
    from tracker.kernels.markers import moves_with_neighbour
    from tracker.kernels.quaternion import quat_to_matrix
    from tracker.tracking.records import new_markers
    from tracker.tracking.settings import TrackerSettings, kernel_settings

    parent, body = np.array([-1, 0]), np.array([0, 1])
    widths = np.array([0.05, 0.025])
    bones = np.array([[0.0, 0.0, -0.25], [0.0, 0.0, -0.15]])
    seen = np.array([1, 1 if metatarsus_seen else 0])
    hock = np.array([0.0, 0.0, 0.25])
    start, end = np.array([[0.0, 0.0, 0.5], hock]), np.zeros((2, 3))
    rot = np.stack([np.eye(3), np.eye(3)])
    true_metatarsus = np.eye(3)
    on_metatarsus = np.array([0.027, 0.0, -0.043])
    sk = KernelSkeleton(parent, body, bones, widths, *(np.zeros(1) for _ in range(5)))
    cfg = kernel_settings(TrackerSettings(), 100.0)
    mk, local = None, np.empty(3)
    for t in range(frames):
        half = 0.25 * np.sin(2 * np.pi * t / 100)  # +-29 degrees of flexion at 1 Hz
        quat_to_matrix(np.array([np.cos(half), 0.0, np.sin(half), 0.0]), true_metatarsus)
        if metatarsus_seen:
            rot[1] = true_metatarsus
        end[0], end[1] = hock, hock + rot[1] @ np.array([0.0, 0.0, -0.15])
        z = hock + (true_metatarsus if moves_with_metatarsus else rot[0]) @ on_metatarsus
        to_local(z, start[0], rot[0], local)
        if mk is None:
            mk = new_markers(1)
            mk.off[0] = local
        if moves_with_neighbour(0, z, local, 0, sk, mk, seen, start, end, rot, cfg):
            assert mk.nb[0] == 1
            return t
        mk.off[0] += 0.05 * (local - mk.off[0])
    return None


def test_a_marker_moving_with_the_bone_across_the_joint_moves_to_it():
    # near the hock both cylinders fit the point alike; only the metatarsus keeps it still
    assert _hock_marker(moves_with_metatarsus=True) is not None


def test_a_marker_still_in_its_own_bones_frame_stays():
    assert _hock_marker(moves_with_metatarsus=False) is None


def test_a_marker_keeping_its_distance_to_the_joint_moves_to_the_unseen_bone_there():
    # no marker holds the metatarsus, so its frame tells nothing; the marker's distance to
    # the hock stays put while it turns in the tibia's frame
    assert _hock_marker(moves_with_metatarsus=True, metatarsus_seen=False) is not None


def test_a_marker_still_in_its_own_bones_frame_stays_though_the_bone_beyond_is_unseen():
    assert _hock_marker(moves_with_metatarsus=False, metatarsus_seen=False) is None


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


def test_a_restart_can_keep_the_pose_it_held(human_recordings):
    # the pose held so far competes with the fresh fits: given the true pose, the fit
    # starting from it is kept (it explains the cloud best) and stays near the truth
    from tracker.body.model import SkeletonArrays
    from tracker.tracking.initialize import fits
    from tracker.tracking.track import TrackerSettings

    rec = human_recordings[1]
    res = track(rec, rec.truth.skeleton())
    t = rec.n_frames // 2
    held = (res.root[t].copy(), res.quaternions[t].copy())
    arr = SkeletonArrays.from_skeleton(rec.truth.skeleton())
    without = fits(arr, rec.frame(t), TrackerSettings())
    with_held = fits(arr, rec.frame(t), TrackerSettings(), guess=held)
    assert len(with_held) == len(without) + 1
    assert with_held[0][0] <= without[0][0]
    assert np.linalg.norm(with_held[0][1] - held[0]) < 0.05
