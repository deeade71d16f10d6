"""experiments.fidelity: the ranking of cheaper evaluations against the full one."""

import numpy as np


def test_fidelity_ranking_reports_each_level_with_its_cost_share():
    from experiments.fidelity import FRAME_SHARES, fidelity_ranking

    out = fidelity_ranking(bodies=("tiny",), profile="small", n_skeletons=8)
    for share in FRAME_SHARES:
        assert -1.0 <= out[f"tiny.frames_{share}.spearman"] <= 1.0
        assert out[f"tiny.frames_{share}.cost_share"] == share
    assert out["tiny.instances_1.cost_share"] == 0.5
    # half the frames of random skeletons keep their order nearly
    assert out["tiny.frames_0.5.spearman"] > 0.5 and np.isfinite(out["tiny.instances_1.spearman"])
