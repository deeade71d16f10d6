"""analysis.figures: the report's items from findings."""

import numpy as np

from analysis.analyze import Findings
from analysis.curves import Curve
from analysis.figures import table1
from runner.runs import RunSet


def test_table1_takes_the_incumbent_at_the_budget_not_after_the_last_evaluation(tmp_path):
    # the run's last evaluation ended at 1,080 frames of a 1,000-frame budget and found a
    # better incumbent there: Fig. 2 ends at 1,000, so Table I must too
    curves = [Curve("s", "random", seed, np.array([100.0, 1080.0]), np.array([0.03, 0.02]),
                    1000.0) for seed in range(2)]  # fmt: skip
    f = Findings(tmp_path, {}, {"s": {"random": curves}}, {"s": {}})
    table1(f, tmp_path, {"s": RunSet("s", [], ("a", "b"))})
    assert f.numbers["table1"].rows[0].means["random"] == 0.03
