"""Univariate slice sampling with stepping out and shrinkage (Neal 2003, "Slice sampling",
Ann. Statist. 31(3), Sections 4.1-4.2, Figs. 3 and 5), applied to one coordinate at a time.

Why slice sampling: it needs no step size tuned to the target (the interval grows by
stepping out and shrinks on rejection), only the density up to a constant, and leaves the
target invariant for any initial width. Snoek et al. (2012, Sec. 3.2) use it to integrate
out the GP hyperparameters.

One *sweep* updates every coordinate once, in order; one sample is recorded per ``thin``
sweeps after ``burn_in`` sweeps. The caller keeps the returned state to continue the chain.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["SliceResult", "slice_sample"]


@dataclass(frozen=True)
class SliceResult:
    samples: np.ndarray  # (n_samples, dim)
    x: np.ndarray  # the chain's last state (== samples[-1] when n_samples > 0)
    log_density: float  # log_density(x), to continue the chain without recomputing it
    n_evaluations: int  # calls of log_density


def slice_sample(
    log_density: Callable[[np.ndarray], float],
    x0,
    rng: np.random.Generator,
    n_samples: int,
    widths=1.0,
    burn_in: int = 0,
    thin: int = 1,
    max_steps_out: int = 50,
    log_density_x0: float | None = None,
) -> SliceResult:
    """Draw ``n_samples`` from the density proportional to ``exp(log_density)``.

    ``widths`` (a scalar or one per coordinate) is the initial interval width ``w`` of
    Neal's stepping-out procedure, ideally about the spread of the target along that
    coordinate; ``max_steps_out`` is his ``m``. ``log_density`` may return ``-inf`` outside
    the support; ``x0`` must lie inside it.
    """
    x = np.array(x0, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x0 must be a vector, got shape {x.shape}")
    w = np.broadcast_to(np.asarray(widths, dtype=float), x.shape)
    if not np.all(w > 0):
        raise ValueError("slice widths must be positive")
    if n_samples < 0 or burn_in < 0 or thin < 1:
        raise ValueError("need n_samples >= 0, burn_in >= 0 and thin >= 1")
    n_eval = 0

    def f(z):
        nonlocal n_eval
        n_eval += 1
        return float(log_density(z))

    logp = f(x) if log_density_x0 is None else float(log_density_x0)
    if not np.isfinite(logp):
        raise ValueError("slice sampling must start where the density is positive")

    samples = np.empty((n_samples, x.size))
    for sweep in range(burn_in + n_samples * thin):
        for i in range(x.size):
            x, logp = _update_coordinate(f, x, logp, i, w[i], max_steps_out, rng)
        kept = sweep - burn_in
        if kept >= 0 and (kept + 1) % thin == 0:
            samples[kept // thin] = x
    return SliceResult(samples, x, logp, n_eval)


def _update_coordinate(f, x, logp, i, w, m, rng):
    """One univariate slice-sampling update of coordinate ``i`` (Neal 2003, Figs. 3, 5)."""
    level = logp - rng.exponential()  # log(u * p(x)), u ~ U(0, 1)
    x0 = x[i]
    z = x.copy()

    def at(v):
        z[i] = v
        return f(z)

    left = x0 - w * rng.uniform()
    right = left + w
    j = int(np.floor(m * rng.uniform()))
    k = m - 1 - j
    while j > 0 and at(left) > level:  # stepping out (Fig. 3)
        left -= w
        j -= 1
    while k > 0 and at(right) > level:
        right += w
        k -= 1
    while right - left > 1e-12 * (1.0 + abs(x0)):  # shrinkage (Fig. 5)
        v = left + (right - left) * rng.uniform()
        logp_v = at(v)
        if logp_v > level:
            return z, logp_v
        if v < x0:
            left = v
        else:
            right = v
    # The interval shrinks onto x0, which is inside the slice, so this point is reached
    # only if round-off in log_density puts x0 itself below the level: stay put.
    return x, logp
