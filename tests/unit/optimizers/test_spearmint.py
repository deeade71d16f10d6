"""The Spearmint-like optimizer plugin (optimizers.spearmint): it optimizes, reproduces its
seed and respects integer and log spaces."""

import math

import numpy as np
import pytest
from ConfigSpace import Categorical, ConfigurationSpace, Float, Integer

from benchmarks import Branin
from optimizers import OptimizerError, available, get_optimizer
from optimizers.loop import optimize
from optimizers.spearmint import Spearmint

FAST = {"grid_size": 2000, "n_local": 50, "n_refine": 5}  # small search for quick tests


def _forrester(x):
    return (6 * x - 2) ** 2 * math.sin(12 * x - 4)  # minimum -6.0207 at x = 0.75725


def _best_of(name, f, n_evaluations, **options):
    space = ConfigurationSpace(space=[Float("x", (0.0, 1.0))])
    opt = get_optimizer(name)(space, seed=0, **FAST, **options)
    best = (math.inf, None)
    for _ in range(n_evaluations):
        trial = opt.ask()
        loss = f(trial.config["x"])
        opt.tell(trial, loss)
        best = min(best, (loss, trial.config["x"]))
    return best


def _trace(seed):
    bench = Branin()
    opt = get_optimizer("spearmint")(bench.configuration_space(), seed=seed, n_initial=5, **FAST)
    return [s.config for s in optimize(bench, opt, 12)]


def _mixed_space():
    return ConfigurationSpace(
        space=[
            Integer("layers", (1, 6)),
            Integer("width", (8, 512), log=True),
            Float("lr", (1e-5, 1e-1), log=True),
            Float("x", (-2.0, 3.0)),
        ]
    )


# ----- the plugin ------------------------------------------------------------------------------
def test_spearmint_and_spearmint_ucb_are_registered():
    assert {"spearmint", "spearmint-ucb"} <= set(available())


@pytest.mark.parametrize("name", ["spearmint", "spearmint-ucb"])
def test_finds_the_minimum_of_a_quadratic_in_15_evaluations(name):
    loss, x = _best_of(name, lambda x: (x - 0.3) ** 2, 15, n_initial=5)
    assert abs(x - 0.3) < 2e-3


@pytest.mark.parametrize("name", ["spearmint", "spearmint-ucb"])
def test_finds_the_global_minimum_of_the_forrester_function_in_15_evaluations(name):
    """Ten design points, then five model-based ones (the local minimum is at x = 0.14)."""
    loss, x = _best_of(name, _forrester, 15)
    assert abs(x - 0.75725) < 0.015
    assert loss < -5.9


def test_same_seed_gives_the_same_trial_sequence():
    assert _trace(7) == _trace(7)


def test_different_seeds_give_different_trial_sequences():
    a, b = _trace(7), _trace(8)
    assert a[0] != b[0] and a[-1] != b[-1]


def test_the_initial_design_goes_on_until_two_losses_are_known():
    space = ConfigurationSpace(space=[Float("x", (0.0, 1.0)), Float("y", (0.0, 1.0))])
    opt = Spearmint(space, seed=0, n_initial=1, **FAST)
    opt.tell(opt.ask(), 1.0)
    opt.tell(opt.ask(), 2.0)
    assert opt.last_fit == {}  # both from the Sobol design, no GP fitted yet


def test_integer_and_log_float_hyperparameters_come_back_in_range_with_their_types():
    space = _mixed_space()
    opt = Spearmint(space, seed=0, n_initial=5, **FAST)
    for _ in range(10):
        trial = opt.ask()
        c = trial.config
        assert type(c["layers"]) is int and 1 <= c["layers"] <= 6
        assert type(c["width"]) is int and 8 <= c["width"] <= 512
        assert type(c["lr"]) is float and 1e-5 <= c["lr"] <= 1e-1
        assert type(c["x"]) is float and -2.0 <= c["x"] <= 3.0
        loss = (c["layers"] - 3) ** 2 + math.log(c["width"] / 64) ** 2 + c["x"] ** 2
        opt.tell(trial, loss + math.log10(c["lr"] / 1e-3) ** 2)


def test_integers_get_equal_cells_and_log_floats_a_log_scale_in_the_cube():
    opt = Spearmint(_mixed_space(), seed=0)
    u = np.linspace(0.0, 1.0, 6001)[:-1] + 1 / 12000
    layers = [opt._cube.from_cube(np.array([v, 0.5, 0.5, 0.5]))["layers"] for v in u]
    assert np.array_equal(np.bincount(layers)[1:], np.full(6, 1000))  # 1..6 equally often
    mid = opt._cube.from_cube(np.full(4, 0.5))
    assert mid["lr"] == pytest.approx(math.sqrt(1e-5 * 1e-1))  # geometric middle
    assert mid["x"] == pytest.approx(0.5)
    back = opt._cube.from_cube(opt._cube.to_cube(mid))
    assert back == mid


def test_unsupported_hyperparameters_and_bad_options_are_refused():
    space = ConfigurationSpace(space=[Categorical("kind", ["a", "b"])])
    with pytest.raises(OptimizerError, match="unsupported hyperparameter 'kind'"):
        Spearmint(space)
    with pytest.raises(OptimizerError, match="n_initial must be an int >= 1"):
        Spearmint(Branin().configuration_space(), n_initial=0)


def test_the_hyperparameter_chain_continues_from_one_ask_to_the_next():
    bench = Branin()
    opt = Spearmint(bench.configuration_space(), seed=0, n_initial=4, burn_in=50,
                    later_burn_in=0, n_samples=2, **FAST)  # fmt: skip
    for _ in range(5):  # the initial design, then the first fit
        trial = opt.ask()
        opt.tell(trial, bench.evaluate(trial.config).loss)
    first = opt.last_fit["n_evaluations"]
    assert np.array_equal(opt._theta, opt.last_fit["samples"][-1])  # the state is kept
    opt.ask()
    assert opt.last_fit["n_evaluations"] < first / 10  # no second burn-in of 50 sweeps
