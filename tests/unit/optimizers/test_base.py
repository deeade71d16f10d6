"""optimizers.base: validated ask/tell; a crash told as inf keeps every optimizer going."""

import pytest

from benchmarks import Branin
from optimizers import OptimizerError, get_optimizer
from optimizers.random_search import RandomSearch


def test_nan_loss_and_unknown_trials_are_refused():
    opt = RandomSearch(Branin().configuration_space(), seed=0)
    trial = opt.ask()
    with pytest.raises(OptimizerError, match="NaN"):
        opt.tell(trial, float("nan"))
    opt.tell(trial, 1.0)
    with pytest.raises(OptimizerError, match="told twice"):
        opt.tell(trial, 1.0)


def test_a_crashed_evaluation_told_as_inf_keeps_the_optimizer_going():
    bench = Branin()
    for name in ("tpe", "skopt-gp", "smac", "spearmint"):
        opt = get_optimizer(name)(bench.configuration_space(), seed=0)
        for i in range(12):
            trial = opt.ask()
            opt.tell(trial, float("inf") if i % 4 == 0 else bench.evaluate(trial.config).loss)
        assert opt.incumbent() is not None
