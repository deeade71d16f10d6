"""Optimizer overhead benchmark (``bonebench bench optimizers``): the median time of one
``ask`` and one ``tell`` once an optimizer holds 200 observations in the sheep's
24-dimensional box. A figure for README, never an assertion (shared, noisy machines).

Each optimizer is warmed up on a cheap 24-D function with an initial design of 200 points
(so the warm-up itself is fast and every timed ask uses a model of 200 observations), then
asked and told ``repeats`` more times.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np
from ConfigSpace import ConfigurationSpace

__all__ = ["run_benchmark"]

OBSERVATIONS = 200
# the option that makes the first OBSERVATIONS suggestions a space-filling design
INITIAL_DESIGN = {
    "random": {},
    "tpe": {"n_startup_jobs": OBSERVATIONS},
    "smac": {"n_initial": OBSERVATIONS},
    "skopt-gp": {"n_initial_points": OBSERVATIONS},
    "spearmint": {"n_initial": OBSERVATIONS},
}
TARGETS = {"spearmint": 2.0, "smac": 1.0, "tpe": 0.1}  # median ask, seconds (issue 4)


def sheep_box() -> tuple[ConfigurationSpace, np.ndarray]:
    """The sheep benchmark's search box (0.5 to 2 times the template), without recordings."""
    from benchmarks.skeleton import dataset_bone_space

    space = dataset_bone_space("sheep")
    return space, np.array([hp.default_value for hp in space.values()], float)


def _loss(config, names, default):
    x = np.array([config[n] for n in names]) / default
    return float(np.sum((x - 1.1) ** 2) + 0.1 * np.sum(np.sin(5 * x)))


def bench_optimizer(name: str, repeats: int = 10, seed: int = 0) -> dict:
    from optimizers.registry import get_optimizer

    space, default = sheep_box()
    names = list(space.keys())
    opt = get_optimizer(name)(space, seed=seed, **INITIAL_DESIGN.get(name, {}))
    t0 = time.perf_counter()
    for _ in range(OBSERVATIONS):
        trial = opt.ask()
        opt.tell(trial, _loss(trial.config, names, default))
    warm = time.perf_counter() - t0
    asks, tells = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        trial = opt.ask()
        asks.append(time.perf_counter() - t0)
        loss = _loss(trial.config, names, default)
        t0 = time.perf_counter()
        opt.tell(trial, loss)
        tells.append(time.perf_counter() - t0)
    steps = np.add(asks, tells)
    out = {
        "median_ask_s": float(np.median(asks)),
        "max_ask_s": float(np.max(asks)),
        "median_tell_s": float(np.median(tells)),
        # some optimizers fit their model in tell (skopt) or every few asks (SMAC): the mean
        # of ask + tell is the overhead a run pays per trial
        "mean_ask_plus_tell_s": float(np.mean(steps)),
        "first_200_s": warm,
    }
    if name in TARGETS:
        out["target_ask_s"] = TARGETS[name]
        out["meets_target"] = out["median_ask_s"] <= TARGETS[name]
    return out


def run_benchmark(what: str = "optimizers", names=None, repeats: int = 10) -> dict:
    names = list(names or INITIAL_DESIGN)
    result = {
        "benchmark": "optimizer overhead, 24 dimensions, 200 observations",
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}",
        "repeats": repeats,
    }
    for name in names:
        result[name] = bench_optimizer(name, repeats=repeats)
    return result
