"""tracker.tracking.track: labeling and robustness on the tiny recording, the loss terms."""

import numpy as np
import pytest

from tracker.io.recording import Recording
from tracker.synthetic.simulate import simulate_recording
from tracker.tracking.settings import TrackerSettings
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


def _add_points(rec, make):
    """Append points make(pts, labels) (true label -1) to every frame."""
    return _with_frames(
        rec, lambda t, p, lab: (np.concatenate([p, make(p, lab)]),
                                np.concatenate([lab, np.full(len(make(p, lab)), -1)]))
    )  # fmt: skip


def _copies(p, lab):
    """Exact copies of three markers, as HDM05's *0, *1, *2."""
    return p[np.flatnonzero(lab >= 0)[:3]]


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


def test_a_frames_fhat_counts_at_most_fhat_cap(tiny):
    free = track(tiny, tiny.truth.skeleton(), settings=TrackerSettings(fhat_cap=10.0))
    cap = float(np.median(free.terms["fhat"]))
    capped = track(tiny, tiny.truth.skeleton(), settings=TrackerSettings(fhat_cap=cap))
    assert capped.terms["fhat"].max() == cap
    np.testing.assert_array_equal(capped.terms["fhat"], np.minimum(free.terms["fhat"], cap))


def test_the_oracle_gives_every_marker_observation_its_true_marker(tiny):
    res = track(tiny, tiny.truth.skeleton(), oracle=True)
    labels = tiny.truth.labels
    marker = labels >= 0
    assert res.reinitializations == 0
    assert np.all(res.identities[~marker] == -1)  # ghosts stay unlabeled
    labeled = res.identities >= 0
    np.testing.assert_array_equal(res.identities[labeled], labels[labeled])
    assert labeled[marker].mean() > 0.99  # all but a marker's first sighting
    assert res.truth["labeling_accuracy"] > 0.99


def test_each_labeled_observation_names_its_markers_segment_and_the_oracle_the_true_one(tiny):
    res = track(tiny, tiny.truth.skeleton(), oracle=True)  # the oracle's markers are true ones
    labeled = res.identities >= 0
    np.testing.assert_array_equal(res.segments >= 0, labeled)  # -1 exactly where unlabeled
    true_segment = tiny.truth.marker_segment[tiny.truth.labels[labeled]]
    np.testing.assert_array_equal(res.segments[labeled], true_segment)


def test_a_repeated_point_names_no_segment(tiny):
    dup = _add_points(tiny, _copies)
    res = track(dup, dup.truth.skeleton())
    assert np.all(res.segments[dup.repeated_points] == -1)
    np.testing.assert_array_equal(res.segments >= 0, res.identities >= 0)


def test_a_saved_result_keeps_the_identities_and_their_segments(tiny, tmp_path):
    from tracker.tracking.track import save_result

    res = track(tiny, tiny.truth.skeleton())
    with np.load(save_result(res, tmp_path / "res.npz")) as saved:
        np.testing.assert_array_equal(saved["identities"], res.identities)
        np.testing.assert_array_equal(saved["segments"], res.segments)


def test_the_oracle_tracks_a_wrong_skeleton_with_the_true_association(tiny):
    wrong = tiny.truth.skeleton().template.skeleton(1.2 * tiny.truth.skeleton().parameters())
    res = track(tiny, wrong, oracle=True)
    labeled = res.identities >= 0
    np.testing.assert_array_equal(res.identities[labeled], tiny.truth.labels[labeled])
    assert res.loss > track(tiny, tiny.truth.skeleton(), oracle=True).loss


def test_the_oracle_needs_a_recording_with_ground_truth(tiny):
    bare = Recording.from_frames([tiny.frame(t) for t in range(5)], tiny.rate, name="bare")
    with pytest.raises(ValueError, match="bare: the oracle needs"):
        track(bare, tiny.truth.skeleton(), oracle=True)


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


def test_a_result_says_how_its_cpu_time_divides_between_start_fits_and_the_frame_loop(tiny):
    from tracker.kernels.clock import PHASES

    res = track(tiny, tiny.truth.skeleton())
    timing = res.timing
    assert timing["start_fits_s"] > 0 and timing["frame_loop_s"] > 0
    assert timing["start_fits_s"] + timing["frame_loop_s"] <= res.cpu_time
    assert list(timing["phase_ticks"]) == list(PHASES)
    assert all(n >= 0 for n in timing["phase_ticks"].values())


# ----- marker sets -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def lowerbody():
    """A lower-body recording (no arm or head markers) and the set it was simulated with."""
    from tracker.body.markerset import load_markerset

    rec = simulate_recording("male", 0, "small", seed=0, markerset="lowerbody")
    return rec, load_markerset("lowerbody", rec.truth.skeleton().template)


def test_a_lower_body_set_tracks_when_the_tracker_is_told_it(lowerbody):
    rec, mset = lowerbody
    res = track(rec, rec.truth.skeleton(), markerset=mset)
    assert res.truth["labeling_accuracy"] > 0.98 and res.truth["root_within_5cm"] > 0.99


def test_no_marker_is_put_on_a_segment_the_set_leaves_unmarked(lowerbody):
    from tracker.io.export import marker_segments

    rec, mset = lowerbody
    sk = rec.truth.skeleton()
    res = track(rec, sk, markerset=mset)
    counts = mset.counts(sk.template)
    first = rec.offsets[res.start_frame]
    ids = res.identities[first:]
    # every labeled observation lies on a marked segment's surface in the tracked pose
    on = {marker_segments(rec, res, sk)[int(i)] for i in np.unique(ids[ids >= 0])}
    assert all(counts[s] > 0 for s in on), [sk.template.segment_names[s] for s in on]


def test_cov_counts_only_the_segments_a_set_marks(lowerbody):
    rec, mset = lowerbody
    res = track(rec, rec.truth.skeleton(), markerset=mset, oracle=True)
    # nine of nineteen segments carry no marker: counted, COV would be about 9/19
    assert res.components["cov"] < 0.05


def test_frames_after_a_loss_in_the_facing_window_score_as_lost_frames():
    # of two starts, one lost after half the window and one tracked through it at a poor
    # frame score, the one that held on is kept
    from tracker.tracking.track import _window_score

    cfg = TrackerSettings()
    offsets = np.arange(0, 41, 4)  # 10 frames of 4 observations
    terms = np.zeros((10, len(TERMS)))
    lost_early = _window_score(terms, offsets, 0, 5, 10, cfg)
    lost_frame = 1.0 * cfg.fhat_cap + 0.14 * 4 * cfg.cy_cap**2 + 0.05 + 0.06
    assert lost_early == pytest.approx(lost_frame / 2)
    terms[:, 0] = 0.04  # f-hat of every frame 0.04: poor, but tracked
    held_on = _window_score(terms, offsets, 0, 10, 10, cfg)
    assert held_on == pytest.approx(0.04) and held_on < lost_early


def test_a_facing_window_longer_than_the_recording_tracks_it_to_the_end(tiny):
    res = track(tiny, tiny.truth.skeleton(), settings=TrackerSettings(facing_window=60.0))
    assert res.frames_tracked == tiny.n_frames and not np.isnan(res.root[-1]).any()
    assert res.truth["labeling_accuracy"] > 0.95


def test_a_start_given_up_early_in_the_facing_window_is_one_that_would_have_lost(tiny, monkeypatch):
    # giving a start up once its score so far exceeds the best one's must choose what
    # tracking every start through the window chooses, for fewer frames
    from tracker.tracking import track as tracking

    template = tiny.truth.skeleton().template
    rng = np.random.default_rng(0)  # a skeleton from the search box whose facings part early
    scale = [rng.uniform(0.5, 2.0, template.n_parameters) for _ in range(9)][-1]
    skeleton = template.skeleton(template.default_parameters() * scale)
    early = track(tiny, skeleton)
    better_start = tracking._better_start
    monkeypatch.setattr(tracking, "_better_start",
                        lambda *a: better_start(*a, step=len(tiny.offsets)))  # fmt: skip
    through = track(tiny, skeleton)
    assert early.timing["lookahead_frames"] < through.timing["lookahead_frames"]
    np.testing.assert_array_equal(early.identities, through.identities)
    assert early.loss == through.loss


def test_re_attachment_after_the_facing_window_puts_more_markers_on_their_true_bone():
    """On by default since version 9 (``reattach_share = 0.6``; 0 turns it off); on the
    sheep's study recording 1, tracked with the truth, it takes the labeled marker
    observations whose marker sits on their true bone from 0.80 to 0.90."""
    rec = simulate_recording("sheep", 1, "study", seed=0)

    def on_true_bone(share):
        res = track(rec, rec.truth.skeleton(), settings=TrackerSettings(reattach_share=share))
        first = rec.offsets[res.start_frame]
        ids, labels = res.identities[first:], rec.truth.labels[first:]
        on = (ids >= 0) & (labels >= 0)
        return np.mean(res.segments[first:][on] == rec.truth.marker_segment[labels[on]])

    assert on_true_bone(0.6) > on_true_bone(0.0) + 0.05
