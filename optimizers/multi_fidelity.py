"""What every multi-fidelity optimizer shares: one fidelity of the benchmark as its budget,
the budget range and eta, and Hyperband's rungs (Li et al. 2018).

A multi-fidelity optimizer evaluates most configurations cheaply (a prefix of each
recording's frames, fewer recordings) and only the best at full fidelity. It drives one
fidelity of the benchmark's fidelity space (``fidelity``, by default the first one other
than ``instances``: the skeleton benchmark's ``frames``, the share of each recording's
scored range; Branin-MF's ``budget``), from ``min_budget`` to ``max_budget`` (by default
that fidelity's range), with successive halving keeping the best 1/``eta`` of a rung for
the next. The budgets are Hyperband's: ``max_budget * eta**-k`` for k = 0 .. s_max,
s_max = floor(log_eta(max_budget / min_budget)); with the skeleton benchmark's ``frames``
(0.05 to 1) and eta = 3, 1/9, 1/3 and all of the frames. The runner's budget stays the
frames tracked, whatever the fidelity.
"""

from __future__ import annotations

import math

from ConfigSpace.hyperparameters import IntegerHyperparameter

from optimizers.base import Optimizer, OptimizerError

__all__ = ["MultiFidelityOptimizer", "hyperband_budgets"]

DEFAULT_ETA = 3
INCUMBENT_SELECTIONS = ("highest_observed_budget", "any_budget")


def hyperband_budgets(min_budget: float, max_budget: float, eta: int) -> list[float]:
    """Hyperband's budgets, lowest first: ``max_budget * eta**-k``, k = s_max .. 0."""
    s_max = math.floor(math.log(max_budget / min_budget) / math.log(eta) + 1e-9)
    return [max_budget * eta ** (-k) for k in range(s_max, -1, -1)]


class MultiFidelityOptimizer(Optimizer):
    """Base of the multi-fidelity plugins: resolves the fidelity, budgets and eta, and
    turns a budget into a trial's fidelity (:meth:`fidelity_of`)."""

    multi_fidelity = True

    def __init__(self, space, instances=("default",), seed=0, fidelity_space=None,
                 fidelity: str | None = None, min_budget: float | None = None,
                 max_budget: float | None = None, eta: int = DEFAULT_ETA,
                 incumbent_selection: str | None = None, **options):  # fmt: skip
        super().__init__(space, instances, seed, fidelity_space=fidelity_space, **options)
        if incumbent_selection is not None:
            if incumbent_selection not in INCUMBENT_SELECTIONS:
                raise OptimizerError(
                    f"{self.name}: incumbent_selection must be one of "
                    f"{INCUMBENT_SELECTIONS}, got {incumbent_selection!r}"
                )
            self.incumbent_selection = incumbent_selection
        names = list(fidelity_space.keys()) if fidelity_space is not None else []
        if not names:
            raise OptimizerError(f"{self.name}: a multi-fidelity optimizer needs a benchmark "
                                 "with a fidelity space (skeleton, branin-mf); this one has "
                                 "none")  # fmt: skip
        if fidelity is None:
            fidelity = next((n for n in names if n != "instances"), names[0])
        if fidelity not in names:
            raise OptimizerError(f"{self.name}: unknown fidelity {fidelity!r}; the benchmark "
                                 f"has {names}")  # fmt: skip
        hp = fidelity_space[fidelity]
        lo = float(hp.lower if min_budget is None else min_budget)
        hi = float(hp.upper if max_budget is None else max_budget)
        if not hp.lower <= lo < hi <= hp.upper:
            raise OptimizerError(f"{self.name}: budgets {lo} to {hi} must rise within "
                                 f"{fidelity}'s range [{hp.lower}, {hp.upper}]")  # fmt: skip
        if not isinstance(eta, int) or isinstance(eta, bool) or eta < 2:
            raise OptimizerError(f"{self.name}: eta must be an integer of at least 2, got {eta!r}")
        self.fidelity_name, self.min_budget, self.max_budget, self.eta = fidelity, lo, hi, eta
        self._integer = isinstance(hp, IntegerHyperparameter)

    @property
    def budgets(self) -> list[float]:
        """The budgets the optimizer evaluates at, lowest first."""
        return hyperband_budgets(self.min_budget, self.max_budget, self.eta)

    def fidelity_of(self, budget: float) -> dict:
        """A trial's fidelity for ``budget`` (rounded for an integer fidelity; clipped to
        the budget range against rounding in the libraries)."""
        value = min(max(float(budget), self.min_budget), self.max_budget)
        return {self.fidelity_name: round(value) if self._integer else value}
