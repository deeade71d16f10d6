"""``bonebench surrogate build``: a :class:`~benchmarks.surrogate.SurrogateModel` learned
from a study's results, every (configuration, recording) loss that its traces and its
validation cache know, one random forest per Eq. 4 set without a start frame.

Faithfulness (YAHPO Gym's first test): with ``holdout_seeds``, the runs of those seed
indices are left out of the training, and the model's predictions of their evaluations
are compared with the losses they got: Spearman's rank correlation over all of them and
over the best tenth (where an optimizer ends and the ranking of Table I is decided), and
the median relative error. The model of a held-out build is kept with those figures; build
without ``holdout_seeds`` for the model a study should use.
"""

from __future__ import annotations

import io
import json
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr
from sklearn.ensemble import RandomForestRegressor

from benchmarks.skeleton import dataset_bone_space
from benchmarks.surrogate import SetSurrogate, SurrogateModel
from runner.losses import ValidatedLosses, record_losses
from runner.runs import main_sets, run_sets

__all__ = ["FOREST", "build_surrogate"]

# The forest: 100 trees, each split on half of the features, leaves of at least 3 points (the
# per-recording loss is noisy: deeper leaves learn its noise). On results/default with seeds
# 8-9 held out (2026-12-21) it ranks the held-out losses with Spearman 0.73 / 0.76 / 0.75
# (female / male / sheep); fully grown trees on all features 0.72 / 0.74 / 0.74, extra
# trees 0.73 / 0.78 / 0.78, gradient-boosted trees (scikit-learn's histogram GBT, 500
# rounds) 0.80 / 0.82 / 0.80 but ten times the training time and a tenth of a second or
# more per prediction.
FOREST = {"n_estimators": 100, "max_features": 0.5, "min_samples_leaf": 3}
BEST_SHARE = 0.1  # faithfulness near the optimum: the best tenth of the held-out losses


def build_surrogate(results: str | Path, holdout_seeds=(), seed: int = 0) -> SurrogateModel:
    """The surrogate of every Eq. 4 set of skeleton runs without a start frame in
    ``results``; the runs of ``holdout_seeds`` (seed indices) are kept out and scored."""
    root = Path(results)
    losses = ValidatedLosses(root)
    holdout = set(holdout_seeds)
    out = {}
    for name, rs in main_sets(run_sets(root)).items():
        spec = rs.spec
        if spec.benchmark != "skeleton" or spec.dataset is None:
            continue
        train = [r for r in rs.runs if r.spec.seed_index not in holdout]
        held = [r for r in rs.runs if r.spec.seed_index in holdout]
        key = losses.key(spec)
        for r in train:
            losses.learn(r.spec, rs.instances, r.records, r.benchmark.get("identity"))
        known = {(ck, i): v for (k, ck, i), v in losses.known.items() if k == key}
        test = _today(losses, held, rs.instances)
        known = {p: v for p, v in known.items() if p not in test}  # none of the held-out's
        if not known:
            continue
        surrogate = _fit(name, spec, rs.instances, known, _costs(rs.runs), seed)
        if test:
            surrogate.faithfulness = _faithfulness(surrogate, test)
        out[name] = surrogate
    if not out:
        raise FileNotFoundError(f"{root}: no Eq. 4 skeleton set with evaluations of today's "
                                "objective to learn from")  # fmt: skip
    return SurrogateModel(sets=out, built_from=str(root))


def _today(losses: ValidatedLosses, runs, instances) -> dict[tuple[str, str], float]:
    """(configuration key, recording) -> loss of the runs' evaluations made with today's
    objective."""
    out = {}
    for r in runs:
        for ck, instance, loss, _ in losses.todays(r.spec, instances, r.records,
                                                   r.benchmark.get("identity")):  # fmt: skip
            out[(ck, instance)] = loss
    return out


def _costs(runs) -> dict[str, float]:
    """Each recording's frames per evaluation: the most frequent cost recorded for it."""
    seen: dict[str, Counter] = {}
    for r in runs:
        for _, instance, _, cost in record_losses(r.records, r.benchmark.get("instances", ())):
            seen.setdefault(instance, Counter())[cost] += 1
    return {i: float(c.most_common(1)[0][0]) for i, c in sorted(seen.items())}


def _fit(name, spec, instances, known, costs, seed) -> SetSurrogate:
    options = spec.benchmark_options
    space = dataset_bone_space(spec.dataset, options.get("template"), options.get("scale", 1.0),
                               bool(options.get("log_scale", False)))  # fmt: skip
    defaults = {n: float(hp.default_value) for n, hp in space.items()}
    pairs = sorted(known)  # a fixed order: the same data give the same forest
    surrogate = SetSurrogate(
        name=name,
        source={
            "benchmark": spec.benchmark,
            "dataset": spec.dataset,
            "profile": spec.profile,
            "objective": spec.objective,
            "data_seed": spec.data_seed,
            "benchmark_options": options,
        },  # fmt: skip
        space_json=_json(space),
        defaults=defaults,
        instances=tuple(instances),
        costs={i: costs[i] for i in instances},
        regressor=RandomForestRegressor(**FOREST, random_state=seed, n_jobs=1),
        n_train=len(pairs),
    )
    x = surrogate.features([json.loads(ck) for ck, _ in pairs], [i for _, i in pairs])
    y = np.log([known[p] for p in pairs])
    surrogate.regressor.fit(x, y)
    return surrogate


def _json(space) -> str:
    buffer = io.StringIO()
    space.to_json(buffer)
    return buffer.getvalue()


def _faithfulness(surrogate: SetSurrogate, test: dict) -> dict:
    pairs = sorted(test)
    true = np.array([test[p] for p in pairs])
    pred = surrogate.predict([json.loads(ck) for ck, _ in pairs], [i for _, i in pairs])
    best = true <= np.quantile(true, BEST_SHARE)
    return {
        "held_out": len(pairs),
        "spearman": float(spearmanr(pred, true).statistic),
        "spearman_best_tenth": float(spearmanr(pred[best], true[best]).statistic),
        "median_relative_error": float(np.median(np.abs(pred / true - 1.0))),
    }
