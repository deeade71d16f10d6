"""``bonebench surrogate compare``: does a study on the surrogate benchmark rank the
optimizers as the real study does (YAHPO Gym's test)? Reads both studies' Table I; the
surrogate itself is built by :mod:`runner.surrogate`."""

from __future__ import annotations

from pathlib import Path

__all__ = ["ranking_agreement"]


def ranking_agreement(real: str | Path, surrogate: str | Path) -> dict[str, dict]:
    """Per set of both studies, how the surrogate study's Table I ranks the optimizers
    against the real study's (YAHPO Gym's second test): Kendall's tau of the two orders of
    mean loss at the budget, and each study's best optimizer. Reads each study's
    ``report/table1.csv`` (``bonebench analyze`` writes it)."""
    import pandas as pd
    from scipy.stats import kendalltau

    tables = []
    for root in (real, surrogate):
        path = Path(root) / "report" / "table1.csv"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no Table I; run bonebench analyze {root} first")
        tables.append(pd.read_csv(path).set_index("dataset"))
    a, b = tables
    out = {}
    for name in sorted(set(a.index) & set(b.index)):
        names = [c for c in a.columns if c in b.columns and f"n_runs_{c}" in a.columns]
        x, y = a.loc[name, names].astype(float), b.loc[name, names].astype(float)
        out[name] = {
            "optimizers": len(names),
            "kendall_tau": float(kendalltau(x, y).statistic),
            "best_real": str(x.idxmin()),
            "best_surrogate": str(y.idxmin()),
            "real": {n: float(v) for n, v in x.sort_values().items()},
            "surrogate": {n: float(v) for n, v in y.sort_values().items()},
        }
    if not out:
        raise ValueError(f"{real} and {surrogate} have no run set in common")
    return out
