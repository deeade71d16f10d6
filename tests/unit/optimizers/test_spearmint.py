"""The Spearmint-like optimizer and its GP toolkit: the slice sampler draws known densities,
the kernel and the GP posterior match closed forms, EI matches Monte Carlo, and the plugin
optimizes, reproduces its seed, survives crashes and respects integer and log spaces."""

import math

import numpy as np
import pytest
from ConfigSpace import Categorical, ConfigurationSpace, Float, Integer
from scipy import stats

from benchmarks import Branin
from optimizers import OptimizerError, available, get_optimizer
from optimizers.gp import (
    GPPosterior,
    HyperPosterior,
    expected_improvement,
    lower_confidence_bound,
    matern52_kernel,
    matern52_kernel_grad,
    slice_sample,
)
from optimizers.loop import optimize
from optimizers.spearmint import Spearmint, standardised_targets

FAST = {"grid_size": 2000, "n_local": 50, "n_refine": 5}  # small search for quick tests


def _theta(lengthscales, amplitude, noise, mean):
    return np.r_[np.log(lengthscales), math.log(amplitude), math.log(noise), mean]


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


# ----- kernel ------------------------------------------------------------------------------
@pytest.mark.parametrize("r", [0.0, 0.3, 1.0, 2.5])
def test_matern52_equals_its_closed_form(r):
    ls = np.array([0.5, 2.0])
    a = np.array([[0.1, 0.7]])
    b = a + r * ls / math.sqrt(2.0)  # scaled distance r, spread over both dimensions
    s5 = math.sqrt(5.0) * r
    expected = 1.7 * (1.0 + s5 + 5.0 * r**2 / 3.0) * math.exp(-s5)
    assert matern52_kernel(a, b, ls, 1.7)[0, 0] == pytest.approx(expected, rel=1e-12)


def test_matern52_input_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    a, b, ls = rng.random((3, 4)), rng.random((5, 4)), np.array([0.3, 0.8, 1.5, 0.6])
    grad = matern52_kernel_grad(a, b, ls, 2.0)
    h = 1e-6
    for k in range(4):
        step = np.zeros(4)
        step[k] = h
        plus, minus = matern52_kernel(a + step, b, ls, 2.0), matern52_kernel(a - step, b, ls, 2.0)
        assert np.allclose(grad[:, :, k], (plus - minus) / (2 * h), atol=1e-8)
    assert np.all(matern52_kernel_grad(b, b, ls, 2.0)[np.arange(5), np.arange(5)] == 0.0)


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


def _sin_gp():
    X = np.linspace(0.0, 1.0, 8)[:, None]
    y = np.sin(2 * np.pi * X[:, 0])
    return X, y, GPPosterior(X, y, _theta([0.3], 1.0, 1e-6, 0.0))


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


# ----- the plugin ------------------------------------------------------------------------------
def test_spearmint_and_spearmint_ucb_are_registered():
    assert {"spearmint", "spearmint-ucb"} <= set(available())


def _forrester(x):
    return (6 * x - 2) ** 2 * math.sin(12 * x - 4)  # minimum -6.0207 at x = 0.75725


def _best_of(name, f, n_evaluations, **options):
    space = ConfigurationSpace(space=[Float("x", (0.0, 1.0))])
    opt = get_optimizer(name)(space, seed=0, **FAST, **options)
    best = (math.inf, None)
    for _ in range(n_evaluations):
        trial = opt.ask()
        loss = f(trial.config["x"])
        opt.tell(trial, loss)
        best = min(best, (loss, trial.config["x"]))
    return best


@pytest.mark.parametrize("name", ["spearmint", "spearmint-ucb"])
def test_finds_the_minimum_of_a_quadratic_in_15_evaluations(name):
    loss, x = _best_of(name, lambda x: (x - 0.3) ** 2, 15, n_initial=5)
    assert abs(x - 0.3) < 2e-3


@pytest.mark.parametrize("name", ["spearmint", "spearmint-ucb"])
def test_finds_the_global_minimum_of_the_forrester_function_in_15_evaluations(name):
    """Ten design points, then five model-based ones (the local minimum is at x = 0.14)."""
    loss, x = _best_of(name, _forrester, 15)
    assert abs(x - 0.75725) < 0.015
    assert loss < -5.9


def _trace(seed):
    bench = Branin()
    opt = get_optimizer("spearmint")(bench.configuration_space(), seed=seed, n_initial=5, **FAST)
    return [s.config for s in optimize(bench, opt, 12)]


def test_same_seed_gives_the_same_trial_sequence():
    assert _trace(7) == _trace(7)


def test_different_seeds_give_different_trial_sequences():
    a, b = _trace(7), _trace(8)
    assert a[0] != b[0] and a[-1] != b[-1]


def test_a_crash_is_told_to_the_gp_as_the_worst_finite_loss_plus_one_std():
    z = standardised_targets([1.0, 3.0, math.inf, 2.0])
    finite = np.array([1.0, 3.0, 2.0])
    assert np.allclose(z[[0, 1, 3]], (finite - finite.mean()) / finite.std())
    assert z[2] == pytest.approx(z[1] + 1.0)
    assert np.all(np.isfinite(z))


def test_crashed_evaluations_do_not_break_the_next_ask():
    bench = Branin()
    space = bench.configuration_space()
    opt = Spearmint(space, seed=0, n_initial=4, **FAST)
    for i in range(10):
        trial = opt.ask()  # the base class checks the configuration is in the space
        crashed = i % 3 == 0 or i == 9
        opt.tell(trial, math.inf if crashed else bench.evaluate(trial.config).loss)
    trial = opt.ask()
    assert all(space[k].lower <= v <= space[k].upper for k, v in trial.config.items())
    assert np.isfinite(opt.last_fit["best_score"])


def test_only_crashes_keep_the_initial_design_going():
    space = ConfigurationSpace(space=[Float("x", (0.0, 1.0)), Float("y", (0.0, 1.0))])
    opt = Spearmint(space, seed=0, n_initial=2, **FAST)
    seen = set()
    for _ in range(6):
        trial = opt.ask()
        opt.tell(trial, math.inf)
        seen.add(tuple(trial.config.values()))
    assert len(seen) == 6 and opt.last_fit == {}  # distinct design points, no GP fitted


def _mixed_space():
    return ConfigurationSpace(
        space=[
            Integer("layers", (1, 6)),
            Integer("width", (8, 512), log=True),
            Float("lr", (1e-5, 1e-1), log=True),
            Float("x", (-2.0, 3.0)),
        ]
    )


def test_integer_and_log_float_hyperparameters_come_back_in_range_with_their_types():
    space = _mixed_space()
    opt = Spearmint(space, seed=0, n_initial=5, **FAST)
    for _ in range(10):
        trial = opt.ask()
        c = trial.config
        assert type(c["layers"]) is int and 1 <= c["layers"] <= 6
        assert type(c["width"]) is int and 8 <= c["width"] <= 512
        assert type(c["lr"]) is float and 1e-5 <= c["lr"] <= 1e-1
        assert type(c["x"]) is float and -2.0 <= c["x"] <= 3.0
        loss = (c["layers"] - 3) ** 2 + math.log(c["width"] / 64) ** 2 + c["x"] ** 2
        opt.tell(trial, loss + math.log10(c["lr"] / 1e-3) ** 2)


def test_integers_get_equal_cells_and_log_floats_a_log_scale_in_the_cube():
    opt = Spearmint(_mixed_space(), seed=0)
    u = np.linspace(0.0, 1.0, 6001)[:-1] + 1 / 12000
    layers = [opt._cube.from_cube(np.array([v, 0.5, 0.5, 0.5]))["layers"] for v in u]
    assert np.array_equal(np.bincount(layers)[1:], np.full(6, 1000))  # 1..6 equally often
    mid = opt._cube.from_cube(np.full(4, 0.5))
    assert mid["lr"] == pytest.approx(math.sqrt(1e-5 * 1e-1))  # geometric middle
    assert mid["x"] == pytest.approx(0.5)
    back = opt._cube.from_cube(opt._cube.to_cube(mid))
    assert back == mid


def test_unsupported_hyperparameters_and_bad_options_are_refused():
    space = ConfigurationSpace(space=[Categorical("kind", ["a", "b"])])
    with pytest.raises(OptimizerError, match="unsupported hyperparameter 'kind'"):
        Spearmint(space)
    with pytest.raises(OptimizerError, match="n_initial must be an int >= 1"):
        Spearmint(Branin().configuration_space(), n_initial=0)


def test_the_hyperparameter_chain_continues_from_one_ask_to_the_next():
    bench = Branin()
    opt = Spearmint(bench.configuration_space(), seed=0, n_initial=4, burn_in=50,
                    later_burn_in=0, n_samples=2, **FAST)  # fmt: skip
    for _ in range(5):  # the initial design, then the first fit
        trial = opt.ask()
        opt.tell(trial, bench.evaluate(trial.config).loss)
    first = opt.last_fit["n_evaluations"]
    assert np.array_equal(opt._theta, opt.last_fit["samples"][-1])  # the state is kept
    opt.ask()
    assert opt.last_fit["n_evaluations"] < first / 10  # no second burn-in of 50 sweeps
