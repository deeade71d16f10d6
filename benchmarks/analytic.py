"""Cheap analytic benchmarks for testing optimizers in seconds.

Branin (2-D) and Hartmann-6 (6-D) are the classic global-optimization test functions
(known minima 0.397887 and -3.32237); ``ShiftedQuadratic`` has several instances, each
a quadratic bowl with its own centre, so racing across instances (SMAC's intensification)
can be tested the way the skeleton benchmark uses recordings.
"""

from __future__ import annotations

import numpy as np
from ConfigSpace import ConfigurationSpace, Float

from benchmarks.base import Benchmark, Evaluation

__all__ = ["Branin", "Hartmann6", "MultiFidelityBranin", "ShiftedQuadratic"]


class Branin(Benchmark):
    name = "branin"
    optimum = 0.397887

    def _space(self):
        return ConfigurationSpace(space=[Float("x1", (-5.0, 10.0)), Float("x2", (0.0, 15.0))])

    def _evaluate(self, values, instance, seed):
        x1, x2 = values["x1"], values["x2"]
        b, c, t = 5.1 / (4 * np.pi**2), 5.0 / np.pi, 1.0 / (8 * np.pi)
        f = (x2 - b * x1**2 + c * x1 - 6.0) ** 2 + 10.0 * (1 - t) * np.cos(x1) + 10.0
        return Evaluation(float(f), 1.0)


def _branin(x1: float, x2: float, b: float, c: float, t: float) -> float:
    return (x2 - b * x1**2 + c * x1 - 6.0) ** 2 + 10.0 * (1 - t) * np.cos(x1) + 10.0


class MultiFidelityBranin(Branin):
    """Branin with a fidelity ``budget`` in [0.1, 1] that biases its coefficients (the
    multi-fidelity Branin of Kandasamy et al. 2017, one fidelity for all three:
    b - 0.01 (1 - z), c - 0.1 (1 - z), t + 0.05 (1 - z)); at budget 1 it is Branin. The
    cost is the budget. Deterministic, so multi-fidelity optimizers can be tested fast."""

    name = "branin-mf"

    def _fidelity_space(self):
        return ConfigurationSpace(space=[Float("budget", (0.1, 1.0), default=1.0)])

    def _evaluate(self, values, instance, seed, fidelity=None):
        z = 1.0 if not fidelity else fidelity["budget"]
        b = 5.1 / (4 * np.pi**2) - 0.01 * (1 - z)
        c = 5.0 / np.pi - 0.1 * (1 - z)
        t = 1.0 / (8 * np.pi) + 0.05 * (1 - z)
        return Evaluation(float(_branin(values["x1"], values["x2"], b, c, t)), float(z))

    def _nominal_cost(self, config, instance, fidelity):
        return float(fidelity.get("budget", 1.0))


class Hartmann6(Benchmark):
    name = "hartmann6"
    optimum = -3.32237
    _alpha = np.array([1.0, 1.2, 3.0, 3.2])
    _a = np.array(
        [
            [10, 3, 17, 3.5, 1.7, 8],
            [0.05, 10, 17, 0.1, 8, 14],
            [3, 3.5, 1.7, 10, 17, 8],
            [17, 8, 0.05, 10, 0.1, 14],
        ]
    )
    _p = 1e-4 * np.array(
        [
            [1312, 1696, 5569, 124, 8283, 5886],
            [2329, 4135, 8307, 3736, 1004, 9991],
            [2348, 1451, 3522, 2883, 3047, 6650],
            [4047, 8828, 8732, 5743, 1091, 381],
        ]
    )

    def _space(self):
        return ConfigurationSpace(space=[Float(f"x{i}", (0.0, 1.0)) for i in range(6)])

    def _evaluate(self, values, instance, seed):
        x = np.array([values[f"x{i}"] for i in range(6)])
        inner = np.sum(self._a * (x - self._p) ** 2, axis=1)
        return Evaluation(float(-np.sum(self._alpha * np.exp(-inner))), 1.0)


class ShiftedQuadratic(Benchmark):
    """Instance k: sum_i (x_i - c_ki)^2 with centres c_k drawn once from ``seed``. The mean
    over instances (Eq. 12) is minimal at the mean centre."""

    name = "shifted_quadratic"

    def __init__(self, n_instances: int = 6, dim: int = 3, seed: int = 0):
        self.dim = dim
        rng = np.random.default_rng(seed)
        self.centres = rng.uniform(-0.5, 0.5, (n_instances, dim))

    @property
    def instances(self):
        return tuple(f"q{k}" for k in range(len(self.centres)))

    def _space(self):
        return ConfigurationSpace(space=[Float(f"x{i}", (-2.0, 2.0)) for i in range(self.dim)])

    def _evaluate(self, values, instance, seed):
        x = np.array([values[f"x{i}"] for i in range(self.dim)])
        c = self.centres[self.instances.index(instance)]
        return Evaluation(float(np.sum((x - c) ** 2)), 1.0)
