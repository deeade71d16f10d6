"""optimizers.gp.acquisition: expected improvement matches Monte Carlo and its derivatives
finite differences; the lower confidence bound is mean minus kappa sigma."""

import math

import numpy as np

from optimizers.gp import (
    expected_improvement,
    lower_confidence_bound,
)


# ----- acquisition -----------------------------------------------------------------------------
def test_expected_improvement_closed_form_matches_monte_carlo():
    rng = np.random.default_rng(0)
    best, n = 0.0, 400_000
    for mu, sigma in [(0.5, 1.0), (-0.3, 0.2), (1.5, 0.5)]:
        improvement = np.maximum(best - (mu + sigma * rng.standard_normal(n)), 0.0)
        se = improvement.std() / math.sqrt(n)
        assert abs(expected_improvement(mu, sigma, best) - improvement.mean()) < 4 * se


def test_expected_improvement_derivatives_match_finite_differences():
    mu, sigma, best, h = np.array([0.4, -1.0]), np.array([0.7, 0.3]), -0.2, 1e-6
    _, d_mu, d_sigma = expected_improvement(mu, sigma, best, grad=True)

    def ei(m, s):
        return expected_improvement(m, s, best)

    assert np.allclose(d_mu, (ei(mu + h, sigma) - ei(mu - h, sigma)) / (2 * h), atol=1e-7)
    assert np.allclose(d_sigma, (ei(mu, sigma + h) - ei(mu, sigma - h)) / (2 * h), atol=1e-7)


def test_lower_confidence_bound_is_mean_minus_kappa_sigma():
    lcb, d_mu, d_sigma = lower_confidence_bound(np.array([1.0]), np.array([0.5]), 2.0, grad=True)
    assert lcb[0] == 0.0 and d_mu[0] == 1.0 and d_sigma[0] == -2.0
