"""Uniform random search (Bergstra and Bengio 2012): the baseline."""

import copy

from optimizers.base import Optimizer, Trial
from optimizers.registry import register


@register("random")
class RandomSearch(Optimizer):
    name = "random"
    primary_import = "ConfigSpace"

    def __init__(self, space, instances=("default",), seed=0, **options):
        super().__init__(space, instances, seed, **options)
        self._space = copy.deepcopy(space)
        self._space.seed(seed)

    def _ask(self, trial_id):
        return Trial(trial_id, dict(self._space.sample_configuration()))

    def _tell(self, trial, loss, info):
        pass
