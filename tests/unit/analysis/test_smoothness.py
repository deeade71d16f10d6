"""analysis.smoothness (Fig. 3/4: root speed and its difference to ground truth)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.smoothness import (
    fig3_caption,
    fig4_caption,
    plot_root_speed,
    root_speed,
    speed_differences,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _constant_velocity_root(n_t=50, rate=100.0, speed=0.5):
    t = np.arange(n_t) / rate
    return np.column_stack([speed * t, np.full(n_t, 0.2), np.full(n_t, 0.7)])


def test_root_speed_of_constant_velocity_is_that_speed_everywhere():
    speed = root_speed(_constant_velocity_root(speed=0.5, rate=100.0), 100.0)
    assert speed.shape == (50,)
    np.testing.assert_allclose(speed, 0.5, rtol=0, atol=1e-9)


def test_root_speed_is_nan_on_and_next_to_a_nan_gap():
    root = _constant_velocity_root()
    root[10] = np.nan  # a frame the tracker lost; a plain central difference skips it
    root[30:32] = np.nan
    speed = root_speed(root, 100.0)
    nan = np.isnan(speed)
    assert np.flatnonzero(nan).tolist() == [9, 10, 11, 29, 30, 31, 32]
    np.testing.assert_allclose(speed[~nan], 0.5, atol=1e-9)


def test_root_speed_is_nan_before_a_start_frame_and_at_it():
    root = _constant_velocity_root()
    root[:5] = np.nan  # the tracker's root before its start frame 5
    speed = root_speed(root, 100.0)
    assert np.all(np.isnan(speed[:6])) and np.all(np.isfinite(speed[6:]))


def test_speed_differences_equals_hand_computed_mean_and_std():
    speeds = [np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.5])]
    refs = [np.array([1.5, 2.0, 1.0]), np.array([0.0, 1.5])]
    diff = speed_differences(speeds, refs, [(0, 3), (0, 2)])
    pooled = np.array([0.5, 0.0, 2.0, 0.5, 1.0])
    assert diff.mean == pytest.approx(pooled.mean())  # 0.8
    assert diff.std == pytest.approx(np.sqrt(np.mean((pooled - 0.8) ** 2)))
    assert (diff.n_frames, diff.n_left_out) == (5, 0)
    mean, std = diff  # unpacks like the (mean, std) tuple
    assert (mean, std) == (diff.mean, diff.std)


def test_speed_differences_leaves_nan_frames_out_and_counts_them():
    speeds = [np.array([np.nan, 1.0, 2.0, 4.0])]
    refs = [np.array([0.0, 0.0, np.nan, 1.0])]
    diff = speed_differences(speeds, refs, [(0, 4)])
    assert diff.mean == pytest.approx(2.0)  # |1 - 0| and |4 - 1|
    assert diff.std == pytest.approx(1.0)
    assert (diff.n_frames, diff.n_left_out) == (2, 2)


def test_speed_differences_respects_the_frame_ranges():
    speeds = [np.array([100.0, 1.0, 1.0, 100.0]), np.array([7.0, 3.0])]
    refs = [np.zeros(4), np.zeros(2)]
    diff = speed_differences(speeds, refs, [(1, 3), (1, 2)])
    assert diff.n_frames == 3
    assert diff.mean == pytest.approx(5.0 / 3.0)


def test_speed_differences_refuses_a_range_outside_the_recording():
    with pytest.raises(ValueError, match="frame range"):
        speed_differences([np.zeros(3)], [np.zeros(3)], [(0, 4)])


def test_true_skeleton_tracks_a_root_speed_closer_to_the_truth_than_a_wrong_one(tracked):
    rec, _, res_true, _, res_wrong = tracked
    truth = root_speed(rec.truth.root, rec.rate)
    d_true = speed_differences(
        [root_speed(res_true.root, rec.rate)], [truth], [res_true.frame_range]
    )
    d_wrong = speed_differences(
        [root_speed(res_wrong.root, rec.rate)], [truth], [res_wrong.frame_range]
    )
    assert d_true.n_frames > 0.9 * (res_true.frame_range[1] - res_true.frame_range[0])
    assert d_true.mean < d_wrong.mean


def test_fig3_style_figure_writes_nonempty_png_and_pdf(tmp_path):
    t = np.arange(200) / 100.0
    truth = 0.4 + 0.1 * np.sin(t)
    series = {
        "ground truth": (t, truth),
        "optimized": (t, truth + 0.01),
        "first manual guess": (t, np.where(t < 0.3, np.nan, truth + 0.05)),
    }
    caption = fig3_caption((0.01, 0.0), (0.05, 0.0))
    paths = plot_root_speed(series, tmp_path / "fig3", "sheep_00", caption)
    assert [p.name for p in paths] == ["fig3.png", "fig3.pdf"]
    assert paths[0].read_bytes().startswith(PNG_SIGNATURE)
    assert all(p.stat().st_size > 1000 for p in paths)


def test_captions_give_both_differences_in_the_papers_form():
    c3 = fig3_caption((0.0177, 0.0325), (0.0252, 0.0641))
    assert "0.0252 +- 0.0641 m/s (first manual guess), 0.0177 +- 0.0325 m/s (optimized" in c3
    c4 = fig4_caption((0.0343, 0.0571), (0.0635, 0.0939))
    assert "0.0635 +- 0.0939 m/s (started at the first frame)" in c4
    assert "0.0343 +- 0.0571 m/s (optimized skeleton)" in c4
