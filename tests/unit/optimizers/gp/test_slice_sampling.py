"""optimizers.gp.slice_sampling: the slice sampler draws known densities and continues its chain."""

import math

import numpy as np
import pytest
from scipy import stats

from optimizers.gp import (
    slice_sample,
)


# ----- slice sampling ------------------------------------------------------------------------
def test_slice_sampler_draws_a_standard_normal():
    n = 3000
    res = slice_sample(lambda x: -0.5 * x[0] ** 2, [3.0], np.random.default_rng(0), n,
                       burn_in=20, thin=2)  # fmt: skip
    x = res.samples[:, 0]
    assert abs(x.mean()) < 4.0 / math.sqrt(n)  # 4 standard errors
    assert abs(x.var() - 1.0) < 4.0 * math.sqrt(2.0 / n)
    assert stats.kstest(x, "norm").pvalue > 0.01


def test_slice_sampler_draws_a_correlated_2d_gaussian():
    rho, n = 0.8, 4000
    prec = np.linalg.inv(np.array([[1.0, rho], [rho, 1.0]]))
    res = slice_sample(lambda x: -0.5 * x @ prec @ x, [0.0, 0.0], np.random.default_rng(1), n,
                       burn_in=50, thin=3)  # fmt: skip
    # coordinate-wise moves mix slowly along the ridge: allow for autocorrelation (n / 4)
    n_eff = n / 4
    assert np.all(np.abs(res.samples.mean(axis=0)) < 4.0 / math.sqrt(n_eff))
    assert np.all(np.abs(res.samples.var(axis=0) - 1.0) < 4.0 * math.sqrt(2.0 / n_eff))
    assert abs(np.corrcoef(res.samples.T)[0, 1] - rho) < 0.05


def test_slice_sampler_draws_a_gamma_with_bounded_support():
    shape = 2.0

    def log_gamma(x):
        return (shape - 1.0) * math.log(x[0]) - x[0] if x[0] > 0 else -math.inf

    res = slice_sample(log_gamma, [1.0], np.random.default_rng(2), 2000, widths=2.0, thin=2)
    x = res.samples[:, 0]
    assert x.min() > 0
    assert stats.kstest(x, stats.gamma(shape).cdf).pvalue > 0.01


def test_slice_sampler_returns_its_last_state_to_continue_the_chain():
    res = slice_sample(lambda x: -0.5 * x @ x, [0.5, -0.5], np.random.default_rng(3), 4)
    assert np.array_equal(res.x, res.samples[-1])
    assert res.log_density == pytest.approx(-0.5 * res.x @ res.x)


def test_slice_sampler_refuses_a_start_outside_the_support():
    with pytest.raises(ValueError, match="density is positive"):
        slice_sample(lambda x: -math.inf, [0.0], np.random.default_rng(0), 1)
