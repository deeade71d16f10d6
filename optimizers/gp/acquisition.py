"""Acquisition functions for minimisation, with their derivatives wrt the predictive mean
and standard deviation (for gradient-based refinement).

Expected improvement below the best observed value (Mockus 1978; Jones et al. 1998;
Snoek et al. 2012, Eq. 2):

    EI = sigma * (u * Phi(u) + phi(u)),  u = (y_best - mu) / sigma,

with dEI/dmu = -Phi(u) and dEI/dsigma = phi(u). The lower confidence bound (the
minimisation form of GP-UCB, Srinivas et al. 2010; Snoek et al. 2012, Eq. 3) is
mu - kappa * sigma. Snoek et al.'s integrated acquisition (Sec. 3.2, Eq. 6) is the mean of
either over hyperparameter samples; that averaging is the caller's.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

__all__ = ["expected_improvement", "lower_confidence_bound"]

_INV_SQRT_2PI = 1.0 / np.sqrt(2.0 * np.pi)


def expected_improvement(mu, sigma, y_best: float, grad: bool = False):
    """EI (to be maximised) at mean ``mu`` and standard deviation ``sigma`` (arrays of one
    shape, sigma > 0). With ``grad``, also returns (dEI/dmu, dEI/dsigma)."""
    mu = np.asarray(mu, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    u = (y_best - mu) / sigma
    cdf = ndtr(u)
    pdf = _INV_SQRT_2PI * np.exp(-0.5 * u * u)
    ei = sigma * (u * cdf + pdf)
    if not grad:
        return ei
    return ei, -cdf, pdf


def lower_confidence_bound(mu, sigma, kappa: float, grad: bool = False):
    """mu - kappa * sigma (to be minimised). With ``grad``, also returns (1, -kappa) as
    arrays of the shape of ``mu``."""
    mu = np.asarray(mu, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    lcb = mu - kappa * sigma
    if not grad:
        return lcb
    return lcb, np.ones_like(lcb), np.full_like(lcb, -kappa)
