"""scikit-optimize's Gaussian process (Matern 5/2 ARD, maximum-likelihood hyperparameters)
with expected improvement: the off-the-shelf GP baseline. ``skopt-gp-lcb`` uses the lower
confidence bound instead.

skopt is told standardised losses (:mod:`optimizers.exploration`; all of them again at
each tell, as mean and spread move), so its EI margin ``xi`` and LCB factor ``kappa``
(passed as ``acq_func_kwargs``) are in units of the losses' spread whatever the benchmark.
"""

from ConfigSpace.hyperparameters import FloatHyperparameter, IntegerHyperparameter
from skopt import Optimizer as SkoptOptimizer
from skopt.space import Integer as SkInteger
from skopt.space import Real

from optimizers.base import Optimizer, OptimizerError, Trial
from optimizers.exploration import EI_XI, KAPPA, standardised_targets
from optimizers.registry import register


@register("skopt-gp")
class SkoptGP(Optimizer):
    name = "skopt-gp"
    primary_import = "skopt"
    acq_func = "EI"

    def __init__(self, space, instances=("default",), seed=0, n_initial_points=10, **options):
        super().__init__(space, instances, seed, **options)
        self._names = list(space.keys())
        dims = []
        for name in self._names:
            h = space[name]
            if isinstance(h, FloatHyperparameter):
                dims.append(
                    Real(h.lower, h.upper, prior="log-uniform" if h.log else "uniform", name=name)
                )
            elif isinstance(h, IntegerHyperparameter):
                dims.append(SkInteger(h.lower, h.upper, name=name))
            else:
                raise OptimizerError(f"skopt-gp: unsupported hyperparameter {name!r}")
        self._opt = SkoptOptimizer(
            dims,
            base_estimator="GP",
            acq_func=self.acq_func,
            acq_func_kwargs={"xi": EI_XI, "kappa": KAPPA},
            n_initial_points=n_initial_points,
            initial_point_generator="sobol",
            random_state=seed,
        )
        self._asked = {}
        self._losses: list[float] = []  # as told; skopt holds them standardised

    def _ask(self, trial_id):
        x = self._opt.ask()
        config = {}
        for name, v in zip(self._names, x, strict=True):
            config[name] = (
                int(v) if isinstance(self.space[name], IntegerHyperparameter) else float(v)
            )
        self._asked[trial_id] = x
        return Trial(trial_id, config)

    def _tell(self, trial, loss, info):
        self._losses.append(loss)
        z = standardised_targets(self._losses)
        self._opt.yi[:] = z[:-1].tolist()  # the earlier ones, on today's mean and spread
        self._opt.tell(self._asked.pop(trial.id), float(z[-1]))


@register("skopt-gp-lcb")
class SkoptGPLCB(SkoptGP):
    name = "skopt-gp-lcb"
    acq_func = "LCB"
