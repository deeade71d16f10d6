"""scikit-optimize's Gaussian process (Matern 5/2 ARD, maximum-likelihood hyperparameters)
with expected improvement: the off-the-shelf GP baseline. ``skopt-gp-lcb`` uses the lower
confidence bound instead."""

from ConfigSpace.hyperparameters import FloatHyperparameter, IntegerHyperparameter
from skopt import Optimizer as SkoptOptimizer
from skopt.space import Integer as SkInteger
from skopt.space import Real

from optimizers.base import Optimizer, OptimizerError, Trial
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
            n_initial_points=n_initial_points,
            initial_point_generator="sobol",
            random_state=seed,
        )
        self._asked = {}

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
        self._opt.tell(self._asked.pop(trial.id), loss)


@register("skopt-gp-lcb")
class SkoptGPLCB(SkoptGP):
    name = "skopt-gp-lcb"
    acq_func = "LCB"
