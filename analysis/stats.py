"""Statistics behind Fig. 2 and Table I: quantiles of incumbent curves on a common budget
grid, Welch's t-test, Holm's correction, significance of the best optimizer over the
budget, mean ranks and the bold/underline marking of Table I.

Conventions shared by every function here:

* A run without an incumbent yet at some budget contributes NaN there (``Curve.at``).
* A per-optimizer statistic (quantile, mean) at a grid point needs at least half of that
  optimizer's runs to have an incumbent; otherwise it is NaN, so the early part of a curve
  is not drawn from the one lucky run that finished its first evaluation first.
* Significance is the unpaired two-sided t-test in Welch's variant (no equal-variance
  assumption: the optimizers' spreads differ a lot), as in the paper's Table I. Fig. 2
  tests the best optimizer against each other one at every budget point; those k - 1
  tests are one family there, Holm-corrected (Table I stays uncorrected, as the paper's).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import stats as sps

from analysis.curves import Curve

__all__ = [
    "PAPER_ORDER",
    "REFERENCE_COLUMNS",
    "Significance",
    "TableI",
    "TableIRow",
    "below_reference_test",
    "budget_grid",
    "curve_values",
    "holm",
    "mark_table",
    "mean_curve",
    "mean_ranks",
    "order_optimizers",
    "quantile_curves",
    "significance_over_budget",
    "welch_test",
]

# Column order of the paper's Table I (SMAC, Spearmint, TPE), then this study's extras.
PAPER_ORDER = ("smac", "spearmint", "tpe", "skopt-gp", "random")
# Extra single-number columns of Table I, in the paper's order.
REFERENCE_COLUMNS = ("gr.truth", "manual")


def order_optimizers(names: Iterable[str], order: Sequence[str] | None = None) -> list[str]:
    """Unique ``names`` sorted by ``order`` (default: the paper's), unknown ones last in
    first-seen order, so tables and figures list optimizers the same way."""
    order = PAPER_ORDER if order is None else tuple(order)
    seen = list(dict.fromkeys(names))
    rank = {n: i for i, n in enumerate(order)}
    return sorted(seen, key=lambda n: (rank.get(n, len(rank)), seen.index(n)))


# ----- curves on a grid ------------------------------------------------------------------
def budget_grid(curves: Sequence[Curve], n: int = 200, log: bool = True) -> np.ndarray:
    """Common budgets from the smallest first-incumbent budget to the smallest run budget.

    The lower end is where the first run has anything to show; the upper end is where the
    shortest run stopped, so every run is defined over the grid's upper part and no
    statistic at the end is computed from a subset of runs that happened to run longer.
    Log-spaced by default (Fig. 2 has a log budget axis; improvements come early), linear
    with ``log=False`` or when the lower end is not positive.
    """
    started = [c for c in curves if len(c.spent)]
    if not started:
        raise ValueError("budget_grid: no curve has an incumbent")
    lo = min(float(c.spent[0]) for c in started)
    hi = min(float(c.budget) for c in curves)
    if not hi > lo:
        raise ValueError(
            f"budget_grid: the smallest run budget {hi} is not above the earliest "
            f"incumbent's budget {lo}"
        )
    if n < 2:
        raise ValueError(f"budget_grid: need at least 2 points, got {n}")
    if log and lo > 0:
        return np.geomspace(lo, hi, n)
    return np.linspace(lo, hi, n)


def curve_values(curves: Sequence[Curve], grid) -> np.ndarray:
    """(n_runs, n_grid) incumbent losses, NaN before a run's first incumbent (also for a
    run that never had one, which ``Curve.at`` cannot index)."""
    grid = np.asarray(grid, float)
    out = np.full((len(curves), grid.size), np.nan)
    for i, c in enumerate(curves):
        if len(c.spent):
            out[i] = c.at(grid)
    return out


def _enough(values: np.ndarray) -> np.ndarray:
    """Grid points where at least half of the runs (rows) have an incumbent."""
    return 2 * np.sum(~np.isnan(values), axis=0) >= values.shape[0]


def quantile_curves(curves: Sequence[Curve], grid, q: Sequence[float] = (0.25, 0.5, 0.75)):
    """(len(q), len(grid)) quantiles across the runs of one optimizer.

    Runs without an incumbent at a grid point are left out there; where fewer than half
    the runs have one the quantiles are NaN. Quantiles use numpy's default (linear
    interpolation between order statistics), so 4 runs give a median halfway between the
    middle two.
    """
    values = curve_values(curves, grid)
    out = np.full((len(q), values.shape[1]), np.nan)
    ok = _enough(values) if len(curves) else np.zeros(values.shape[1], bool)
    if ok.any():
        out[:, ok] = np.nanquantile(values[:, ok], q, axis=0)
    return out


def mean_curve(curves: Sequence[Curve], grid) -> np.ndarray:
    """Mean loss across runs at each grid point, with the same NaN rule as the quantiles."""
    values = curve_values(curves, grid)
    out = np.full(values.shape[1], np.nan)
    ok = _enough(values) if len(curves) else np.zeros(values.shape[1], bool)
    if ok.any():
        out[ok] = np.nanmean(values[:, ok], axis=0)
    return out


# ----- tests -----------------------------------------------------------------------------
def welch_test(a, b) -> float:
    """Two-sided p-value of the unpaired t-test in Welch's variant (unequal variances).

    NaNs are dropped. Fewer than 2 values on either side: NaN (no variance estimate).
    Both samples constant: 1.0 if they are equal (nothing to tell apart; scipy would give
    NaN), 0.0 if they differ (zero spread, different means: as separated as it gets).
    """
    a = np.asarray(a, float).ravel()
    b = np.asarray(b, float).ravel()
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if a.size < 2 or b.size < 2:
        return float("nan")
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        return 1.0 if a[0] == b[0] else 0.0
    return float(sps.ttest_ind(a, b, equal_var=False).pvalue)


def below_reference_test(a, reference: float) -> float:
    """One-sided p-value that the runs' mean lies below a fixed ``reference`` loss (a
    one-sample t-test: the first manual guess is one deterministic loss, not a sample).

    NaNs are dropped. Fewer than 2 values, or no reference: NaN. Constant runs: 0.0 if
    they lie below the reference, 1.0 if not (scipy would give NaN)."""
    a = np.asarray(a, float).ravel()
    a = a[~np.isnan(a)]
    if a.size < 2 or reference is None or not np.isfinite(reference):
        return float("nan")
    if np.ptp(a) == 0:
        return 0.0 if a[0] < reference else 1.0
    return float(sps.ttest_1samp(a, reference, alternative="less").pvalue)


def holm(pvalues) -> np.ndarray:
    """Holm's step-down adjusted p-values of one family of tests (same order as given).

    Sorted ascending, the i-th smallest of m p-values is multiplied by m - i + 1 (i from 1);
    each adjusted value is the running maximum of those products, capped at 1. Rejecting
    where the adjusted value is below alpha controls the family-wise error rate at alpha
    under any dependence between the tests. NaN p-values (tests not made) stay NaN and do
    not count in m.
    """
    p = np.asarray(pvalues, float).ravel()
    out = np.full(p.size, np.nan)
    made = np.flatnonzero(~np.isnan(p))
    if not made.size:
        return out
    order = made[np.argsort(p[made], kind="stable")]
    m = order.size
    scaled = p[order] * (m - np.arange(m))
    out[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return out


@dataclass
class Significance:
    """Which optimizer is best at each budget and where it beats each other one.

    ``best[i]`` is the optimizer with the lowest mean loss at ``grid[i]`` ("" where no
    optimizer has a mean). ``better[o][i]``: the best is significantly better than ``o``
    there (Welch p, Holm-corrected over the tests at that budget unless ``correction`` is
    "none", below alpha, and lower mean); always False for the best itself and where
    ``o`` has no mean (too few incumbents to compare). ``beats_all[i]``: better than every
    other optimizer at once.
    """

    grid: np.ndarray
    alpha: float
    optimizers: list[str]
    means: dict[str, np.ndarray]
    best: np.ndarray  # (n_grid,) object array of optimizer names
    better: dict[str, np.ndarray]
    pvalues: dict[str, np.ndarray]  # Welch p of best vs o (NaN where not tested)
    beats_all: np.ndarray
    correction: str = "holm"
    adjusted: dict[str, np.ndarray] = field(default_factory=dict)  # p as compared to alpha


def significance_over_budget(
    curves_by_optimizer: Mapping[str, Sequence[Curve]],
    grid,
    alpha: float = 0.05,
    correction: str = "holm",
) -> Significance:
    """At every grid point: the best optimizer (lowest mean) and, per other optimizer,
    whether the best is significantly better (Welch p < ``alpha``, best mean lower). The
    k - 1 tests at one grid point are a family: ``correction="holm"`` (default) adjusts
    their p-values with :func:`holm`, ``"none"`` compares them with alpha as they are."""
    if correction not in ("holm", "none"):
        raise ValueError(f"significance_over_budget: correction {correction!r}; 'holm' or 'none'")
    grid = np.asarray(grid, float)
    names = list(curves_by_optimizer)
    values = {o: curve_values(curves_by_optimizer[o], grid) for o in names}
    means = {o: mean_curve(curves_by_optimizer[o], grid) for o in names}
    stacked = np.array([means[o] for o in names]) if names else np.zeros((0, grid.size))
    defined = ~np.isnan(stacked)
    best = np.full(grid.size, "", dtype=object)
    any_defined = defined.any(axis=0)
    if any_defined.any():
        idx = np.argmin(np.where(defined, stacked, np.inf)[:, any_defined], axis=0)
        best[any_defined] = np.array(names, dtype=object)[idx]
    better = {o: np.zeros(grid.size, bool) for o in names}
    pvalues = {o: np.full(grid.size, np.nan) for o in names}
    adjusted = {o: np.full(grid.size, np.nan) for o in names}
    for i in np.flatnonzero(any_defined):
        b = best[i]
        for o in names:
            if o != b and not np.isnan(means[o][i]):
                pvalues[o][i] = welch_test(values[b][:, i], values[o][:, i])
        family = np.array([pvalues[o][i] for o in names])
        family = holm(family) if correction == "holm" else family
        for o, p in zip(names, family, strict=True):
            adjusted[o][i] = p
            better[o][i] = bool(p < alpha and means[b][i] < means[o][i])
    beats_all = np.zeros(grid.size, bool)
    if len(names) > 1:
        for i in np.flatnonzero(any_defined):
            beats_all[i] = all(better[o][i] for o in names if o != best[i])
    return Significance(
        grid, alpha, names, means, best, better, pvalues, beats_all, correction, adjusted
    )


def mean_ranks(curves_by_optimizer: Mapping[str, Sequence[Curve]], grid) -> dict[str, np.ndarray]:
    """Mean rank (1 = best) of each optimizer at each grid point, averaged over seeds.

    Only seed indices present for every optimizer are used, so each ranking compares runs
    of equal standing (same seed index). Ties get the average rank (scipy's rankdata). A
    run without an incumbent yet counts as worse than any loss (ties with the others that
    have none).
    """
    grid = np.asarray(grid, float)
    names = list(curves_by_optimizer)
    by_seed: dict[str, dict[int, Curve]] = {}
    for o in names:
        seeds: dict[int, Curve] = {}
        for c in curves_by_optimizer[o]:
            if c.seed in seeds:
                raise ValueError(f"mean_ranks: optimizer {o!r} has seed index {c.seed} twice")
            seeds[c.seed] = c
        by_seed[o] = seeds
    common = sorted(set.intersection(*(set(s) for s in by_seed.values()))) if names else []
    if not common:
        raise ValueError("mean_ranks: no seed index is present for every optimizer")
    total = np.zeros((len(names), grid.size))
    for seed in common:
        losses = curve_values([by_seed[o][seed] for o in names], grid)
        losses = np.where(np.isnan(losses), np.inf, losses)
        total += sps.rankdata(losses, axis=0)
    return {o: total[k] / len(common) for k, o in enumerate(names)}


# ----- Table I ---------------------------------------------------------------------------
@dataclass
class TableIRow:
    """One dataset of Table I. ``tied[o]``: not significantly different from the best
    (underlined); the best itself is bold and not tied. ``pvalues[o]`` is Welch's p vs the
    best (NaN for the best and for missing cells). ``below_manual[o]``: the one-sided p
    that o's runs end below the first manual guess's loss (:func:`below_reference_test`;
    NaN without a guess)."""

    dataset: str
    means: dict[str, float]
    n_runs: dict[str, int]
    best: str | None
    pvalues: dict[str, float]
    tied: dict[str, bool]
    references: dict[str, float | None]
    n_recordings: int | None = None
    below_manual: dict[str, float] = field(default_factory=dict)


@dataclass
class TableI:
    """Table I: mean final loss per dataset (row) and optimizer (column), marked."""

    rows: list[TableIRow]
    optimizers: list[str]
    reference_columns: tuple[str, ...] = REFERENCE_COLUMNS
    alpha: float = 0.05

    def run_counts(self) -> list[int]:
        """Distinct numbers of runs behind the cells (for the caption's "across N runs")."""
        return sorted({n for r in self.rows for n in r.n_runs.values() if n > 0})


def mark_table(
    final: Mapping[str, Mapping[str, Sequence[float]]],
    alpha: float = 0.05,
    *,
    optimizers: Sequence[str] | None = None,
    references: Mapping[str, Mapping[str, float | None]] | None = None,
    n_recordings: Mapping[str, int] | None = None,
    reference_columns: Sequence[str] = REFERENCE_COLUMNS,
) -> TableI:
    """Table I from ``final[dataset][optimizer]`` = final losses of the runs.

    Per row: the mean per optimizer, the best (lowest mean) in bold, and underlined every
    other cell whose runs are not significantly different from the best's (Welch p >=
    ``alpha``; also when p is NaN because a side has fewer than 2 runs: no evidence of a
    difference). ``optimizers`` fixes the column order (default: the paper's order, then
    the others); ``references[dataset][column]`` fills the single-number columns
    (``gr.truth``, ``manual``), missing ones are None and print as "-". Where a row has a
    manual guess, each optimizer's runs are also tested for ending below it
    (``below_manual``; the paper's claim that the optimizers beat the guess).
    """
    names = (
        list(optimizers)
        if optimizers is not None
        else order_optimizers(o for row in final.values() for o in row)
    )
    references = references or {}
    n_recordings = n_recordings or {}
    rows = []
    for dataset, by_opt in final.items():
        samples = {o: np.asarray(by_opt.get(o, []), float) for o in names}
        samples = {o: s[~np.isnan(s)] for o, s in samples.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            means = {o: float(np.mean(s)) if s.size else float("nan") for o, s in samples.items()}
        finite = [o for o in names if np.isfinite(means[o])]
        best = min(finite, key=lambda o: means[o]) if finite else None
        pvalues = {o: float("nan") for o in names}
        tied = {o: False for o in names}
        for o in finite:
            if o == best:
                continue
            pvalues[o] = welch_test(samples[best], samples[o])
            tied[o] = not pvalues[o] < alpha
        ref = references.get(dataset, {})
        manual = ref.get("manual")
        below = {o: below_reference_test(samples[o], manual) for o in names}
        rows.append(
            TableIRow(
                dataset=dataset,
                means=means,
                n_runs={o: int(s.size) for o, s in samples.items()},
                best=best,
                pvalues=pvalues,
                tied=tied,
                references={c: ref.get(c) for c in reference_columns},
                n_recordings=n_recordings.get(dataset),
                below_manual=below,
            )
        )
    return TableI(rows, names, tuple(reference_columns), alpha)
