"""Stage 3 of bonebench: ask/tell optimizer plugins (the study runner comes with issue 4).
Optimizers see a ConfigSpace space and losses; they know nothing of the tracker."""

from optimizers.base import Optimizer, OptimizerError, Trial
from optimizers.registry import available, get_optimizer, register

__all__ = ["Optimizer", "OptimizerError", "Trial", "available", "get_optimizer", "register"]
