"""optimizers.gp.matern: the Matern 5/2 kernel equals its closed form; its input gradient
matches finite differences."""

import math

import numpy as np
import pytest

from optimizers.gp import (
    matern52_kernel,
    matern52_kernel_grad,
)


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
