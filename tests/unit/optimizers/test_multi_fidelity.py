"""optimizers.multi_fidelity and its plugins (hyperband, smac-mf, dehb): budgets from the
benchmark's fidelity space, Hyperband's rungs, the incumbent rules; what every plugin must
do besides the contract (tests/unit/optimizers/test_testing.py runs that)."""

import pytest
from ConfigSpace import ConfigurationSpace, Float, Integer

from benchmarks.analytic import MultiFidelityBranin
from optimizers import OptimizerError, Trial, get_optimizer
from optimizers.multi_fidelity import MultiFidelityOptimizer, hyperband_budgets
from optimizers.random_search import RandomSearch

BRANIN = MultiFidelityBranin()
PLUGINS = ["hyperband", "smac-mf", "dehb"]


def _skeleton_like():
    return ConfigurationSpace(space=[Float("frames", (0.05, 1.0), default=1.0),
                                     Integer("instances", (1, 3), default=3)])  # fmt: skip


class Scripted(MultiFidelityOptimizer):
    """Suggests the configurations and budgets it is given, in order."""

    name = "scripted"

    def __init__(self, space, script=(), fidelity_space=None, **options):
        fidelity_space = fidelity_space or BRANIN.fidelity_space()
        super().__init__(space, fidelity_space=fidelity_space, **options)
        self.script = list(script)

    def _ask(self, trial_id):
        config, budget = self.script[trial_id]
        return Trial(trial_id, config, fidelity=self.fidelity_of(budget))

    def _tell(self, trial, loss, info):
        pass


def _told(optimizer, losses):
    for loss in losses:
        optimizer.tell(optimizer.ask(), loss)
    return optimizer.incumbent()


def test_hyperband_budgets_divide_the_highest_by_eta_down_to_the_lowest():
    assert hyperband_budgets(0.05, 1.0, 3) == pytest.approx([1 / 9, 1 / 3, 1.0])
    assert hyperband_budgets(1, 3, 3) == pytest.approx([1.0, 3.0])
    assert hyperband_budgets(0.1, 1.0, 2) == pytest.approx([0.125, 0.25, 0.5, 1.0])


def test_the_default_fidelity_is_the_first_besides_instances_and_spans_its_range():
    opt = Scripted(BRANIN.configuration_space(), fidelity_space=_skeleton_like())
    assert (opt.fidelity_name, opt.min_budget, opt.max_budget, opt.eta) == ("frames", 0.05, 1.0, 3)


def test_an_integer_fidelity_is_suggested_as_an_integer():
    opt = Scripted(
        BRANIN.configuration_space(), fidelity_space=_skeleton_like(), fidelity="instances"
    )
    assert opt.budgets == pytest.approx([1.0, 3.0])
    assert opt.fidelity_of(2.9999999) == {"instances": 3}


@pytest.mark.parametrize(
    "options, message",
    [
        ({"fidelity": "epochs"}, "unknown fidelity 'epochs'"),
        ({"min_budget": 0.01}, "budgets 0.01 to 1.0 must rise within"),
        ({"min_budget": 0.5, "max_budget": 0.5}, "must rise"),
        ({"eta": 1}, "eta must be an integer of at least 2"),
        ({"incumbent_selection": "best"}, "incumbent_selection must be one of"),
    ],
)
def test_bad_options_are_refused_naming_the_value(options, message):
    with pytest.raises(OptimizerError, match=message):
        get_optimizer("hyperband")(BRANIN.configuration_space(), seed=0,
                                   fidelity_space=BRANIN.fidelity_space(), **options)  # fmt: skip


@pytest.mark.parametrize("name", PLUGINS)
def test_a_benchmark_without_fidelities_is_refused(name):
    from benchmarks import Branin

    with pytest.raises(OptimizerError, match="needs a benchmark with a fidelity space"):
        get_optimizer(name)(Branin().configuration_space(), seed=0,
                            fidelity_space=Branin().fidelity_space())  # fmt: skip


@pytest.mark.parametrize("name", PLUGINS)
def test_a_plugin_evaluates_at_every_hyperband_budget_and_the_highest_within_two_brackets(name):
    opt = get_optimizer(name)(BRANIN.configuration_space(), seed=1,
                              fidelity_space=BRANIN.fidelity_space())  # fmt: skip
    seen = []
    for _ in range(30):
        trial = opt.ask()
        seen.append(trial.fidelity["budget"])
        opt.tell(trial, BRANIN.evaluate(trial.config, fidelity=trial.fidelity).loss)
    assert sorted(set(seen)) == pytest.approx(opt.budgets)
    assert opt.budgets == pytest.approx([1 / 9, 1 / 3, 1.0])  # Branin-MF's 0.1 to 1, eta 3
    assert seen[0] == min(seen)  # Hyperband starts from its most aggressive bracket


def test_the_incumbent_is_the_best_at_the_highest_budget_reached_not_a_cheaper_lower_loss():
    a, b = {"x1": 0.0, "x2": 1.0}, {"x1": 1.0, "x2": 2.0}
    opt = Scripted(BRANIN.configuration_space(), [(a, 0.1), (b, 1.0)])
    assert _told(opt, [0.5, 3.0]) == b


def test_with_any_budget_the_incumbent_is_the_lowest_loss_told_at_any_fidelity():
    a, b = {"x1": 0.0, "x2": 1.0}, {"x1": 1.0, "x2": 2.0}
    opt = Scripted(
        BRANIN.configuration_space(), [(a, 0.1), (b, 1.0)], incumbent_selection="any_budget"
    )
    assert _told(opt, [0.5, 3.0]) == a
    assert get_optimizer("dehb").incumbent_selection == "any_budget"  # DEHB's own rule
    assert get_optimizer("smac-mf").incumbent_selection == "highest_observed_budget"  # SMAC's


def test_a_fidelity_outside_the_space_is_refused():
    opt = Scripted(BRANIN.configuration_space(), [({"x1": 0.0, "x2": 1.0}, 0.1)])
    opt.fidelity_of = lambda budget: {"budget": 0.01}
    with pytest.raises(OptimizerError, match="fidelity budget=0.01 outside"):
        opt.ask()


def test_an_optimizer_that_is_not_multi_fidelity_may_not_suggest_a_fidelity():
    class Sneaky(RandomSearch):
        def _ask(self, trial_id):
            return Trial(trial_id, super()._ask(trial_id).config, fidelity={"budget": 0.5})

    with pytest.raises(OptimizerError, match="without declaring multi_fidelity"):
        Sneaky(BRANIN.configuration_space(), seed=0).ask()
