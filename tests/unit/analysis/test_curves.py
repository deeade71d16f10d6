"""analysis.curves: an incumbent curve read at any budget."""

import numpy as np

from analysis.curves import Curve


def curve(optimizer, seed, spent, loss, budget=1000.0, dataset="toy"):
    return Curve(
        dataset, optimizer, seed, np.asarray(spent, float), np.asarray(loss, float), budget
    )


# ----- Curve.at ----------------------------------------------------------------------------
def test_curve_holds_each_loss_until_the_next_change_and_is_nan_before_the_first():
    c = curve("a", 0, [10, 50], [4.0, 2.0])
    got = c.at([5, 10, 30, 49.9, 50, 999])
    assert np.isnan(got[0])
    assert got[1:].tolist() == [4.0, 4.0, 4.0, 2.0, 2.0]
    assert c.final == 2.0
