"""bench landscape's points around the truth and the figures computed from their losses."""

import numpy as np
import pytest

from experiments.landscape import (
    CUT_POINTS,
    N_CUTS,
    RADII,
    _summary,
    landscape_points,
    summarize,
)


def test_points_are_the_truth_then_each_radius_then_the_cuts():
    truth = np.ones(6)
    points = landscape_points(truth, truth, n_dirs=4, seed=0)
    assert points[0].kind == "truth" and np.array_equal(points[0].parameters, truth)
    assert len(points) == 1 + 4 * len(RADII) + N_CUTS * (CUT_POINTS - 1)
    for p in points:
        if p.kind == "ball":  # log-distance of rms r from the truth (nothing clipped here)
            assert np.sqrt(np.mean(np.log(p.parameters) ** 2)) == pytest.approx(p.radius)


def test_points_stay_inside_the_search_box():
    template = np.ones(6)
    for p in landscape_points(1.9 * template, template, n_dirs=10, seed=1):
        assert np.all(p.parameters >= 0.5 * template) and np.all(p.parameters <= 2.0 * template)


def test_the_same_seed_gives_the_same_points_and_another_seed_others():
    a = landscape_points(np.ones(4), np.ones(4), n_dirs=3, seed=2)
    b = landscape_points(np.ones(4), np.ones(4), n_dirs=3, seed=2)
    c = landscape_points(np.ones(4), np.ones(4), n_dirs=3, seed=3)
    assert all(np.array_equal(p.parameters, q.parameters) for p, q in zip(a, b, strict=True))
    assert not np.array_equal(a[1].parameters, c[1].parameters)


def test_a_loss_rising_with_the_distance_meets_every_bar():
    points = landscape_points(np.ones(6), np.ones(6), n_dirs=5, seed=0)
    joint = np.array([p.radius for p in points]) * 10.0
    out = _summary(points, 0.01 + joint, joint)
    assert all(v == 1.0 for v in out["worse_share"].values())
    assert out["spearman"] == pytest.approx(1.0) and out["cut_kendall_min"] == pytest.approx(1.0)


def test_a_loss_falling_away_from_the_truth_is_reported_as_such():
    points = landscape_points(np.ones(6), np.ones(6), n_dirs=5, seed=0)
    joint = np.array([p.radius for p in points]) * 10.0
    out = _summary(points, 1.0 - joint, joint)
    assert all(v == 0.0 for v in out["worse_share"].values())
    assert out["cut_kendall_min"] == pytest.approx(-1.0)
    assert out["best"]["radius"] == max(p.radius for p in points)


def test_the_figures_are_recomputed_for_another_alpha_from_the_stored_terms():
    points = landscape_points(np.ones(6), np.ones(6), n_dirs=5, seed=0)
    joint = np.array([p.radius for p in points]) * 10.0
    # two terms: the first rises away from the truth, the second falls
    terms = np.stack([0.01 + joint, 1.0 - joint], axis=1)[:, None, :]  # one recording
    terms = np.concatenate([terms, np.zeros((len(points), 1, 2))], axis=2)
    rising = summarize(points, ["r"], joint, terms, alpha=(1.0, 0.0, 0.0, 0.0))
    falling = summarize(points, ["r"], joint, terms, alpha=(0.0, 1.0, 0.0, 0.0))
    assert rising["cut_kendall_min"] == pytest.approx(1.0)
    assert falling["cut_kendall_min"] == pytest.approx(-1.0)
    assert rising["recordings"]["r"]["worse_share"] == rising["worse_share"]
