"""benchmarks.analytic and the benchmark interface: known minima, the HPOBench result shape,
configuration validation, instances."""

import numpy as np
import pytest

from benchmarks import Branin, ConfigurationError, Hartmann6, ShiftedQuadratic


def test_branin_and_hartmann6_reach_their_known_minima():
    assert Branin().evaluate({"x1": np.pi, "x2": 2.275}).loss == pytest.approx(0.397887, abs=1e-5)
    x = [0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573]
    h = Hartmann6().evaluate({f"x{i}": v for i, v in enumerate(x)})
    assert h.loss == pytest.approx(-3.32237, abs=1e-4)


def test_evaluation_has_hpobench_shape():
    d = Branin().evaluate({"x1": 0.0, "x2": 0.0}).as_dict()
    assert set(d) == {"function_value", "cost", "info"} and d["cost"] == 1.0
    assert d["info"]["cpu_time"] >= 0.0


@pytest.mark.parametrize(
    "config, message",
    [
        ({"x1": 0.0}, "missing parameters \\['x2'\\]"),
        ({"x1": 0.0, "x2": 0.0, "x3": 1.0}, "unknown parameters \\['x3'\\]"),
        ({"x1": 11.0, "x2": 0.0}, "x1=11.0 outside \\[-5.0, 10.0\\]"),
        ({"x1": float("nan"), "x2": 0.0}, "x1=nan outside"),
    ],
)
def test_bad_configurations_are_clear_errors(config, message):
    with pytest.raises(ConfigurationError, match=message):
        Branin().evaluate(config)


def test_no_instance_means_the_mean_over_instances():
    q = ShiftedQuadratic(n_instances=4, dim=2, seed=1)
    cfg = {"x0": 0.1, "x1": -0.2}
    each = [q.evaluate(cfg, instance=i).loss for i in q.instances]
    both = q.evaluate(cfg)
    assert both.loss == pytest.approx(np.mean(each))
    assert both.cost == 4.0 and set(both.info["instances"]) == set(q.instances)


def test_unknown_instance_is_a_clear_error():
    with pytest.raises(ConfigurationError, match="unknown instance 'q9'"):
        ShiftedQuadratic(n_instances=2).evaluate({"x0": 0, "x1": 0, "x2": 0}, instance="q9")


def test_multi_fidelity_branin_is_branin_at_full_budget_and_nears_it_as_the_budget_grows():
    from benchmarks.analytic import Branin, MultiFidelityBranin

    mf, plain = MultiFidelityBranin(), Branin()
    rng = np.random.default_rng(0)
    points = [
        {"x1": float(rng.uniform(-5, 10)), "x2": float(rng.uniform(0, 15))} for _ in range(20)
    ]
    for p in points:
        assert mf.evaluate(p).loss == plain.evaluate(p).loss
        gaps = [abs(mf.evaluate(p, fidelity={"budget": z}).loss - plain.evaluate(p).loss)
                for z in (0.1, 0.5, 0.9)]  # fmt: skip
        assert gaps[0] >= gaps[1] >= gaps[2]
    assert mf.evaluate(points[0], fidelity={"budget": 0.25}).cost == 0.25


def test_a_fidelity_that_is_no_number_is_refused_by_name_not_by_a_type_error():
    from benchmarks.analytic import MultiFidelityBranin

    mf = MultiFidelityBranin()
    cfg = mf.configuration_space().get_default_configuration()
    with pytest.raises(ConfigurationError, match="fidelity budget='all' outside"):
        mf.evaluate(cfg, fidelity={"budget": "all"})
