"""The optimizer plugin interface: ask/tell, in the spirit of Optuna's samplers.

A plugin subclasses :class:`Optimizer` and implements two hooks:

* ``_ask()`` (called by the runner whenever it has budget left) returns a :class:`Trial`;
* ``_tell(trial, loss, info)`` (called once per evaluated trial, in the order trials were
  asked) receives the loss.

Declared capabilities (class attributes, read by the runner and ``fit`` through the
registry instead of testing names): ``chooses_instances = True`` if the optimizer picks the
instance of each trial itself; otherwise the runner evaluates every instance and tells the
mean (Eq. 12). ``racing = True`` if it races challengers against an incumbent across
instances (SMAC's intensification); a racing optimizer accepts ``include_default=True``,
which starts the race from the space's default. ``multi_fidelity = True`` if it picks a
fidelity for each trial (``Trial.fidelity``, names and values of the benchmark's fidelity
space, which the runner hands it as ``fidelity_space``; Hyperband and its kin,
:mod:`optimizers.multi_fidelity`). ``incumbent()`` defaults to the best configuration told
so far; for a multi-fidelity optimizer, the best of those told at the highest fidelity any
trial has reached (a loss at a lower fidelity is no estimate of the full one), or of all
(``incumbent_selection = "any_budget"``, DEHB's rule).
The public ``ask``/``tell`` live here and validate (a NaN or infinite loss, an unknown
trial, a configuration outside the space are clear errors), so no plugin can skip the
checks; a crashed evaluation never reaches a plugin as ``inf`` (see :meth:`Optimizer.tell`).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import packages_distributions

from ConfigSpace import Configuration, ConfigurationSpace

from benchmarks.base import fidelity_problem
from bonebench.errors import BonebenchError

__all__ = ["FIRST_CRASH_LOSS", "Optimizer", "OptimizerError", "Trial", "crash_loss"]

FIRST_CRASH_LOSS = 1.0  # told for a crash before any loss is known


def crash_loss(worst: float | None) -> float:
    """What a crashed evaluation is told (the one crash rule, see :meth:`Optimizer.tell`):
    ``worst``, the worst loss told in the run so far, or 1.0 before any."""
    return FIRST_CRASH_LOSS if worst is None else worst


@cache
def _distributions() -> dict[str, list[str]]:
    return packages_distributions()  # half a second: it reads every installed package


class OptimizerError(BonebenchError, ValueError):
    """An optimizer was used wrongly, or returned something invalid."""


@dataclass(frozen=True)
class Trial:
    """One suggestion: a configuration (plain dict), and the instance when the optimizer
    chooses instances; ``id`` counts from 0 in ask order."""

    id: int
    config: dict
    instance: str | None = None
    extra: dict = field(default_factory=dict, compare=False)  # the plugin's own bookkeeping
    # a multi-fidelity optimizer's fidelity: {name: value} of the benchmark's fidelity
    # space (the ones not named stay at their highest); None: full fidelity
    fidelity: dict | None = None


class Optimizer(ABC):
    """Base class of every optimizer plugin. ``primary_import`` names the wrapped library,
    whose version the runner records."""

    name: str = "optimizer"
    primary_import: str | None = None
    chooses_instances: bool = False  # picks each trial's instance (else scored on all)
    racing: bool = False  # races against an incumbent; accepts include_default=True
    multi_fidelity: bool = False  # picks each trial's fidelity (needs a fidelity space)
    incumbent_selection: str = "highest_observed_budget"  # or "any_budget" (see incumbent)

    @classmethod
    def primary_distribution(cls) -> str | None:
        """The installed distribution that provides ``primary_import`` (scikit-optimize for
        skopt), whose version every run records; its own name if none is found."""
        lib = cls.primary_import
        return _distributions().get(lib, [lib])[0] if lib else None

    def __init__(self, space: ConfigurationSpace, instances=("default",), seed: int = 0,
                 fidelity_space: ConfigurationSpace | None = None, **options):  # fmt: skip
        """``fidelity_space``: the benchmark's fidelities (``Benchmark.fidelity_space``),
        given to a multi-fidelity optimizer; others ignore it."""
        if not isinstance(seed, int):
            raise OptimizerError(f"{self.name}: seed must be an int, got {seed!r}")
        self.space = space
        self.fidelity_space = fidelity_space
        self.instances = tuple(instances)
        self.seed = seed
        self.options = options
        self._next_id = 0
        self._pending: dict[int, Trial] = {}
        self._history: list[tuple[Trial, float]] = []

    # ----- hooks --------------------------------------------------------------------------
    @abstractmethod
    def _ask(self, trial_id: int) -> Trial:
        """Suggest the next trial (use ``trial_id`` as its id)."""

    @abstractmethod
    def _tell(self, trial: Trial, loss: float, info: dict) -> None:
        """Learn from the (finite) loss of ``trial``; a crash comes as told by ``tell``."""

    # ----- public, validated ----------------------------------------------------------------
    def ask(self) -> Trial:
        trial = self._ask(self._next_id)
        if trial.id != self._next_id:
            raise OptimizerError(f"{self.name}: asked trial {self._next_id}, got id {trial.id}")
        try:
            Configuration(self.space, values=dict(trial.config))
        except Exception as exc:
            raise OptimizerError(
                f"{self.name}: suggested an invalid configuration: {exc}"
            ) from None
        if trial.instance is not None and trial.instance not in self.instances:
            raise OptimizerError(f"{self.name}: suggested unknown instance {trial.instance!r}")
        if trial.fidelity is not None:
            self._check_fidelity(trial.fidelity)
        self._next_id += 1
        self._pending[trial.id] = trial
        return trial

    def tell(self, trial: Trial, loss: float, info: dict | None = None) -> None:
        """Tell ``trial``'s loss. The crash rule, applied by the runner for every optimizer
        alike (``runner.execute``, through :func:`crash_loss`): an evaluation that crashed is
        told as an ordinary loss, the worst loss told in the run so far (1.0 before any),
        with an empty ``info``. A loss is therefore always finite; NaN and inf are refused,
        so no plugin needs (or has) a rule of its own."""
        if trial.id not in self._pending:
            raise OptimizerError(f"{self.name}: trial {trial.id} was not asked or is told twice")
        try:
            loss = float(loss)
        except (TypeError, ValueError):
            raise OptimizerError(f"{self.name}: loss {loss!r} is not a number") from None
        if not math.isfinite(loss):
            what = "NaN" if math.isnan(loss) else loss
            raise OptimizerError(
                f"{self.name}: loss of trial {trial.id} is {what}; a crashed evaluation is "
                "told as the run's worst loss so far (Optimizer.tell)"
            )
        del self._pending[trial.id]
        self._history.append((trial, loss))
        self._tell(trial, loss, dict(info or {}))

    def _check_fidelity(self, fidelity: dict) -> None:
        space = self.fidelity_space
        if not self.multi_fidelity or space is None:
            raise OptimizerError(
                f"{self.name}: suggested fidelity {fidelity} without declaring "
                "multi_fidelity = True (or was given no fidelity space)"
            )
        problem = fidelity_problem(space, fidelity)
        if problem:
            raise OptimizerError(f"{self.name}: suggested {problem}")

    def incumbent(self) -> dict | None:
        """Best configuration so far (lowest mean loss over what was told of it); for a
        multi-fidelity optimizer, per fidelity, and by its ``incumbent_selection``: among
        those told at the highest fidelity reached (``"highest_observed_budget"``) or at any
        (``"any_budget"``)."""
        by_config: dict[tuple, list[float]] = {}  # (configuration, fidelity) -> losses
        configs = {}
        for trial, loss in self._history:
            level = _fidelity_level(trial.fidelity, self.fidelity_space)
            key = (tuple(sorted(trial.config.items())), level if self.multi_fidelity else ())
            by_config.setdefault(key, []).append(loss)
            configs[key] = trial.config
        if not by_config:
            return None
        if self.multi_fidelity and self.incumbent_selection == "highest_observed_budget":
            top = max(level for _, level in by_config)
            by_config = {k: v for k, v in by_config.items() if k[1] == top}
        best = min(by_config, key=lambda k: sum(by_config[k]) / len(by_config[k]))
        return dict(configs[best])


def _fidelity_level(fidelity: dict | None, space: ConfigurationSpace | None) -> tuple:
    """A trial's fidelity as comparable values (every fidelity of the space, in name order,
    the ones not named at their highest)."""
    if space is None:
        return ()
    given = fidelity or {}
    return tuple(float(given.get(n, space[n].upper)) for n in sorted(space.keys()))
