"""The GP of Snoek et al. (2012, Sec. 3): a constant mean, a Matern 5/2 ARD kernel and
Gaussian noise on inputs in the unit cube and standardised targets, with the
hyperparameters integrated out by sampling rather than fixed at a point estimate.

Hyperparameters, in the coordinates the slice sampler moves in,

    theta = [log l_1, ..., log l_d, log a, log v, m]

(length scales, amplitude, noise variance, constant mean). Priors, with the Jacobian of the
log transform included, so that they are the priors on l, a and v themselves:

* l_k: top-hat on (0, 10] (the chain is kept above 1e-3 for numerical safety; the prior
  mass below is 1e-4);
* a: log-normal, log a ~ N(0, 1) (the targets have unit variance);
* v: horseshoe with scale 0.1, approximated by log p(v) = log log(1 + 3 (0.1 / v)^2)
  (between the bounds of Carvalho, Polson and Scott 2010, Thm. 1), kept in [1e-6, 10];
* m: top-hat on the range of the targets.

:class:`HyperPosterior` is log p(theta | X, y) up to a constant (marginal likelihood,
Rasmussen and Williams 2006, Eq. 2.30, plus the priors); :class:`GPPosterior` is the
predictive mean and variance of the latent function under each of a set of samples
(Rasmussen and Williams 2006, Eqs. 2.25-2.26 with a constant mean).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import blas, lapack

from optimizers.gp.matern import matern52, matern52_grad_factor

__all__ = ["GPPosterior", "HyperPosterior", "Hypers"]

LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True)
class Hypers:
    """One hyperparameter sample in natural units."""

    lengthscales: np.ndarray
    amplitude: float
    noise: float
    mean: float


def unpack(theta: np.ndarray) -> Hypers:
    d = theta.size - 3
    return Hypers(np.exp(theta[:d]), math.exp(theta[d]), math.exp(theta[d + 1]), theta[d + 2])


def _cholesky(K: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factor of the symmetric ``K`` (overwritten), or None if not positive
    definite in floating point. ``K.T`` is the same matrix in Fortran order, so LAPACK
    works in place; the upper triangle is left as garbage and never read."""
    L, info = lapack.dpotrf(K.T, lower=1, clean=0, overwrite_a=1)
    return L if info == 0 else None


class HyperPosterior:
    """log p(theta | X, y) + const for the GP hyperparameters (see the module docstring).

    Each call is one n x n Cholesky. A call that changes one length scale from the last
    call (what a coordinate-wise slice sampler does) updates the scaled distances with one
    dimension's differences instead of all d (from scratch every ``_max_increments``
    updates, against drift); a change of amplitude or noise reuses the correlation matrix;
    a change of the mean alone reuses the Cholesky.
    """

    lengthscale_bounds = (1e-3, 10.0)
    log_amplitude_prior = (0.0, 1.0)  # mean and std of log a
    noise_scale = 0.1  # horseshoe scale on the noise variance
    noise_bounds = (1e-6, 10.0)
    _max_increments = 20  # then recompute the distances from scratch (bounds round-off)

    def __init__(self, X: np.ndarray, y: np.ndarray):
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float)
        if X.ndim != 2 or y.shape != (X.shape[0],) or not np.all(np.isfinite(y)):
            raise ValueError("need X of shape (n, d) and n finite targets")
        self.X, self.y = X, y
        self.n, self.d = X.shape
        self.mean_bounds = (float(y.min()), float(y.max()))
        # Only one triangle of K is built (LAPACK reads no more): the pairs i >= j, stored
        # at K[j, i] of a C-order array, so that its Fortran-order view K.T is lower.
        rows, cols = np.tril_indices(self.n)
        self._tri_flat = cols * self.n + rows
        diff = X[rows] - X[cols]
        self._sq_diff = np.ascontiguousarray((diff * diff).T)  # (d, pairs), per dimension
        self._log_ls_bounds = np.log(self.lengthscale_bounds)
        self._log_noise_bounds = np.log(self.noise_bounds)
        # caches, keyed on the last call
        self._inv_ls2 = None
        self._r2 = None
        self._n_inc = 0
        self._corr = None
        self._chol_key = None
        self._chol = None
        self._half_logdet = 0.0

    @property
    def dim(self) -> int:
        return self.d + 3

    def widths(self) -> np.ndarray:
        """Initial slice widths (Neal's w): a factor e for length scales and amplitude, e^2
        for the noise, the targets' range (at most 1 standardised unit) for the mean."""
        span = self.mean_bounds[1] - self.mean_bounds[0]
        return np.r_[np.ones(self.d), 1.0, 2.0, min(1.0, max(span, 1e-3))]

    def initial(self) -> np.ndarray:
        """A start for a new chain: unit length scales and amplitude, small noise, the mean
        in the middle of the targets' range."""
        return np.r_[np.zeros(self.d), 0.0, math.log(1e-3), 0.5 * sum(self.mean_bounds)]

    def project(self, theta: np.ndarray) -> np.ndarray:
        """``theta`` moved into the support (the mean's range changes with the data)."""
        theta = np.array(theta, dtype=float)
        d = self.d
        theta[:d] = np.clip(theta[:d], *self._log_ls_bounds)
        theta[d + 1] = np.clip(theta[d + 1], *self._log_noise_bounds)
        lo, hi = self.mean_bounds
        theta[d + 2] = np.clip(theta[d + 2], lo, hi)
        return theta

    def log_prior(self, theta: np.ndarray) -> float:
        d = self.d
        log_ls, log_a, log_v, m = theta[:d], theta[d], theta[d + 1], theta[d + 2]
        lo, hi = self._log_ls_bounds
        if log_ls.min() < lo or log_ls.max() > hi:
            return -math.inf
        lo, hi = self._log_noise_bounds
        if not lo <= log_v <= hi or not self.mean_bounds[0] <= m <= self.mean_bounds[1]:
            return -math.inf
        mu, sd = self.log_amplitude_prior
        v = math.exp(log_v)
        return (
            float(log_ls.sum())  # top-hat on l: density of log l is proportional to l
            - 0.5 * ((log_a - mu) / sd) ** 2
            + math.log(math.log1p(3.0 * (self.noise_scale / v) ** 2))
            + log_v  # Jacobian of v = exp(log v)
        )

    def __call__(self, theta: np.ndarray) -> float:
        lp = self.log_prior(theta)
        if lp == -math.inf:
            return lp
        return lp + self.log_likelihood(theta)

    def log_likelihood(self, theta: np.ndarray) -> float:
        """log N(y | m 1, a C + v I), Rasmussen and Williams (2006), Eq. 2.30."""
        d = self.d
        if not self._factor(np.exp(-2.0 * theta[:d]), math.exp(theta[d]), math.exp(theta[d + 1])):
            return -math.inf
        resid = self.y - theta[d + 2]
        z, _ = lapack.dtrtrs(self._chol, resid, lower=1)
        return -0.5 * float(z @ z) - self._half_logdet - 0.5 * self.n * LOG_2PI

    def _factor(self, inv_ls2, amplitude, noise) -> bool:
        """Bring the cached Cholesky of a C + v I up to date; False if not positive definite."""
        if self._inv_ls2 is None or not np.array_equal(inv_ls2, self._inv_ls2):
            changed = np.flatnonzero(inv_ls2 != self._inv_ls2) if self._inv_ls2 is not None else []
            if len(changed) == 1 and self._n_inc < self._max_increments:
                k = changed[0]
                self._r2 += (inv_ls2[k] - self._inv_ls2[k]) * self._sq_diff[k]
                self._n_inc += 1
            else:
                self._r2 = inv_ls2 @ self._sq_diff
                self._n_inc = 0
            self._inv_ls2 = inv_ls2.copy()
            self._corr = matern52(self._r2)
            self._chol_key = None
        key = (amplitude, noise)
        if key != self._chol_key:
            K = np.empty((self.n, self.n))
            K.ravel()[self._tri_flat] = amplitude * self._corr
            K.ravel()[:: self.n + 1] += noise
            self._chol = _cholesky(K)
            self._chol_key = key
            if self._chol is not None:
                self._half_logdet = float(np.log(np.diagonal(self._chol)).sum())
        return self._chol is not None


class GPPosterior:
    """The predictive distribution of the latent function under S hyperparameter samples.

    Per sample s: mu_s(x) = m_s + k_s(x)^T K_s^-1 (y - m_s) and
    var_s(x) = a_s - |L_s^-1 k_s(x)|^2, with K_s = a_s C_s + v_s I = L_s L_s^T. A batch of
    points costs one matrix product for the distances and one triangular product (BLAS
    trmm, half the work of a general product) for the variances; the amplitude is folded
    into the stored vectors and matrices.
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, thetas: np.ndarray):
        self.X = np.asarray(X, dtype=float)
        self.y = np.asarray(y, dtype=float)
        thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
        n, d = self.X.shape
        self.samples = [unpack(t) for t in thetas]
        self._ls = np.array([h.lengthscales for h in self.samples])
        self._means = np.array([h.mean for h in self.samples])
        self._amps = np.array([h.amplitude for h in self.samples])
        # r^2(q, x_j) = [-2 x_j/l, 1, |x_j/l|^2] . [q/l, |q/l|^2, 1]: one product per batch
        self._dist_left = []  # (n, d + 2) per sample
        self._a_alpha = []  # a K^-1 (y - m)
        self._a_inv_chol_t = []  # a L^-T, upper triangular, Fortran order for trmm
        self._inv_chol = []  # L^-1, for the gradient of the variance
        diff = self.X[:, None, :] - self.X[None, :, :]
        sq_diff = (diff * diff).reshape(n * n, d)
        for h in self.samples:
            r2 = (sq_diff @ h.lengthscales**-2.0).reshape(n, n)  # exact, as in HyperPosterior
            L = None
            jitter = 0.0
            while L is None:  # jitter only as a last resort against round-off
                K = h.amplitude * matern52(r2)
                K.flat[:: n + 1] += h.noise + jitter
                L = _cholesky(K)
                jitter = max(10.0 * jitter, 1e-10 * h.amplitude)
            Li = np.tril(lapack.dtrtri(L, lower=1)[0])
            Xs = self.X / h.lengthscales
            self._dist_left.append(np.column_stack([-2.0 * Xs, np.ones(n), (Xs * Xs).sum(1)]))
            self._inv_chol.append(Li)
            self._a_inv_chol_t.append(np.asfortranarray(h.amplitude * Li.T))
            self._a_alpha.append(h.amplitude * (Li.T @ (Li @ (self.y - h.mean))))

    def __len__(self) -> int:
        return len(self.samples)

    def _corr(self, Xq: np.ndarray, s: int) -> np.ndarray:
        """r^2 and the correlations between ``Xq`` (m, d) and the data for sample s, each
        (m, n) in Fortran order (what trmm wants)."""
        Qs = Xq.T / self._ls[s][:, None]
        right = np.empty((Qs.shape[0] + 2, Qs.shape[1]))
        right[:-2] = Qs
        right[-2] = np.einsum("ij,ij->j", Qs, Qs)
        right[-1] = 1.0
        r2 = (self._dist_left[s] @ right).T
        np.maximum(r2, 0.0, out=r2)
        return r2, matern52(r2)

    def predict(self, Xq: np.ndarray, chunk: int = 500) -> tuple[np.ndarray, np.ndarray]:
        """Mean and variance, each (S, m), of the latent function at the rows of ``Xq``."""
        Xq = np.atleast_2d(np.asarray(Xq, dtype=float))
        S, m = len(self), Xq.shape[0]
        mu = np.empty((S, m))
        var = np.empty((S, m))
        for start in range(0, m, chunk):
            block = slice(start, min(start + chunk, m))
            for s in range(S):
                c = self._corr(Xq[block], s)[1]
                mu[s, block] = self._means[s] + c @ self._a_alpha[s]
                v = blas.dtrmm(1.0, self._a_inv_chol_t[s], c, side=1, lower=0, overwrite_b=1)
                var[s, block] = self._amps[s] - np.einsum("ij,ij->i", v, v)
        np.maximum(var, 0.0, out=var)
        return mu, var

    def predict_with_grad(self, Xq: np.ndarray):
        """Mean and variance (each (S, m)) and their gradients wrt the points (each
        (S, m, d)), for the small batches of local refinement."""
        Xq = np.atleast_2d(np.asarray(Xq, dtype=float))
        S, (m, d) = len(self), Xq.shape
        mu, var = np.empty((S, m)), np.empty((S, m))
        dmu, dvar = np.empty((S, m, d)), np.empty((S, m, d))
        for s in range(S):
            r2, c = self._corr(Xq, s)
            g = matern52_grad_factor(r2)  # dk_j/dx = a * g_j * (x - x_j) / l^2
            v = c @ self._a_inv_chol_t[s]  # (L^-1 k)^T per row
            kinv_k = v @ self._inv_chol[s]  # K^-1 k
            mu[s] = self._means[s] + c @ self._a_alpha[s]
            var[s] = self._amps[s] - np.einsum("ij,ij->i", v, v)
            # sum_j w_j (x - x_j) = x sum_j w_j - w @ X, for the mean and variance weights
            w = np.vstack([g * self._a_alpha[s], (-2.0 * self._amps[s]) * g * kinv_k])
            grads = (np.vstack([Xq, Xq]) * w.sum(axis=1)[:, None] - w @ self.X) / self._ls[s] ** 2
            dmu[s], dvar[s] = grads[:m], grads[m:]
        clipped = var <= 0.0
        var[clipped] = 0.0
        dvar[clipped] = 0.0
        return mu, var, dmu, dvar
