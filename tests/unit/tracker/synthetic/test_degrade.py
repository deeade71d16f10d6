"""tracker.synthetic.degrade (occlusion bursts, added ghosts) on small hand-made recordings."""

from __future__ import annotations

import numpy as np
import pytest

from bonebench.errors import RecordingError
from tracker.io.recording import GroundTruth, Recording, load_recording, save_recording
from tracker.synthetic.degrade import ADDED_GHOST, degrade

RATE = 100.0
N_MARKERS = 12


def _recording(n_t=400, empty=(), seed=1) -> Recording:
    """Markers on a random walk; each frame also has an exact copy of marker 0 and one
    file ghost (both -1), except the frames in ``empty``, which have no points."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(N_MARKERS, 3)) * 0.3 + np.cumsum(
        rng.normal(size=(n_t, 1, 3)) * 0.002, axis=0
    )
    frames, labels = [], []
    for t in range(n_t):
        if t in empty:
            frames.append(np.zeros((0, 3)))
            continue
        pts = np.vstack([pos[t], pos[t, :1], rng.normal(size=(1, 3))])
        lab = np.r_[np.arange(N_MARKERS), -1, -1]
        order = rng.permutation(len(pts))
        frames.append(pts[order])
        labels.append(lab[order])
    names = tuple(f"m{i}" for i in range(N_MARKERS))
    truth = GroundTruth(labels=np.concatenate(labels), marker_names=names)
    return Recording.from_frames(frames, RATE, name="hand", truth=truth)


def _by_frame_label(rec: Recording) -> dict:
    """(frame, label) -> point, for true markers."""
    out = {}
    for t in range(rec.n_frames):
        for p, lab in zip(rec.frame(t), rec.frame_labels(t), strict=True):
            if lab >= 0:
                out[t, int(lab)] = p
    return out


@pytest.fixture(scope="module")
def clean():
    return _recording()


@pytest.fixture(scope="module")
def degraded(clean):
    return degrade(clean, occlusion_share=0.10, ghosts_per_frame=2, seed=3)


def test_occlusion_share_is_the_target(clean, degraded):
    before = np.sum(clean.truth.labels >= 0)
    after = np.sum(degraded.truth.labels >= 0)
    assert 1 - after / before == pytest.approx(0.10, abs=0.002)
    assert degraded.meta["degrade"]["occlusion_share_measured"] == pytest.approx(0.10, abs=0.002)


def test_bursts_are_contiguous_runs_of_realistic_length(clean, degraded):
    before, after = _by_frame_label(clean), _by_frame_label(degraded)
    lo, hi = int(0.1 * RATE), int(1.0 * RATE)
    short, runs = 0, []
    for m in range(N_MARKERS):
        hidden = np.array([(t, m) in before and (t, m) not in after for t in range(clean.n_frames)])
        edges = np.diff(np.r_[0, hidden.astype(int), 0])
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lengths = ends - starts
        runs += list(lengths)
        # a run can be longer than one burst (two bursts touching) or cut by the last frame;
        # only the last burst placed is cut short on purpose
        short += int(np.sum((lengths < lo) & (ends < clean.n_frames)))
    assert 0 < len(runs) <= degraded.meta["degrade"]["bursts"]
    assert short <= 1
    assert lo <= np.median(runs) <= hi


def test_exactly_the_ghosts_asked_for_per_frame(degraded):
    for t in range(degraded.n_frames):
        assert np.sum(degraded.frame_labels(t) == ADDED_GHOST) == 2
    kinds = degraded.meta["degrade"]["ghost_frames"]
    assert sum(kinds.values()) == 2 * degraded.n_frames
    assert all(v > 0 for v in kinds.values())


def test_added_ghosts_are_near_the_body(degraded):
    for t in range(0, degraded.n_frames, 7):
        pts, lab = degraded.frame(t), degraded.frame_labels(t)
        cloud = pts[lab != ADDED_GHOST]  # the speck box and static centre are the cloud's
        lo, hi = cloud.min(axis=0) - 0.6, cloud.max(axis=0) + 0.6
        ghosts = pts[lab == ADDED_GHOST]
        assert np.all((ghosts > lo) & (ghosts < hi))


def test_surviving_markers_are_bit_identical(clean, degraded):
    before, after = _by_frame_label(clean), _by_frame_label(degraded)
    assert set(after) <= set(before)
    for key, p in after.items():
        assert np.array_equal(p, before[key])


def test_file_ghosts_keep_minus_one_and_copies_hide_with_their_marker(clean, degraded):
    after = _by_frame_label(degraded)
    for t in range(degraded.n_frames):
        pts, lab = degraded.frame(t), degraded.frame_labels(t)
        file_ghosts = pts[lab == -1]
        copy_seen = any(np.array_equal(g, clean.frame(t)[clean.frame_labels(t) == 0][0])
                        for g in file_ghosts)  # fmt: skip
        assert copy_seen == ((t, 0) in after)
        assert len(file_ghosts) == 1 + copy_seen  # the non-copy ghost is never hidden


def test_deterministic_for_a_seed(clean, degraded):
    again = degrade(clean, occlusion_share=0.10, ghosts_per_frame=2, seed=3)
    other = degrade(clean, occlusion_share=0.10, ghosts_per_frame=2, seed=4)
    assert np.array_equal(again.points, degraded.points)
    assert np.array_equal(again.offsets, degraded.offsets)
    assert np.array_equal(again.truth.labels, degraded.truth.labels)
    assert again.meta == degraded.meta
    assert not np.array_equal(other.truth.labels, degraded.truth.labels)


def test_frames_are_shuffled_again(degraded):
    orders = {tuple(degraded.frame_labels(t)[:4]) for t in range(50)}
    assert len(orders) > 40
    ghost_first = [degraded.frame_labels(t)[0] == ADDED_GHOST for t in range(degraded.n_frames)]
    assert 0 < np.mean(ghost_first) < 0.5  # added ghosts are not left at the end


def test_an_empty_frame_survives_and_saves(tmp_path):
    rec = _recording(n_t=200, empty=(0, 5, 6))
    out = degrade(rec, seed=0)
    assert out.n_frames == rec.n_frames
    for t in (0, 5, 6):
        assert list(out.frame_labels(t)) == [ADDED_GHOST, ADDED_GHOST]
    back = load_recording(save_recording(out, tmp_path / "d.npz"))
    assert np.array_equal(back.points, out.points)
    assert np.array_equal(back.truth.labels, out.truth.labels)
    assert back.meta["degrade"] == out.meta["degrade"]


def test_nothing_asked_changes_only_the_order(clean):
    out = degrade(clean, occlusion_share=0.0, ghosts_per_frame=0, seed=0)
    assert np.array_equal(out.offsets, clean.offsets)
    for t in range(0, clean.n_frames, 11):
        a = np.lexsort((clean.frame_labels(t), *clean.frame(t).T))
        b = np.lexsort((out.frame_labels(t), *out.frame(t).T))
        assert np.array_equal(clean.frame(t)[a], out.frame(t)[b])
        assert np.array_equal(clean.frame_labels(t)[a], out.frame_labels(t)[b])


def test_needs_ground_truth_and_sane_settings(clean):
    bare = Recording(clean.points, clean.offsets, clean.rate, name="bare")
    with pytest.raises(RecordingError, match="bare"):
        degrade(bare)
    with pytest.raises(ValueError):
        degrade(clean, occlusion_share=1.0)


def test_lingering_ghosts_stay_near_the_body_all_take_and_drift_slowly():
    from tracker.synthetic.degrade import LINGERING_GHOST

    out = degrade(_recording(n_t=1000), 0.1, 2, seed=3, lingering=2)
    seen, gaps, steps, last = 0, [], [], None
    for t in range(out.n_frames):
        lab, pts = out.frame_labels(t), out.frame(t)
        body = pts[lab >= -1].mean(axis=0)  # the kept cloud, its file ghosts too
        rel = pts[lab == LINGERING_GHOST] - body
        seen += len(rel)
        gaps.extend(np.linalg.norm(rel, axis=1))
        if last is not None and len(rel) == 2 and len(last) == 2:
            steps.extend(np.min(np.linalg.norm(rel[:, None] - last[None], axis=2), axis=1))
        last = rel
    assert 0.9 * 2000 <= seen <= 2000
    assert 0.15 - 1e-9 <= np.min(gaps) and np.max(gaps) <= 0.5 + 1e-9
    assert np.median(steps) < 0.002  # m per frame at 100 Hz, against the body: a slow drift
    assert out.meta["degrade"]["lingering_frames"] == seen
