"""The compiled assignment (tracker.kernels.assign) against scipy's, which it replaces in
the frame loop: the same pairs, ties included, so tracking stays bit-identical."""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment as scipy_lsa

from tracker.kernels.assign import gated_pairs, linear_sum_assignment


def _matrices(kind, n=300, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        nr, nc = rng.integers(0, 10, 2)
        if kind == "random":
            yield rng.random((nr, nc))
        elif kind == "ties":
            yield rng.integers(0, 3, (nr, nc)).astype(float)
        else:  # gated: most entries beyond the gate, so exactly zero
            yield np.minimum(rng.random((nr, nc)) * 0.01 - 0.0025, 0.0)


@pytest.mark.parametrize("kind", ["random", "ties", "gated"])
def test_assignment_is_the_one_scipy_returns(kind):
    for cost in _matrices(kind):
        rows, cols = linear_sum_assignment(cost)
        want_rows, want_cols = scipy_lsa(cost)
        assert rows.tolist() == want_rows.tolist() and cols.tolist() == want_cols.tolist()


def test_gated_pairs_keep_only_pairs_within_the_gate():
    rng = np.random.default_rng(1)
    d2 = rng.random((12, 9)) * 0.01
    rows, cols = gated_pairs(d2, 0.05)
    assert len(rows) > 0 and np.all(d2[rows, cols] < 0.05**2)
    assert np.all(np.diff(rows) > 0) and len(set(cols.tolist())) == len(cols)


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
