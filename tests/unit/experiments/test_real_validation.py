"""experiments.real_validation's seed spread and the fit against the baseline, on hand-made
rows."""

from __future__ import annotations

import pytest

from experiments.real_validation import (
    fit_against_baseline,
    format_fit_against_baseline,
    format_spread,
    seed_spread,
)


def _row(seed, purity=0.97, labeled=0.9, restarts=0, template="t", loss=0.02):
    return {"file": "a", "seed": seed, "template": template, "purity": purity,
            "labeled_share": labeled, "frames_without_loss": 1.0, "reinitializations": restarts,
            "no_lost_track": True, "loss": loss, "identities": 40,
            "sides_right": 0.97}  # fmt: skip


def test_seed_spread_gives_mean_min_and_max_per_file():
    rows = [
        {"file": "a", "seed": s, "template": "t", "purity": p, "labeled_share": 0.5,
         "frames_without_loss": f, "reinitializations": n, "no_lost_track": f == 1.0,
         "loss": 0.02, "sides_right": 0.97}
        for s, p, f, n in [(0, 0.9, 1.0, 0), (1, 1.0, 0.8, 4)]
    ]  # fmt: skip
    (item,) = seed_spread(rows)
    assert item["seeds"] == [0, 1]
    assert item["purity"] == pytest.approx((0.95, 0.9, 1.0))
    assert item["frames_without_loss"] == pytest.approx((0.9, 0.8, 1.0))
    assert item["reinitializations"] == (2.0, 0.0, 4.0) and item["no_lost_track"] == 1


def test_sides_right_not_applicable_on_any_seed_shows_as_a_dash():
    # markers not named for a side (another lab's names) give NaN, not a made-up share
    rows = [{**_row(0), "sides_right": float("nan")}, {**_row(1), "sides_right": float("nan")}]
    (item,) = seed_spread(rows)
    assert all(v != v for v in item["sides_right"])  # NaN
    header, _, line = format_spread(seed_spread(rows)).splitlines()
    column = header.split(" | ").index("sides right, mean (min-max)")
    assert line.split(" | ")[column] == "-"


def test_seed_spread_keeps_a_file_tracked_with_two_skeletons_apart():
    rows = [_row(0, purity=0.9, template="fit"), _row(0, purity=1.0, template="tpl")]
    items = seed_spread(rows)
    assert [i["file"] for i in items] == ["a (fit)", "a (tpl)"]
    assert [i["purity"][0] for i in items] == pytest.approx([0.9, 1.0])


def test_a_fit_is_no_worse_only_when_purity_labeled_share_and_restarts_all_hold():
    rows = [
        _row(0, template="fit", loss=0.01), _row(0, template="tpl", loss=0.02),
        _row(1, template="fit", labeled=0.8), _row(1, template="tpl", labeled=0.9),
        _row(2, template="fit", restarts=1), _row(2, template="tpl", restarts=0),
    ]  # fmt: skip
    items = fit_against_baseline(rows)
    assert [i["no_worse"] for i in items] == [True, False, False]
    assert items[0]["loss"] == (0.01, 0.02) and items[0]["fit"] == "fit"
    table = format_fit_against_baseline(items)
    assert "| a | 0 | 0.0100 / 0.0200 |" in table and table.count("| no |") == 2
