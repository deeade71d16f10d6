"""Synthetic recordings: determinism, realism of the artifacts, and the hidden ground truth."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracker.body.kinematics import forward_kinematics
from tracker.io.recording import load_recording, save_recording
from tracker.kernels.geometry import point_segment_distance
from tracker.synthetic.datasets import ARTIFACTS, DATASETS, PROFILES
from tracker.synthetic.simulate import simulate_dataset, simulate_recording


def _marker_tracks(rec):
    """(T, M, 3) observed positions by true label, NaN where unobserved."""
    m = len(rec.truth.marker_names)
    tracks = np.full((rec.n_frames, m, 3), np.nan)
    frame = np.repeat(np.arange(rec.n_frames), rec.counts())
    ok = rec.truth.labels >= 0
    tracks[frame[ok], rec.truth.labels[ok]] = rec.points[ok]
    return tracks


def _largest_body_step_deg(rec) -> float:
    """Largest rotation of any body between two consecutive true poses, in degrees."""
    q = rec.truth.quaternions
    dot = np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=2)), 0.0, 1.0)
    return float(np.degrees(2 * np.arccos(dot)).max())


def test_same_seed_gives_the_same_recording_bit_for_bit():
    a = simulate_recording("tiny", 1, seed=7)
    b = simulate_recording("tiny", 1, seed=7)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.offsets, b.offsets)
    np.testing.assert_array_equal(a.truth.labels, b.truth.labels)
    np.testing.assert_array_equal(a.truth.quaternions, b.truth.quaternions)
    assert a.meta == b.meta


def test_other_seed_or_index_gives_another_recording():
    a = simulate_recording("tiny", 0, seed=7)
    assert not np.array_equal(a.truth.root, simulate_recording("tiny", 0, seed=8).truth.root)
    assert not np.array_equal(a.truth.root, simulate_recording("tiny", 1, seed=7).truth.root)


def test_full_profile_matches_the_papers_datasets():
    full = PROFILES["full"]
    assert (full.recordings["sheep"], full.recordings["female"], full.recordings["male"]) == (
        9,
        9,
        8,
    )
    assert full.duration >= 60.0
    assert all(DATASETS[d].rate == 100.0 for d in ("sheep", "female", "male"))
    assert DATASETS["sheep"].volume == (8.0, 3.0)


def test_frames_are_unordered_sets_of_variable_size(sheep_recording):
    counts = sheep_recording.counts()
    assert counts.min() < counts.max()
    sorted_frames = sum(
        np.all(np.diff(sheep_recording.frame_labels(t)) >= 0) for t in range(0, 2000, 50)
    )
    assert sorted_frames <= 2  # shuffled: the order of points says nothing


def test_observations_sit_on_their_bones_cylinder(sheep_recording):
    rec = sheep_recording
    sk = rec.truth.skeleton()
    bones = forward_kinematics(sk, rec.truth.root, rec.truth.quaternions)
    frame = np.repeat(np.arange(rec.n_frames), rec.counts())
    ok = np.flatnonzero(rec.truth.labels >= 0)[::7]
    seg = rec.truth.marker_segment[rec.truth.labels[ok]]
    dist = np.array(
        [
            point_segment_distance(rec.points[i], bones.start[frame[i], s], bones.end[frame[i], s])
            for i, s in zip(ok, seg, strict=True)
        ]
    )
    off_skin = np.abs(dist - sk.widths[seg])
    assert np.quantile(off_skin, 0.99) < 0.01  # noise and skin sliding only


def test_with_artifacts_off_every_marker_is_seen_exactly_on_the_skin():
    clean = ARTIFACTS.without("noise", "soft_tissue", "drift", "occlusion", "dropouts", "ghosts")
    rec = simulate_recording("tiny", 0, seed=3, artifacts=clean)
    m = len(rec.truth.marker_names)
    assert np.all(rec.counts() == m)
    assert np.all(rec.truth.labels >= 0)
    sk = rec.truth.skeleton()
    bones = forward_kinematics(sk, rec.truth.root, rec.truth.quaternions)
    t = 100
    for p, lab in zip(rec.frame(t), rec.frame_labels(t), strict=True):
        s = rec.truth.marker_segment[lab]
        d = point_segment_distance(p, bones.start[t, s], bones.end[t, s])
        assert d == pytest.approx(sk.widths[s], abs=1e-9)


@pytest.mark.parametrize("which", [0, 1, 2])
def test_soft_tissue_spread_is_in_the_range_of_real_data(which, sheep_recording, human_recordings):
    """Same-segment marker distances vary by 1 to 20 mm (std over time), as on CMU data."""
    rec = [sheep_recording, *human_recordings][which]
    tracks = _marker_tracks(rec)
    seg = rec.truth.marker_segment
    spreads = []
    for s in np.unique(seg):
        ms = np.flatnonzero(seg == s)
        for i in range(len(ms)):
            for j in range(i + 1, len(ms)):
                d = np.linalg.norm(tracks[:, ms[i]] - tracks[:, ms[j]], axis=1)
                d = d[np.isfinite(d)]
                if len(d) >= 200:
                    spreads.append(1000 * d.std())
    assert len(spreads) >= 20
    assert 1.0 <= min(spreads) and max(spreads) <= 20.0


def test_occlusion_is_much_heavier_in_the_barn_corner(sheep_recording):
    rec = sheep_recording
    lx, ly = DATASETS["sheep"].volume
    xy = rec.truth.root[:, :2]
    corners = np.array([[0, 0], [lx, 0], [0, ly], [lx, ly]])
    near_corner = np.min(np.linalg.norm(xy[:, None] - corners[None], axis=2), axis=1) < 0.9
    middle = np.linalg.norm(xy - [lx / 2, ly / 2], axis=1) < 1.2
    assert near_corner.sum() > 100 and middle.sum() > 100
    seen = np.isfinite(_marker_tracks(rec)[:, :, 0]).mean(axis=1)
    assert seen[near_corner].mean() < 0.75 * seen[middle].mean()


def test_sheep_starts_in_a_corner_so_the_manual_start_is_later(sheep_recording):
    rec = sheep_recording
    manual = rec.truth.manual_start_frame
    assert manual > 100
    seen = np.isfinite(_marker_tracks(rec)[:, :, 0]).mean(axis=1)
    assert seen[manual : manual + 50].mean() > seen[:100].mean() + 0.1


def test_ghosts_are_present_and_unlabeled(sheep_recording):
    ghosts = (sheep_recording.truth.labels < 0).sum() / sheep_recording.n_frames
    assert 0.2 < ghosts < 1.5


@pytest.mark.parametrize("index", [0, 3])
def test_the_sheep_never_jumps_between_frames(default_recording, index):
    # Version 3's sheep bent its trunk 20 degrees in one frame when a turn began (head
    # markers moved 34 cm in 10 ms); people are at most about 5 degrees per frame.
    assert _largest_body_step_deg(default_recording("sheep", index)) < 8.0


def test_true_poses_respect_the_joint_limits(human_recordings):
    rec = human_recordings[1]
    tpl = rec.truth.skeleton().template
    for s, seg in enumerate(tpl.segments):
        if seg.parent is None:
            continue
        q = rec.truth.quaternions[:, tpl.body_of_segment[s]]
        rv = Rotation.from_quat(q, scalar_first=True).as_rotvec()
        assert np.all(rv >= seg.limits[:, 0] - 1e-9) and np.all(rv <= seg.limits[:, 1] + 1e-9)


def test_recording_round_trips_through_npz_field_by_field(tmp_path, sheep_recording):
    rec = sheep_recording
    back = load_recording(save_recording(rec, tmp_path / "r.npz"))
    np.testing.assert_array_equal(back.points, rec.points)
    np.testing.assert_array_equal(back.offsets, rec.offsets)
    assert back.rate == rec.rate and back.name == rec.name and back.meta == rec.meta
    for field in ("labels", "lengths", "widths", "root", "quaternions", "marker_segment"):
        np.testing.assert_array_equal(getattr(back.truth, field), getattr(rec.truth, field))
    assert back.truth.marker_names == rec.truth.marker_names
    assert back.truth.template == rec.truth.template
    assert back.truth.manual_start_frame == rec.truth.manual_start_frame


def test_simulate_dataset_resumes_instead_of_redoing(tmp_path):
    paths = simulate_dataset("tiny", tmp_path, profile="small", seed=1)
    stamps = [p.stat().st_mtime_ns for p in paths]
    again = simulate_dataset("tiny", tmp_path, profile="small", seed=1)
    assert [p.stat().st_mtime_ns for p in again] == stamps
    simulate_dataset("tiny", tmp_path, profile="small", seed=2)
    assert [p.stat().st_mtime_ns for p in paths] != stamps
