"""optimizers.exploration: standardised losses, and one confidence-bound rule (mu - KAPPA *
sigma) for every UCB variant."""

import numpy as np
import pytest

from benchmarks import Branin
from optimizers import get_optimizer
from optimizers.exploration import KAPPA, standardised_targets


class _Model:
    """A fitted model's prediction at two points: mean and variance."""

    def predict_marginalized(self, X):
        return np.array([[1.0], [2.0]]), np.array([[0.25], [4.0]])


@pytest.mark.parametrize("n_data", [5, 500])
def test_smac_ucb_minimises_mu_minus_kappa_sigma_however_much_it_has_seen(n_data):
    opt = get_optimizer("smac-ucb")(Branin().configuration_space(), seed=0)
    acquisition = opt._acquisition(None)
    acquisition.update(model=_Model(), num_data=n_data)
    value = acquisition._compute(np.zeros((2, 2)))  # SMAC maximises: -(mu - kappa sigma)
    assert value.ravel().tolist() == pytest.approx([-(1.0 - KAPPA * 0.5), -(2.0 - KAPPA * 2.0)])


def test_skopt_gp_lcb_minimises_mu_minus_kappa_sigma():
    opt = get_optimizer("skopt-gp-lcb")(Branin().configuration_space(), seed=0)
    assert opt._opt.acq_func == "LCB" and opt._opt.acq_func_kwargs["kappa"] == KAPPA


def test_spearmint_ucb_minimises_mu_minus_kappa_sigma():
    assert get_optimizer("spearmint-ucb")(Branin().configuration_space(), seed=0).kappa == KAPPA


def test_losses_are_standardised_by_their_mean_and_std():
    z = standardised_targets([1.0, 3.0, 2.0])
    assert np.allclose(z, (np.array([1.0, 3.0, 2.0]) - 2.0) / np.std([1.0, 3.0, 2.0]))
