"""Optimizer plugins: validated ask/tell, the registry, seeds, and real optimization."""

import textwrap
from functools import partial

import numpy as np
import pytest

from benchmarks import Branin, Hartmann6
from optimizers import OptimizerError, available, get_optimizer, register
from optimizers.loop import optimize
from optimizers.random_search import RandomSearch
from tests.conftest import ROOT, map_on_both_cores

SEEDS = (0, 1, 2, 3, 4)


def _best(name, bench, budget, seed):
    opt = get_optimizer(name)(bench.configuration_space(), bench.instances, seed=seed)
    return min(s.loss for s in optimize(bench, opt, budget))


def test_builtins_are_registered():
    builtin = {"random", "tpe", "skopt-gp", "skopt-gp-lcb", "smac", "smac-ucb", "spearmint",
               "spearmint-ucb"}  # fmt: skip
    assert builtin <= set(available())


def _best_of(bench, budget, name_seed):
    name, seed = name_seed
    return _best(name, bench, budget, seed)


def _bests(names, bench, budget):
    """Best loss per optimizer and seed, ``{name: [best per seed]}``. The runs go to two
    worker processes with PYTHONHASHSEED=0, as the study runner runs them: SMAC's trace
    depends on the interpreter's hash seed."""
    jobs = [(n, s) for n in names for s in SEEDS]
    out = map_on_both_cores(partial(_best_of, bench, budget), jobs, {"PYTHONHASHSEED": "0"})
    return {n: [b for (m, _), b in zip(jobs, out, strict=True) if m == n] for n in names}


@pytest.mark.parametrize(
    "name, bench, budget",
    [
        ("tpe", Branin(), 30),
        ("skopt-gp", Branin(), 30),
        ("smac", Branin(), 30),
        ("spearmint", Branin(), 30),
        ("tpe", Hartmann6(), 60),
        ("spearmint", Hartmann6(), 60),
        ("skopt-gp", Hartmann6(), 60),
        # SMAC at 60 evaluations, measured 2026-12-14 (PYTHONHASHSEED=0): median best -1.84
        # against random search's -2.14; it spends them on its initial design and on
        # racing. At 100 it is -3.02 against -2.14.
        ("smac", Hartmann6(), 100),
    ],
)
def test_optimizer_beats_random_search_at_equal_budget(name, bench, budget):
    bests = _bests([name, "random"], bench, budget)
    ours, rand = np.median(bests[name]), np.median(bests["random"])
    gap = bench.optimum - rand  # how far random search stays from the optimum
    assert ours < rand + 0.1 * gap  # closes at least a tenth of random search's gap


@pytest.mark.parametrize("name", ["random", "tpe", "skopt-gp", "smac", "spearmint"])
def test_same_seed_gives_the_same_trace(name):
    """Within one interpreter; across processes SMAC's trace also depends on
    PYTHONHASHSEED (seen here: fixed hash seed, same trace; different, different)."""
    bench = Branin()
    a = [
        s.config
        for s in optimize(bench, get_optimizer(name)(bench.configuration_space(), seed=5), 12)
    ]
    b = [
        s.config
        for s in optimize(bench, get_optimizer(name)(bench.configuration_space(), seed=5), 12)
    ]
    assert a == b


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


def test_registry_refuses_a_second_class_under_a_taken_name():
    with pytest.raises(OptimizerError, match="taken"):

        @register("random")
        class Other(RandomSearch):
            pass


def test_plugin_outside_the_package_is_found_by_module_path(tmp_path, monkeypatch):
    (tmp_path / "my_plugin.py").write_text(
        textwrap.dedent(
            """
            from optimizers import Optimizer, Trial

            class Corner(Optimizer):
                name = "corner"
                def _ask(self, trial_id):
                    return Trial(trial_id, {n: h.lower for n, h in self.space.items()})
                def _tell(self, trial, loss, info):
                    self.last = loss
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    cls = get_optimizer("my_plugin:Corner")
    bench = Branin()
    steps = optimize(bench, cls(bench.configuration_space(), seed=0), 3)
    assert [s.config for s in steps] == [{"x1": -5.0, "x2": 0.0}] * 3


def test_unknown_optimizer_name_lists_the_known_ones():
    with pytest.raises(OptimizerError, match="known: .*random"):
        get_optimizer("annealing")


def test_the_plugin_page_example_runs_as_written(tmp_path, monkeypatch):

    page = (ROOT / "docs" / "plugins.md").read_text()
    code = page.split("```python\n", 1)[1].split("```", 1)[0]
    assert len(code.splitlines()) < 60
    (tmp_path / "page_plugin.py").write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))
    bench = Branin()
    cls = get_optimizer("page_plugin:LocalSearch")
    best = min(s.loss for s in optimize(bench, cls(bench.configuration_space(), seed=0), 40))
    assert best < 1.5  # Branin's minimum is 0.398; random points average about 50


def test_smac_races_poor_configurations_on_fewer_instances_than_good_ones():
    from benchmarks import ShiftedQuadratic

    bench = ShiftedQuadratic(n_instances=6, dim=3, seed=0)
    opt = get_optimizer("smac")(bench.configuration_space(), bench.instances, seed=3)
    steps = optimize(bench, opt, 80)
    runs = {}
    for s in steps:
        runs.setdefault(tuple(sorted(s.config.items())), []).append(s.loss)
    raced_out = [np.mean(v) for v in runs.values() if len(v) == 1]
    kept = [np.mean(v) for v in runs.values() if len(v) == len(bench.instances)]
    assert raced_out and kept
    assert len(raced_out) > len(kept)  # most challengers are dropped after one recording
    assert np.mean(kept) < np.mean(raced_out)


def test_smac_with_include_default_evaluates_the_default_in_its_initial_design():
    bench = Branin()
    space = bench.configuration_space()
    default = dict(space.get_default_configuration())

    def first_configs(**options):
        opt = get_optimizer("smac")(space, bench.instances, seed=0, n_initial=5, **options)
        return [s.config for s in optimize(bench, opt, 6)]

    assert default in first_configs(include_default=True)
    assert default not in first_configs()


def test_racing_and_instance_choice_are_declared_by_the_plugin_class():
    assert get_optimizer("smac").racing and get_optimizer("smac").chooses_instances
    assert not get_optimizer("random").racing and not get_optimizer("tpe").chooses_instances
