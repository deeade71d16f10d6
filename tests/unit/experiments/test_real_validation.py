"""experiments.real_validation's seed spread, on hand-made rows."""

from __future__ import annotations

import pytest

from experiments.real_validation import seed_spread


def test_seed_spread_gives_mean_min_and_max_per_file():
    rows = [
        {"file": "a", "seed": s, "purity": p, "labeled_share": 0.5, "frames_without_loss": f,
         "reinitializations": n, "no_lost_track": f == 1.0}
        for s, p, f, n in [(0, 0.9, 1.0, 0), (1, 1.0, 0.8, 4)]
    ]  # fmt: skip
    (item,) = seed_spread(rows)
    assert item["seeds"] == [0, 1]
    assert item["purity"] == pytest.approx((0.95, 0.9, 1.0))
    assert item["frames_without_loss"] == pytest.approx((0.9, 0.8, 1.0))
    assert item["reinitializations"] == (2.0, 0.0, 4.0) and item["no_lost_track"] == 1
