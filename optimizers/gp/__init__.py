"""A small Gaussian-process toolkit for the Spearmint-like optimizer (Snoek, Larochelle and
Adams 2012), written with numpy and scipy only:

* :mod:`~optimizers.gp.matern`: the Matern 5/2 ARD kernel and its input gradient;
* :mod:`~optimizers.gp.slice_sampling`: a univariate slice sampler (Neal 2003);
* :mod:`~optimizers.gp.posterior`: the hyperparameter posterior (priors and marginal
  likelihood) and the predictive mean and variance for a set of hyperparameter samples;
* :mod:`~optimizers.gp.acquisition`: expected improvement and the lower confidence bound,
  with their derivatives.
"""

from optimizers.gp.acquisition import expected_improvement, lower_confidence_bound
from optimizers.gp.matern import matern52, matern52_kernel, matern52_kernel_grad
from optimizers.gp.posterior import GPPosterior, HyperPosterior, Hypers
from optimizers.gp.slice_sampling import slice_sample

__all__ = [
    "GPPosterior",
    "HyperPosterior",
    "Hypers",
    "expected_improvement",
    "lower_confidence_bound",
    "matern52",
    "matern52_kernel",
    "matern52_kernel_grad",
    "slice_sample",
]
