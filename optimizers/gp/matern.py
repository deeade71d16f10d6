"""The Matern 5/2 ARD kernel, Spearmint's default covariance (Snoek et al. 2012, Eq. 5;
Rasmussen and Williams 2006, Eq. 4.17):

    k(x, x') = a * (1 + sqrt(5 r^2) + 5/3 r^2) * exp(-sqrt(5 r^2)),
    r^2 = sum_k (x_k - x'_k)^2 / l_k^2,

with amplitude ``a`` and one length scale ``l_k`` per input dimension. Twice
differentiable, so EI built on it can be refined with gradients. Everything works on the
squared scaled distance ``r^2``, which callers cache and update cheaply.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "matern52",
    "matern52_grad_factor",
    "matern52_kernel",
    "matern52_kernel_grad",
    "scaled_sq_dist",
]


def scaled_sq_dist(a: np.ndarray, b: np.ndarray, lengthscales: np.ndarray) -> np.ndarray:
    """``r^2`` between the rows of ``a`` (m, d) and ``b`` (n, d): an (m, n) array, by the
    expansion |a|^2 + |b|^2 - 2 a.b (one matrix product), clipped at 0 against round-off."""
    a = a / lengthscales
    b = b / lengthscales
    r2 = a @ (-2.0 * b.T)
    r2 += np.einsum("ij,ij->i", a, a)[:, None]
    r2 += np.einsum("ij,ij->i", b, b)[None, :]
    return np.maximum(r2, 0.0, out=r2)


def matern52(r2: np.ndarray) -> np.ndarray:
    """The correlation (kernel / amplitude) at squared scaled distance ``r2``."""
    r = np.sqrt(5.0 * r2)
    k = r * (1.0 / 3.0)
    k += 1.0
    k *= r
    k += 1.0  # 1 + r + r^2 / 3, with r = sqrt(5 r^2)
    np.negative(r, out=r)
    np.exp(r, out=r)
    k *= r
    return k


def matern52_grad_factor(r2: np.ndarray) -> np.ndarray:
    """g(r^2) with d k(x, x') / d x_k = a * g * (x_k - x'_k) / l_k^2, i.e.
    g = -(5/3) (1 + sqrt(5 r^2)) exp(-sqrt(5 r^2)); finite at r = 0 (the kernel is smooth)."""
    r = np.sqrt(5.0 * r2)
    g = r + 1.0
    g *= -5.0 / 3.0
    np.negative(r, out=r)
    np.exp(r, out=r)
    g *= r
    return g


def matern52_kernel(
    a: np.ndarray, b: np.ndarray, lengthscales: np.ndarray, amplitude: float
) -> np.ndarray:
    """The (m, n) covariance matrix between the rows of ``a`` and ``b``."""
    return amplitude * matern52(scaled_sq_dist(a, b, lengthscales))


def matern52_kernel_grad(
    a: np.ndarray, b: np.ndarray, lengthscales: np.ndarray, amplitude: float
) -> np.ndarray:
    """d k(a_i, b_j) / d a_i as an (m, n, d) array."""
    g = amplitude * matern52_grad_factor(scaled_sq_dist(a, b, lengthscales))
    diff = (a[:, None, :] - b[None, :, :]) / lengthscales**2
    return g[:, :, None] * diff
