"""optimizers.gp.posterior: the GP's likelihood, hyperparameter prior and posterior against closed
forms and finite differences."""

import math

import numpy as np
import pytest
from scipy import stats

from optimizers.gp import (
    GPPosterior,
    HyperPosterior,
    matern52_kernel,
)


def _theta(lengthscales, amplitude, noise, mean):
    return np.r_[np.log(lengthscales), math.log(amplitude), math.log(noise), mean]


def _sin_gp():
    X = np.linspace(0.0, 1.0, 8)[:, None]
    y = np.sin(2 * np.pi * X[:, 0])
    return X, y, GPPosterior(X, y, _theta([0.3], 1.0, 1e-6, 0.0))


# ----- GP --------------------------------------------------------------------------------------
def test_log_marginal_likelihood_equals_the_gaussian_density_of_the_targets():
    rng = np.random.default_rng(0)
    X, y = rng.random((15, 3)), rng.standard_normal(15)
    post = HyperPosterior(X, y)
    theta = _theta([0.4, 1.0, 2.0], 1.3, 0.05, 0.2)
    cov = matern52_kernel(X, X, np.array([0.4, 1.0, 2.0]), 1.3) + 0.05 * np.eye(15)
    expected = stats.multivariate_normal(np.full(15, 0.2), cov).logpdf(y)
    assert post.log_likelihood(theta) == pytest.approx(expected, rel=1e-10)


def test_log_posterior_after_cached_updates_equals_a_fresh_evaluation():
    """What a coordinate-wise sampler does (one length scale, then amplitude, noise, mean)
    gives the same value as computing from scratch."""
    rng = np.random.default_rng(1)
    X, y = rng.random((20, 3)), rng.standard_normal(20)
    post = HyperPosterior(X, y)
    theta = _theta([0.4, 1.0, 2.0], 1.3, 0.05, 0.2)
    post(theta)
    for k, delta in [(0, 0.3), (0, -0.5), (1, 0.2), (3, 0.4), (4, -1.0), (5, 0.1), (2, 0.3)]:
        theta = theta.copy()
        theta[k] += delta
        assert post(theta) == pytest.approx(HyperPosterior(X, y)(theta), rel=1e-10, abs=1e-10)


def test_hyperparameter_prior_is_zero_outside_its_support():
    X, y = np.random.default_rng(0).random((5, 2)), np.array([0.0, 1.0, -1.0, 0.5, 2.0])
    post = HyperPosterior(X, y)
    assert np.isfinite(post(_theta([0.5, 9.9], 1.0, 0.01, 0.0)))
    assert post(_theta([0.5, 10.5], 1.0, 0.01, 0.0)) == -math.inf  # length scale > 10
    assert post(_theta([0.5, 1.0], 1.0, 0.01, 2.5)) == -math.inf  # mean above max(y)
    assert post(_theta([0.5, 1.0], 1.0, 1e-7, 0.0)) == -math.inf  # noise below the floor


def test_gp_posterior_interpolates_noiseless_data_with_vanishing_variance():
    X, y, gp = _sin_gp()
    mu, var = gp.predict(X)
    assert np.allclose(mu[0], y, atol=1e-3)
    assert np.all(np.sqrt(var[0]) < 5e-3)


def test_gp_posterior_std_grows_away_from_the_data():
    X, _, gp = _sin_gp()
    mid = (X[:-1] + X[1:]) / 2
    sd_data = np.sqrt(gp.predict(X)[1][0])
    sd_mid = np.sqrt(gp.predict(mid)[1][0])
    sd_far = np.sqrt(gp.predict(np.array([[2.0]]))[1][0])
    assert np.all(sd_mid > 10 * sd_data.max())
    assert sd_far[0] > sd_mid.max()
    assert sd_far[0] == pytest.approx(1.0, abs=1e-3)  # the prior amplitude, far away


def test_gp_posterior_mean_follows_a_smooth_function_between_the_data():
    _, _, gp = _sin_gp()
    x = np.linspace(0.05, 0.95, 19)[:, None]
    assert np.allclose(gp.predict(x)[0][0], np.sin(2 * np.pi * x[:, 0]), atol=0.05)


def test_gp_prediction_gradients_match_finite_differences():
    rng = np.random.default_rng(2)
    X, y = rng.random((12, 3)), rng.standard_normal(12)
    one = _theta([0.3, 0.6, 1.0], 1.2, 0.01, 0.1)
    two = _theta([0.8, 0.4, 2.0], 0.7, 0.1, -0.2)
    gp = GPPosterior(X, y, np.array([one, two]))
    x = rng.random((4, 3))
    mu, var, dmu, dvar = gp.predict_with_grad(x)
    assert np.allclose(gp.predict(x)[0], mu) and np.allclose(gp.predict(x)[1], var)
    h = 1e-6
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        (mu_p, var_p), (mu_m, var_m) = gp.predict(x + step), gp.predict(x - step)
        assert np.allclose(dmu[:, :, k], (mu_p - mu_m) / (2 * h), atol=1e-6)
        assert np.allclose(dvar[:, :, k], (var_p - var_m) / (2 * h), atol=1e-6)
