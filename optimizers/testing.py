"""The optimizer plugin contract: pytest checks that every optimizer, built-in or plugin,
must pass before the runner can trust it (after Optuna's ``optuna.testing`` and
scikit-learn's estimator checks). A plugin's test module subclasses
:class:`OptimizerContract` and overrides its one fixture, ``make_optimizer``::

    class TestMyOptimizer(OptimizerContract):
        @pytest.fixture
        def make_optimizer(self):
            return MyOptimizer  # or functools.partial(MyOptimizer, option=...)

The checks run the optimizer as the runner does (:func:`run`): on a small space with what
the skeleton benchmark's spaces have (floats, one on a log scale, and an integer), with two
instances, 31-bit seeds and a few crashed evaluations told by the crash rule. No optimizer
is asked more than :data:`TRIALS` + 1 trials, so the contract takes under a second for each
built-in (given options that keep initial designs short). pytest is imported here only:
importing :mod:`optimizers` needs no pytest.
"""

from __future__ import annotations

import importlib
import json
import math
from importlib.metadata import PackageNotFoundError, version

import pytest
from ConfigSpace import ConfigurationSpace, Float, Integer
from ConfigSpace.hyperparameters import IntegerHyperparameter

from benchmarks.analytic import Branin
from benchmarks.base import Evaluation
from optimizers.base import OptimizerError, crash_loss

__all__ = ["CRASHED", "SEEDS", "TRIALS", "ContractBenchmark", "OptimizerContract", "run"]

TRIALS = 6  # trials per run: enough to pass a model-based plugin's short initial design
CRASHED = (0, 3)  # trials whose evaluation crashes: the first before any loss is known
SEEDS = (1_234_567_891, 2_061_111_111)  # two seeds as the runner draws them (31 bits)


class ContractBenchmark(Branin):
    """Branin in ``x1`` and ``x2``, plus a log-scale float (as bone parameters are) and an
    integer (as start frames are), on two instances (as recordings are), with a fidelity
    ``budget`` (as the share of frames is) that a multi-fidelity optimizer is given."""

    name = "contract"

    @property
    def instances(self):
        return ("first", "second")

    def _space(self):
        space = super()._space()
        space.add([Float("scale", (0.5, 2.0), log=True), Integer("start", (0, 40))])
        return space

    def _fidelity_space(self):
        return ConfigurationSpace(space=[Float("budget", (0.1, 1.0), default=1.0)])

    def _evaluate(self, values, instance, seed, fidelity=None):
        branin = super()._evaluate(values, instance, seed).loss
        penalty = abs(math.log(values["scale"])) + values["start"] / 40
        budget = fidelity["budget"] if fidelity else 1.0
        loss = branin + penalty + self.instances.index(instance) + (1.0 - budget)
        return Evaluation(loss, budget)


BENCHMARK = ContractBenchmark()


def run(optimizer, trials: int = TRIALS, crashed=CRASHED) -> list[dict]:
    """Ask and tell ``trials`` trials as the runner does: each evaluated on its instance, or
    as the mean over all; those in ``crashed`` (trial numbers) told by the crash rule with
    an empty info. Returns what the trace records of each: config, instance, told loss
    and info."""
    records, worst = [], None
    for k in range(trials):
        trial = optimizer.ask()
        if k in crashed:
            loss, info = crash_loss(worst), {}
        else:
            evaluation = BENCHMARK.evaluate(trial.config, instance=trial.instance,
                                            fidelity=trial.fidelity)  # fmt: skip
            loss, info = evaluation.loss, evaluation.info
        optimizer.tell(trial, loss, info)
        worst = loss if worst is None else max(worst, loss)
        records.append(
            {"config": trial.config, "instance": trial.instance, "fidelity": trial.fidelity,
             "told_loss": loss, "info": info}
        )  # fmt: skip
    return records


def _suggestions(records) -> list[tuple]:
    return [(r["config"], r["instance"], r["fidelity"]) for r in records]


def makes_multi_fidelity(make_optimizer) -> bool:
    """Whether the factory (a class, or a ``functools.partial`` of one) makes a
    multi-fidelity optimizer, which is given the benchmark's fidelity space."""
    return bool(getattr(getattr(make_optimizer, "func", make_optimizer), "multi_fidelity", False))


def _value_problem(name, hp, value) -> str | None:
    """Why ``value`` is no valid value of ``hp`` in a trace, or None."""
    if isinstance(hp, IntegerHyperparameter):
        kind, plain = "int", isinstance(value, int) and not isinstance(value, bool)
    else:
        kind, plain = "float", isinstance(value, float)
    if not plain:
        return (f"{name} = {value!r} is a {type(value).__name__}, not a Python {kind} (the trace "
                "is JSON, and a resumed run compares suggestions with it)")  # fmt: skip
    if not hp.lower <= value <= hp.upper:
        return f"{name} = {value!r} lies outside [{hp.lower}, {hp.upper}]"
    return None


def _config_problems(config, space) -> list[str]:
    names = sorted(space.keys())
    if sorted(config) != names:
        return [f"names {sorted(config)}, but the space has {names}"]
    problems = (_value_problem(n, space[n], config[n]) for n in names)
    return [p for p in problems if p]


class OptimizerContract:
    """The checks; subclass it (as ``Test<Name>``) and override ``make_optimizer``."""

    @pytest.fixture
    def make_optimizer(self):
        """The factory of the optimizer under test: called as ``make_optimizer(space,
        instances, seed=seed)`` (plus ``fidelity_space=`` for a multi-fidelity optimizer),
        it returns a new optimizer (the class itself does, or a ``functools.partial`` of it
        with options)."""
        pytest.fail(f"{type(self).__name__} must override the make_optimizer fixture")

    @staticmethod
    def _new(make_optimizer, seed=SEEDS[0], **options):
        if makes_multi_fidelity(make_optimizer):
            options["fidelity_space"] = BENCHMARK.fidelity_space()
        space = BENCHMARK.configuration_space()
        return make_optimizer(space, BENCHMARK.instances, seed=seed, **options)

    # ----- suggestions ----------------------------------------------------------------------
    def test_every_suggestion_lies_in_the_space_as_plain_python_values(self, make_optimizer):
        space = BENCHMARK.configuration_space()
        for k, record in enumerate(run(self._new(make_optimizer))):
            problems = _config_problems(record["config"], space)
            assert not problems, f"trial {k}: " + "; ".join(problems)

    def test_a_trial_names_an_instance_exactly_when_the_optimizer_chooses_instances(
        self, make_optimizer
    ):
        optimizer = self._new(make_optimizer)
        instances = {r["instance"] for r in run(optimizer)}
        if optimizer.chooses_instances:
            assert instances <= set(BENCHMARK.instances), (
                f"{optimizer.name} declares chooses_instances but suggested {instances}"
            )
        else:
            assert instances == {None}, (
                f"{optimizer.name} names instances {instances - {None}} without declaring "
                "chooses_instances = True; the runner would score its trials on those only"
            )

    def test_a_trial_has_a_fidelity_exactly_when_the_optimizer_is_multi_fidelity(
        self, make_optimizer
    ):
        optimizer = self._new(make_optimizer)
        fidelities = [r["fidelity"] for r in run(optimizer)]
        if optimizer.multi_fidelity:
            space = BENCHMARK.fidelity_space()
            problems = [
                f"trial {k}: {f}"
                for k, f in enumerate(fidelities)
                if not f or any(_value_problem(n, space[n], v) for n, v in f.items())
            ]
            assert not problems, (
                f"{optimizer.name} declares multi_fidelity, but these trials have no valid "
                "fidelity: " + "; ".join(problems)
            )
        else:
            assert fidelities == [None] * len(fidelities), (
                f"{optimizer.name} suggests fidelities without declaring multi_fidelity = True"
            )

    # ----- seeds ----------------------------------------------------------------------------
    def test_the_same_seed_gives_the_same_suggestions(self, make_optimizer):
        first = _suggestions(run(self._new(make_optimizer)))
        again = _suggestions(run(self._new(make_optimizer)))
        differ = [k for k, (a, b) in enumerate(zip(first, again, strict=True)) if a != b]
        assert not differ, (
            f"seed {SEEDS[0]} twice: trial {differ[0]} is {first[differ[0]]} the first time, "
            f"{again[differ[0]]} the second"
        )

    def test_other_seeds_give_other_suggestions(self, make_optimizer):
        first = _suggestions(run(self._new(make_optimizer, SEEDS[0])))
        other = _suggestions(run(self._new(make_optimizer, SEEDS[1])))
        assert first != other, f"seeds {SEEDS[0]} and {SEEDS[1]} give the same {TRIALS} trials"

    # ----- losses: the crash rule -----------------------------------------------------------
    @pytest.mark.parametrize("loss", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
    def test_a_nan_or_infinite_loss_is_refused_and_the_trial_stays_open(self, make_optimizer, loss):
        optimizer = self._new(make_optimizer)
        trial = optimizer.ask()
        with pytest.raises(OptimizerError):
            optimizer.tell(trial, loss, {})
        optimizer.tell(trial, crash_loss(None), {})  # a crash is told this way instead
        problems = _config_problems(optimizer.ask().config, BENCHMARK.configuration_space())
        assert not problems, "after the refusal: " + "; ".join(problems)

    def test_a_run_whose_every_evaluation_crashed_goes_on_suggesting(self, make_optimizer):
        """Every loss told is then the same (1.0): no spread to standardise by."""
        records = run(self._new(make_optimizer), crashed=range(TRIALS))
        space = BENCHMARK.configuration_space()
        for k, record in enumerate(records):
            problems = _config_problems(record["config"], space)
            assert not problems, f"trial {k}, after {k} crashes: " + "; ".join(problems)

    # ----- replay: how a run resumes --------------------------------------------------------
    def test_a_replayed_trace_gives_its_trials_again_then_the_trial_in_flight(self, make_optimizer):
        """As ``runner.execute`` resumes an interrupted run: a new optimizer of the run's
        seed is told the trace (read back from JSON) trial by trial, each re-suggested
        first; then it suggests the trial that was being evaluated when the run stopped."""
        original = self._new(make_optimizer)
        trace = json.loads(json.dumps(run(original)))
        in_flight = original.ask()
        resumed = self._new(make_optimizer)
        for k, record in enumerate(trace):
            trial = resumed.ask()
            recorded = (record["config"], record["instance"], record["fidelity"])
            assert (trial.config, trial.instance, trial.fidelity) == recorded, (
                f"replaying, trial {k} is {trial.config} on {trial.instance} at "
                f"{trial.fidelity}, but the trace has {recorded}"
            )
            resumed.tell(trial, record["told_loss"], record["info"])
        assert resumed.incumbent() == original.incumbent(), "replayed, another incumbent"
        trial = resumed.ask()
        assert (trial.config, trial.instance) == (in_flight.config, in_flight.instance), (
            f"after the replay: {trial.config} on {trial.instance}, but the interrupted run "
            f"was evaluating {in_flight.config} on {in_flight.instance}"
        )

    # ----- the incumbent --------------------------------------------------------------------
    def test_the_incumbent_is_none_until_a_trial_is_told(self, make_optimizer):
        optimizer = self._new(make_optimizer)
        before = optimizer.incumbent()
        assert before is None, f"incumbent {before} before any trial was asked"
        trial = optimizer.ask()
        asked = optimizer.incumbent()
        assert asked is None, f"incumbent {asked} before any trial was told"
        optimizer.tell(trial, 2.0, {})
        told = optimizer.incumbent()
        assert told == trial.config, f"incumbent {told} after {trial.config} alone was told"

    def test_the_incumbent_is_a_told_configuration(self, make_optimizer):
        optimizer = self._new(make_optimizer)
        told = [r["config"] for r in run(optimizer)]
        incumbent = optimizer.incumbent()
        assert incumbent in told, f"incumbent {incumbent} was never told"

    # ----- what a run records ---------------------------------------------------------------
    def test_the_primary_import_is_an_installed_library_whose_version_is_recorded(
        self, make_optimizer
    ):
        cls = type(self._new(make_optimizer))
        if cls.primary_import is None:
            pytest.skip(f"{cls.__name__} names no primary_import: runs record numpy, scipy "
                        "and numba only")  # fmt: skip
        try:
            importlib.import_module(cls.primary_import)
            version(cls.primary_distribution())
        except (ImportError, PackageNotFoundError) as exc:
            pytest.fail(f"primary_import {cls.primary_import!r}: no version to record ({exc})")

    def test_a_racing_optimizer_accepts_include_default(self, make_optimizer):
        cls = type(self._new(make_optimizer))
        if not cls.racing:
            pytest.skip("the optimizer does not race: nothing to check")
        self._new(make_optimizer, include_default=True)
