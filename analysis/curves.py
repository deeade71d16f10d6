"""Incumbent curves: the validated loss of each run's incumbent as a step function of the
budget spent (frames tracked), the raw material of Fig. 2 and Table I."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Curve"]


@dataclass(frozen=True)
class Curve:
    """One run. ``spent[i]`` is the budget spent when incumbent ``i`` was adopted
    (increasing), ``loss[i]`` its loss validated on every recording of the dataset (Eq. 12).
    The curve holds ``loss[i]`` from ``spent[i]`` until the next change."""

    dataset: str  # the run set's name, e.g. "sheep"
    optimizer: str
    seed: int  # seed index within the study
    spent: np.ndarray
    loss: np.ndarray
    budget: float

    def at(self, grid) -> np.ndarray:
        """Loss of the incumbent at each budget in ``grid`` (NaN before the first one)."""
        grid = np.asarray(grid, float)
        idx = np.searchsorted(self.spent, grid, side="right") - 1
        out = np.where(idx >= 0, self.loss[np.clip(idx, 0, None)], np.nan)
        return out.astype(float)

    @property
    def final(self) -> float:
        """Loss of the last incumbent (at the run's end)."""
        return float(self.loss[-1])

    @property
    def at_budget(self) -> float:
        """Loss of the incumbent at the run's budget: Table I's value, the cut where Fig. 2
        ends. A run stops once it has spent its budget, so its last evaluation overshoots
        it; an incumbent found by that evaluation is not counted (NaN if it was the first)."""
        return float(self.at([self.budget])[0])
