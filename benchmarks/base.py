"""The benchmark interface: a ConfigSpace search space, instances, and a validated,
deterministic objective (in the spirit of HPOBench's ``objective_function``).

Subclasses implement :meth:`Benchmark._space` and :meth:`Benchmark._evaluate`; the public
:meth:`Benchmark.evaluate` lives here, so no subclass can skip validation (the nevergrad
pattern). Cost is deterministic (for the skeleton benchmark: frames tracked), so it can be
the budget axis; CPU and wall time are recorded beside it in ``info``.
"""

from __future__ import annotations

import numbers
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
from ConfigSpace import Configuration, ConfigurationSpace

from bonebench.errors import BonebenchError

__all__ = ["Benchmark", "ConfigurationError", "Evaluation", "fidelity_problem"]


class ConfigurationError(BonebenchError, ValueError):
    """A configuration names unknown parameters, misses some, or leaves the space."""


def fidelity_problem(space: ConfigurationSpace, fidelity: dict) -> str | None:
    """What is wrong with ``fidelity`` (name -> value) in the fidelity ``space``: the unknown
    names, or the first value outside its range, as one message; None when it fits. The
    benchmark's check and the optimizers' check of what they suggest share it."""
    unknown = sorted(set(fidelity) - set(space.keys()))
    if unknown:
        return f"unknown fidelities {unknown}; known: {sorted(space.keys())}"
    for name, value in fidelity.items():
        hp = space[name]
        if not isinstance(value, numbers.Real) or not hp.lower <= value <= hp.upper:
            return f"fidelity {name}={value!r} outside [{hp.lower}, {hp.upper}]"
    return None


@dataclass(frozen=True)
class Evaluation:
    """One evaluation: ``loss`` (always minimised), deterministic ``cost``, and ``info``
    (loss components, per-instance results, CPU and wall time...)."""

    loss: float
    cost: float
    info: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """HPOBench's shape: ``function_value``, ``cost``, ``info``."""
        return {"function_value": self.loss, "cost": self.cost, "info": self.info}


class Benchmark(ABC):
    """Base class of every benchmark. Class attributes: ``name`` and ``version`` (written into
    every trace, so a changed objective behind an unchanged name is visible)."""

    name: str = "benchmark"
    version: str = "1"

    # ----- what subclasses provide ----------------------------------------------------
    @abstractmethod
    def _space(self) -> ConfigurationSpace:
        """The search space (without a seed)."""

    @abstractmethod
    def _evaluate(self, values: dict, instance: str, seed: int | None) -> Evaluation:
        """Evaluate validated ``values`` on one instance."""

    @property
    def instances(self) -> tuple[str, ...]:
        """Instance names (for the skeleton benchmark: recordings); one by default."""
        return ("default",)

    def _fidelity_space(self) -> ConfigurationSpace:
        """The fidelities (HPOBench's ``fidelity_space``), each at its highest by default;
        none by default. A fidelity named ``instances`` is handled here: an evaluation
        over all instances uses the first that many. Others reach :meth:`_evaluate` as
        its ``fidelity`` keyword."""
        return ConfigurationSpace()

    # ----- the public, validated interface ----------------------------------------------
    def configuration_space(self, seed: int | None = None) -> ConfigurationSpace:
        space = self._space()
        if seed is not None:
            space.seed(seed)
        return space

    def check_configuration(self, config) -> dict:
        """Values of ``config`` (a Configuration or a dict) as a plain dict, or one
        :class:`ConfigurationError` that lists every problem."""
        space = self._space()
        values = dict(config)
        names = list(space.keys())
        problems = []
        unknown = sorted(set(values) - set(names))
        missing = [n for n in names if n not in values]
        if unknown:
            problems.append(f"unknown parameters {unknown}")
        if missing:
            problems.append(f"missing parameters {missing}")
        for n in names:
            if n not in values:
                continue
            hp, v = space[n], values[n]
            lower, upper = getattr(hp, "lower", None), getattr(hp, "upper", None)
            try:
                ok = lower is None or (np.isfinite(float(v)) and lower <= float(v) <= upper)
            except (TypeError, ValueError):
                ok = False
            if not ok:
                problems.append(f"{n}={v!r} outside [{lower}, {upper}]")
        if problems:
            raise ConfigurationError(f"{self.name}: " + "; ".join(problems))
        try:
            Configuration(space, values=values)
        except Exception as exc:  # ConfigSpace's own type and condition checks
            raise ConfigurationError(f"{self.name}: {exc}") from None
        return values

    def fidelity_space(self, seed: int | None = None) -> ConfigurationSpace:
        space = self._fidelity_space()
        if seed is not None:
            space.seed(seed)
        return space

    def check_fidelity(self, fidelity: dict | None) -> dict:
        """Every fidelity of the space, at ``fidelity``'s value or its default (the highest);
        one :class:`ConfigurationError` naming what is unknown or out of range."""
        space = self._fidelity_space()
        out = {name: hp.default_value for name, hp in space.items()}
        out.update(fidelity or {})
        problem = fidelity_problem(space, out)
        if problem:
            raise ConfigurationError(f"{self.name}: {problem}")
        return out

    def evaluate(
        self,
        config,
        instance: str | None = None,
        seed: int | None = None,
        fidelity: dict | None = None,
    ) -> Evaluation:
        """Loss, cost and info of ``config`` on ``instance``; with no instance, the mean loss
        over all instances (Eq. 12) and the summed cost. ``fidelity`` (names of
        :meth:`fidelity_space`; missing ones at their highest) evaluates cheaper."""
        values = self.check_configuration(config)
        if instance is not None and instance not in self.instances:
            raise ConfigurationError(
                f"{self.name}: unknown instance {instance!r}; known: {', '.join(self.instances)}"
            )
        todo, rest = self._plan(instance, fidelity)
        results = {}
        for inst in todo:
            cpu0, wall0 = time.process_time(), time.perf_counter()
            ev = self._evaluate(values, inst, seed, **({"fidelity": rest} if rest else {}))
            info = {**ev.info, "cpu_time": time.process_time() - cpu0}
            info["wall_time"] = time.perf_counter() - wall0
            results[inst] = Evaluation(float(ev.loss), float(ev.cost), info)
        if len(results) == 1:
            return next(iter(results.values()))
        return Evaluation(
            loss=float(np.mean([r.loss for r in results.values()])),
            cost=float(sum(r.cost for r in results.values())),
            info={
                "instances": {
                    k: {"loss": r.loss, "cost": r.cost, **r.info} for k, r in results.items()
                },
                "cpu_time": sum(r.info["cpu_time"] for r in results.values()),
                "wall_time": sum(r.info["wall_time"] for r in results.values()),
            },
        )

    def _plan(self, instance, fidelity) -> tuple[tuple[str, ...], dict]:
        """The instances an evaluation runs, and the fidelities that reach
        :meth:`_evaluate` (all but ``instances``)."""
        fid = self.check_fidelity(fidelity)
        todo = self.instances if instance is None else (instance,)
        if instance is None and "instances" in fid:
            todo = todo[: int(fid["instances"])]
        return todo, {k: v for k, v in fid.items() if k != "instances"}

    def reduces(self, fidelity: dict | None) -> bool:
        """Whether losses at ``fidelity`` differ from the full ones on the instances
        evaluated: any fidelity but ``instances`` below its highest (fewer instances give
        each one's full loss)."""
        _, rest = self._plan(None, fidelity)
        space = self._fidelity_space()
        return any(v < space[k].upper for k, v in rest.items())

    def nominal_cost(
        self, config: dict, instance: str | None, fidelity: dict | None = None
    ) -> float:
        """What evaluating ``config`` on ``instance`` (None: on all, as :meth:`evaluate`)
        at ``fidelity`` costs when it runs through; a crashed evaluation is charged this (as
        much as it would have cost, no more), so a run of crashes still spends its budget."""
        todo, rest = self._plan(instance, fidelity)
        return float(sum(self._nominal_cost(config, i, rest) for i in todo))

    def _nominal_cost(self, config: dict, instance: str, fidelity: dict) -> float:
        """The cost of one instance at ``fidelity`` (its fidelities but ``instances``)."""
        return 1.0

    @property
    def meta(self) -> dict:
        space = self._space()
        return {
            "name": self.name,
            "version": self.version,
            "dimensions": len(list(space.keys())),
            "instances": list(self.instances),
        }
