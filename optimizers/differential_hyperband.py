"""DEHB (Awad et al. 2021): differential evolution proposing the configurations of
Hyperband's brackets, one population per budget, through the ``dehb`` package's ask/tell.

Budgets and eta: :mod:`optimizers.multi_fidelity`. Traps handled: DEHB 0.1.2 (the newest)
declares ``numpy<2`` but runs on numpy 2 (this plugin passes the contract suite there), so
``make install`` installs it without its dependencies (ours already, but for loguru);
it seeds and samples the space it is given, so it gets a copy; it reconfigures loguru to
print to stdout and writes a log and, when its incumbent changes, a history file into its
output folder, so it logs errors only into a scratch folder and saves nothing; the incumbent
is the base class's with DEHB's rule, the best score at any budget
(``incumbent_selection = "any_budget"``); ConfigSpace's deprecation warnings of its calls
are silenced.
"""

import copy
import tempfile
import warnings

from optimizers.base import OptimizerError, Trial
from optimizers.multi_fidelity import MultiFidelityOptimizer
from optimizers.registry import register

try:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from dehb import DEHB as _DEHB
except ImportError:  # pragma: no cover - make install provides it
    raise OptimizerError(
        "the dehb optimizer needs the dehb package: pip install --no-deps dehb==0.1.2 loguru "
        "(make install does this; DEHB's numpy<2 pin is not needed)"
    ) from None

__all__ = ["DEHB"]


@register("dehb")
class DEHB(MultiFidelityOptimizer):
    name = "dehb"
    primary_import = "dehb"
    incumbent_selection = "any_budget"

    def __init__(self, space, instances=("default",), seed=0, mutation_factor=0.5,
                 crossover_prob=0.5, **options):  # fmt: skip
        """``mutation_factor``, ``crossover_prob``: DEHB's differential evolution (its
        defaults)."""
        super().__init__(space, instances, seed, **options)
        self._scratch = tempfile.TemporaryDirectory(prefix="bonebench-dehb-")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            self._dehb = _DEHB(
                cs=copy.deepcopy(space), min_fidelity=self.min_budget,
                max_fidelity=self.max_budget, eta=self.eta, n_workers=1, seed=seed,
                mutation_factor=mutation_factor, crossover_prob=crossover_prob,
                output_path=self._scratch.name, save_freq="end", log_level="ERROR",
            )  # fmt: skip
        self._jobs: dict[int, dict] = {}

    def _ask(self, trial_id):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            job = self._dehb.ask()
        self._jobs[trial_id] = job
        config = {k: _plain(v) for k, v in dict(job["config"]).items()}
        return Trial(trial_id, config, fidelity=self.fidelity_of(job["fidelity"]))

    def _tell(self, trial, loss, info):
        job = self._jobs.pop(trial.id)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            self._dehb.tell(job, {"fitness": float(loss), "cost": float(job["fidelity"])})


def _plain(value):
    """A value as the plain Python number a JSON trace holds."""
    return value.item() if hasattr(value, "item") else value
