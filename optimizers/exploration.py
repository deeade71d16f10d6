"""How the model-based optimizers explore, stated once.

The losses a model sees are standardised first (mean 0, standard deviation 1 over the
losses told so far), so every setting below means the same on every benchmark: skeleton
losses lie between 0.015 and 0.05 with gaps of about 0.005 between good and best, Branin's
between 0.4 and 300.

* Expected improvement: skopt-gp keeps scikit-optimize's margin ``xi = EI_XI`` (0.01,
  now a hundredth of the losses' spread; on raw skeleton losses it was twice the gap
  between good and best); spearmint has none (Snoek et al.'s EI), nor has SMAC (its
  default ``xi = 0``, on the log of the random forest's predictions).
* Confidence bound, every "UCB" variant (smac-ucb, skopt-gp-lcb, spearmint-ucb):
  minimise ``mu - KAPPA * sigma`` with ``KAPPA = 2`` fixed, on each model's own scale
  (SMAC's forest predicts log losses). Not SMAC's default, whose factor grows with the
  number of observations (sqrt(2 log(d t^2 / beta)), Srinivas et al.), nor skopt's 1.96.
"""

from __future__ import annotations

import numpy as np

__all__ = ["EI_XI", "KAPPA", "standardised_targets"]

KAPPA = 2.0  # confidence-bound factor of every UCB variant
EI_XI = 0.01  # skopt-gp's EI margin, in standard deviations of the losses


def standardised_targets(losses) -> np.ndarray:
    """Losses standardised by their mean and standard deviation (a std of nearly 0
    counts as 1). Needs a loss."""
    y = np.asarray(losses, dtype=float)
    if not y.size:
        raise ValueError("need at least one loss")
    mu, sd = y.mean(), y.std()
    sd = sd if sd > 1e-12 * max(1.0, abs(mu)) else 1.0
    return (y - mu) / sd
