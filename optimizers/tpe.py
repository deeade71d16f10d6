"""hyperopt's Tree Parzen Estimator (Bergstra et al. 2011) through its ask/tell path.

Trials are asked one at a time: ``tpe.suggest`` on a ``Domain`` writes a trial document
into ``Trials``; telling fills its result. It evaluates all recordings per trial (it does
not choose instances). The seed of each suggestion is derived from the run's seed and the
trial id, so the same seed gives the same trace.
"""

import numpy as np
from ConfigSpace.hyperparameters import FloatHyperparameter, IntegerHyperparameter
from hyperopt import JOB_STATE_DONE, STATUS_OK, Trials, hp, tpe
from hyperopt.base import Domain

from optimizers.base import Optimizer, OptimizerError, Trial
from optimizers.registry import register


def hyperopt_space(space) -> dict:
    """ConfigSpace floats and integers as hyperopt distributions (uniform, as the box)."""
    out = {}
    for name, hp_ in space.items():
        if isinstance(hp_, FloatHyperparameter):
            fn = hp.loguniform if hp_.log else hp.uniform
            lo, hi = (np.log(hp_.lower), np.log(hp_.upper)) if hp_.log else (hp_.lower, hp_.upper)
            out[name] = fn(name, lo, hi)
        elif isinstance(hp_, IntegerHyperparameter):
            out[name] = hp.uniformint(name, hp_.lower, hp_.upper)
        else:
            raise OptimizerError(f"tpe: unsupported hyperparameter {name!r} ({type(hp_).__name__})")
    return out


@register("tpe")
class TPE(Optimizer):
    name = "tpe"
    primary_import = "hyperopt"

    def __init__(self, space, instances=("default",), seed=0, n_startup_jobs=20, **options):
        super().__init__(space, instances, seed, **options)
        self._domain = Domain(lambda params: 0.0, hyperopt_space(space))
        self._trials = Trials()
        self._algo = lambda ids, domain, trials, s: tpe.suggest(
            ids, domain, trials, s, n_startup_jobs=n_startup_jobs
        )
        self._docs = {}

    def _ask(self, trial_id):
        ids = self._trials.new_trial_ids(1)
        seed = int(np.random.SeedSequence([self.seed, trial_id]).generate_state(1)[0])
        docs = self._algo(ids, self._domain, self._trials, seed)
        self._trials.insert_trial_docs(docs)
        self._trials.refresh()
        doc = self._trials._dynamic_trials[-1]
        config = {}
        for name, hp_ in self.space.items():
            v = doc["misc"]["vals"][name][0]
            config[name] = int(v) if isinstance(hp_, IntegerHyperparameter) else float(v)
        self._docs[trial_id] = doc
        return Trial(trial_id, config)

    def _tell(self, trial, loss, info):
        doc = self._docs.pop(trial.id)
        doc["result"] = {"loss": loss, "status": STATUS_OK}
        doc["state"] = JOB_STATE_DONE
        self._trials.refresh()
