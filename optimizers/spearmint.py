"""A Spearmint-like optimizer: GP expected improvement with the GP hyperparameters
integrated out by slice sampling (Snoek, Larochelle and Adams 2012, "Practical Bayesian
Optimization of Machine Learning Algorithms"), re-implemented from the paper with numpy
and scipy. ``spearmint-ucb`` averages the lower confidence bound instead of EI.

Each ask, once the initial design is told:

1. Inputs are mapped to the unit cube (log scale for log hyperparameters; integers get
   equal-width cells and are rounded on the way back) and the losses standardised
   (:mod:`optimizers.exploration`).
2. The hyperparameter chain (:class:`optimizers.gp.HyperPosterior`) is continued from its
   last state: ``burn_in`` (100) sweeps of a coordinate-wise slice sampler on the first
   fit, ``later_burn_in`` (5) on later ones, then ``n_samples`` (10) samples, one a sweep.
3. The integrated acquisition (the mean over the samples) is scored on a fresh scrambled
   Sobol grid of ``grid_size`` points plus ``n_local`` Gaussian perturbations (std
   ``local_std``) of the best observed point; the best ``n_refine`` are refined together
   by L-BFGS-B inside the cube with analytic gradients; the best point found is suggested.

Why these sampler settings. A sweep at 24-D with 200 points is about 140 likelihood
evaluations, each an n x n Cholesky (0.25 ms). With 5 + 10 sweeps an ask took about
1.4 s on the 2-core machine, with 10 + 10 about 1.7 s (target: 2 s); the chain's lag-1
autocorrelation is about 0.5 a sweep, so 5 sweeps already move away from the previous
ask's samples. The intervals step out up to ``max_steps_out`` (Neal's m, 50) times: the
posterior often has a "smooth function, large noise" mode and a "short length scales,
little noise" one, and only long stepped-out intervals cross between them. On Hartmann-6
(60 evaluations, 5 seeds, one run each) the mean best was -2.33 with m = 1, -2.99 with
m = 5, -3.23 with m = 10 and -3.28 with m = 50.

Initial design: the first ``n_initial`` asks (default 10, as the other plugins) are
points of a scrambled Sobol sequence; the design continues while fewer than two losses
are known. (A crash arrives as an ordinary loss, by the runner's rule: ``Optimizer.tell``.)

Determinism: design, chain and search draw from three generators spawned from ``seed``;
nothing global is used, so one seed gives one trial sequence.

Threads: the model-based step runs with the BLAS libraries limited to ``blas_threads``
threads (default 1, through threadpoolctl, restored afterwards; None leaves them alone).
Its linear algebra is many small (n x n, n ~ 200) factorisations, for which OpenBLAS's
idle threads only compete with the main thread: on a 2-core machine an ask took 11 s with
two threads and 1.8 s with one. The study runner's children run single-threaded anyway.
"""

from __future__ import annotations

import contextlib
import functools
import math

import numpy as np
from ConfigSpace.hyperparameters import FloatHyperparameter, IntegerHyperparameter
from scipy.optimize import minimize
from scipy.stats import qmc

from optimizers.base import Optimizer, OptimizerError, Trial
from optimizers.exploration import KAPPA, standardised_targets
from optimizers.gp import (
    GPPosterior,
    HyperPosterior,
    expected_improvement,
    lower_confidence_bound,
    slice_sample,
)
from optimizers.registry import register

__all__ = ["Spearmint", "SpearmintUCB"]

_MIN_VAR = 1e-12  # floor on the predictive variance (standardised units)


@functools.cache
def _threadpool_controller():
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # threadpoolctl comes with scikit-learn; without it, no limit
        return None
    return ThreadpoolController()


def _blas_threads(n: int | None):
    """A context limiting BLAS to ``n`` threads (a no-op for None or no threadpoolctl)."""
    controller = _threadpool_controller() if n is not None else None
    if controller is None:
        return contextlib.nullcontext()
    return controller.limit(limits=n, user_api="blas")


class _CubeMap:
    """Between configurations and the unit cube, one coordinate per hyperparameter."""

    def __init__(self, space):
        self.names = list(space.keys())
        self.lo, self.hi, self.log, self.integer = [], [], [], []
        for name in self.names:
            h = space[name]
            if isinstance(h, IntegerHyperparameter):
                lo, hi, integer = h.lower - 0.5, h.upper + 0.5, True  # equal cells
            elif isinstance(h, FloatHyperparameter):
                lo, hi, integer = h.lower, h.upper, False
            else:
                raise OptimizerError(
                    f"spearmint: unsupported hyperparameter {name!r} ({type(h).__name__}); "
                    "only floats and integers"
                )
            self.log.append(bool(h.log))
            self.lo.append(math.log(lo) if h.log else lo)
            self.hi.append(math.log(hi) if h.log else hi)
            self.integer.append(integer)
        self.space = space

    @property
    def dim(self) -> int:
        return len(self.names)

    def to_cube(self, config: dict) -> np.ndarray:
        u = np.empty(self.dim)
        for i, name in enumerate(self.names):
            v = float(config[name])
            t = math.log(v) if self.log[i] else v
            u[i] = (t - self.lo[i]) / (self.hi[i] - self.lo[i])
        return u

    def from_cube(self, u: np.ndarray) -> dict:
        config = {}
        for i, name in enumerate(self.names):
            t = self.lo[i] + float(np.clip(u[i], 0.0, 1.0)) * (self.hi[i] - self.lo[i])
            v = math.exp(t) if self.log[i] else t
            h = self.space[name]
            if self.integer[i]:
                config[name] = int(min(max(math.floor(v + 0.5), h.lower), h.upper))
            else:
                config[name] = float(min(max(v, h.lower), h.upper))
        return config


@register("spearmint")
class Spearmint(Optimizer):
    """GP-EI with slice-sampled hyperparameters (see the module docstring)."""

    name = "spearmint"
    primary_import = "scipy"

    def __init__(
        self,
        space,
        instances=("default",),
        seed=0,
        n_initial=10,
        grid_size=20000,
        n_samples=10,
        burn_in=100,
        later_burn_in=5,
        n_refine=20,
        n_local=100,
        local_std=0.05,
        max_steps_out=50,
        blas_threads=1,
        **options,
    ):
        super().__init__(space, instances, seed, **options)
        for key, value, least in [
            ("n_initial", n_initial, 1),
            ("grid_size", grid_size, 1),
            ("n_samples", n_samples, 1),
            ("burn_in", burn_in, 0),
            ("later_burn_in", later_burn_in, 0),
            ("n_refine", n_refine, 0),
            ("n_local", n_local, 0),
            ("max_steps_out", max_steps_out, 1),
        ]:
            if not isinstance(value, int) or value < least:
                raise OptimizerError(f"{self.name}: {key} must be an int >= {least}, got {value!r}")
        if blas_threads is not None and (not isinstance(blas_threads, int) or blas_threads < 1):
            raise OptimizerError(f"{self.name}: blas_threads must be None or an int >= 1")
        if not local_std > 0:
            raise OptimizerError(f"{self.name}: local_std must be positive, got {local_std!r}")
        if list(space.conditions) or list(space.forbidden_clauses):
            raise OptimizerError(f"{self.name}: conditions and forbidden clauses are unsupported")
        self.n_initial = n_initial
        self.grid_size = grid_size
        self.n_samples = n_samples
        self.burn_in = burn_in
        self.later_burn_in = later_burn_in
        self.n_refine = n_refine
        self.n_local = n_local
        self.local_std = local_std
        self.max_steps_out = max_steps_out
        self.blas_threads = blas_threads
        self._cube = _CubeMap(space)
        design, chain, search = np.random.SeedSequence(seed).spawn(3)
        self._design_rng = np.random.default_rng(design)
        self._chain_rng = np.random.default_rng(chain)
        self._search_rng = np.random.default_rng(search)
        self._design = np.empty((0, self._cube.dim))
        self._n_design = 0
        self._X: list[np.ndarray] = []
        self._losses: list[float] = []
        self._theta = None  # the hyperparameter chain's state
        self.last_fit: dict = {}  # diagnostics of the last model-based ask

    # ----- hooks --------------------------------------------------------------------------
    def _ask(self, trial_id):
        if self._n_design < self.n_initial or len(self._losses) < 2:
            u = self._next_design_point()
        else:
            with _blas_threads(self.blas_threads):
                u = self._suggest()
        return Trial(trial_id, self._cube.from_cube(u))

    def _tell(self, trial, loss, info):
        self._X.append(self._cube.to_cube(trial.config))
        self._losses.append(float(loss))

    # ----- initial design -----------------------------------------------------------------
    def _next_design_point(self) -> np.ndarray:
        if self._n_design == len(self._design):  # draw the next power-of-two block
            m = max(1, math.ceil(math.log2(max(self.n_initial, 2 * len(self._design), 1))))
            sobol = qmc.Sobol(self._cube.dim, scramble=True, rng=self._design_rng)
            self._design = np.vstack([self._design, sobol.random_base2(m)])
        u = self._design[self._n_design]
        self._n_design += 1
        return u

    # ----- the model-based step -----------------------------------------------------------
    def _suggest(self) -> np.ndarray:
        X = np.array(self._X)
        y = standardised_targets(self._losses)
        gp = self._sample_hypers(X, y)
        y_best = float(y.min())

        d = X.shape[1]
        sobol = qmc.Sobol(d, scramble=True, rng=self._search_rng)
        grid = sobol.random_base2(max(0, math.ceil(math.log2(self.grid_size))))[: self.grid_size]
        x_best = X[int(np.argmin(y))]
        local = x_best + self.local_std * self._search_rng.standard_normal((self.n_local, d))
        candidates = np.vstack([grid, np.clip(local, 0.0, 1.0)])
        mu, var = gp.predict(candidates)
        scores = self._score(mu, var, y_best)

        order = np.argsort(scores, kind="stable")
        best_u, best_score = candidates[order[0]], scores[order[0]]
        if self.n_refine > 0:
            starts = candidates[order[: self.n_refine]]
            refined, refined_scores = self._refine(gp, starts, y_best)
            i = int(np.argmin(refined_scores))
            if refined_scores[i] < best_score:
                best_u, best_score = refined[i], refined_scores[i]
        self.last_fit["best_score"] = float(best_score)
        return best_u

    def _sample_hypers(self, X, y) -> GPPosterior:
        post = HyperPosterior(X, y)
        first = self._theta is None
        theta = post.initial() if first else post.project(self._theta)
        logp = post(theta)
        if not np.isfinite(logp):  # the new data can make the old state singular: more noise
            for _ in range(30):
                theta[-2] = min(theta[-2] + 1.0, math.log(post.noise_bounds[1]))
                logp = post(theta)
                if np.isfinite(logp):
                    break
            else:
                theta = post.initial()
                logp = post(theta)
        result = slice_sample(
            post,
            theta,
            self._chain_rng,
            self.n_samples,
            widths=post.widths(),
            burn_in=self.burn_in if first else self.later_burn_in,
            max_steps_out=self.max_steps_out,
            log_density_x0=logp,
        )
        self._theta = result.x
        self.last_fit = {"n_evaluations": result.n_evaluations, "samples": result.samples}
        return GPPosterior(X, y, result.samples)

    def _acquisition(self, mu, sigma, y_best, grad=False):
        """Per-sample acquisition to be minimised: -EI here (and its derivatives)."""
        if not grad:
            return -expected_improvement(mu, sigma, y_best)
        ei, d_mu, d_sigma = expected_improvement(mu, sigma, y_best, grad=True)
        return -ei, -d_mu, -d_sigma

    def _score(self, mu, var, y_best) -> np.ndarray:
        """The integrated acquisition: mean over samples (axis 0) of the per-sample one."""
        sigma = np.sqrt(np.maximum(var, _MIN_VAR))
        return self._acquisition(mu, sigma, y_best).mean(axis=0)

    def _refine(self, gp, starts, y_best):
        """L-BFGS-B on all starts at once: the objective is the sum of their integrated
        acquisitions, which separates, so each start follows its own gradient."""
        k, d = starts.shape
        S = len(gp)

        def objective(flat):
            x = flat.reshape(k, d)
            mu, var, dmu, dvar = gp.predict_with_grad(x)
            sigma = np.sqrt(np.maximum(var, _MIN_VAR))
            a, da_dmu, da_dsigma = self._acquisition(mu, sigma, y_best, grad=True)
            dsigma = np.where((var > _MIN_VAR)[..., None], dvar / (2.0 * sigma[..., None]), 0.0)
            grad = (da_dmu[..., None] * dmu + da_dsigma[..., None] * dsigma).sum(axis=0) / S
            return float(a.sum() / S), grad.ravel()

        res = minimize(
            objective,
            starts.ravel(),
            jac=True,
            method="L-BFGS-B",
            bounds=[(0.0, 1.0)] * (k * d),
            options={"maxiter": 100},
        )
        refined = np.clip(res.x.reshape(k, d), 0.0, 1.0)
        mu, var = gp.predict(refined)
        return refined, self._score(mu, var, y_best)


@register("spearmint-ucb")
class SpearmintUCB(Spearmint):
    """The same, minimising the integrated lower confidence bound mu - kappa * sigma
    (``kappa``: every UCB variant's, :mod:`optimizers.exploration`)."""

    name = "spearmint-ucb"

    def __init__(self, space, instances=("default",), seed=0, kappa=KAPPA, **options):
        if not kappa >= 0:
            raise OptimizerError(f"spearmint-ucb: kappa must be >= 0, got {kappa!r}")
        self.kappa = float(kappa)
        super().__init__(space, instances, seed, **options)

    def _acquisition(self, mu, sigma, y_best, grad=False):
        return lower_confidence_bound(mu, sigma, self.kappa, grad=grad)
