"""SMAC3 (Hutter et al. 2011) with recordings as instances: it races each challenger on 1,
2, 4, ... of the incumbent's recordings and rejects bad skeletons after one or two, which
is what the paper credits for SMAC's lead (Section V).

Traps handled (see ../shared/reference/optimizers.md): the hyperparameter-optimization
facade would use only the first three instances (``max_config_calls`` defaults to 3), so it
is set to the number of recordings; the initial design is ``n_initial`` points (the
facade's default, 10 per dimension, assumes a trial count we do not set); SMAC blocks on
``input()`` when an output folder holds another run, so every run gets its own folder and
``overwrite=True``. ``smac-ucb`` uses the
confidence bound (SMAC's LCB, the minimising form of UCB) instead of expected improvement,
with the exploration rule of every UCB variant (:mod:`optimizers.exploration`): a fixed
factor, not SMAC's default one growing with the number of observations.
"""

import tempfile

from smac import HyperparameterOptimizationFacade as HPO
from smac import Scenario
from smac.acquisition.function import LCB
from smac.model.random_forest import RandomForest
from smac.runhistory.dataclasses import TrialInfo, TrialValue
from smac.runhistory.enumerations import StatusType

from optimizers.base import Optimizer, Trial
from optimizers.exploration import KAPPA
from optimizers.registry import register

# A tree of n observations has at most n leaves, so below this many trials the cap never
# binds and the forest, hence every suggestion, is the one SMAC's default would give.
MAX_LEAF_NODES = 2**14


def ask_tell_only(config, instance=None, seed=0, budget=None):
    """The target function SMAC's facades require; driven by ask/tell, SMAC never calls it."""
    raise RuntimeError("SMAC is driven by ask/tell here")


@register("smac")
class SMAC(Optimizer):
    name = "smac"
    primary_import = "smac"
    chooses_instances = True
    racing = True

    def __init__(self, space, instances=("default",), seed=0, output_directory=None,
                 n_initial=10, include_default=False, **options):  # fmt: skip
        """``include_default``: the space's default configuration (for a skeleton, the
        start template) joins the initial design (SMAC evaluates it after the ``n_initial``
        Sobol points), so the racing measures challengers against it; ``bonebench fit``
        sets it."""
        super().__init__(space, instances, seed, **options)
        if output_directory is None:  # removed with the optimizer (SMAC's files are scratch)
            self._scratch = tempfile.TemporaryDirectory(prefix="bonebench-smac-")
            output_directory = self._scratch.name
        out = output_directory
        scenario = Scenario(
            space,
            deterministic=True,
            n_trials=10**9,  # the runner's frame budget decides when to stop
            instances=list(self.instances),
            seed=seed,
            output_directory=out,
            name=f"{self.name}-{seed}",
        )
        intensifier = HPO.get_intensifier(scenario, max_config_calls=len(self.instances))
        # the facade's default initial design is 10 points per dimension, capped by n_trials;
        # with a frame budget instead of n_trials that would be 240 random skeletons
        start = [space.get_default_configuration()] if include_default else None
        extra = {
            "acquisition_function": self._acquisition(scenario),
            "initial_design": HPO.get_initial_design(
                scenario, n_configs=n_initial, additional_configs=start
            ),
            "model": self._model(scenario),
        }
        extra = {k: v for k, v in extra.items() if v is not None}
        self._smac = HPO(
            scenario, ask_tell_only, intensifier=intensifier, overwrite=True, logging_level=40,
            **extra,
        )  # fmt: skip
        self._infos: dict[int, TrialInfo] = {}

    def _acquisition(self, scenario):
        return None  # expected improvement, SMAC's default

    @staticmethod
    def _model(scenario):
        """The facade's random forest (same settings as ``HPO.get_model``) on one thread:
        its default, all cores through joblib threads, spends a third of each ask waiting
        on the pool and competes with the other runs of a study for the same cores. Leaves
        are capped at :data:`MAX_LEAF_NODES` instead of SMAC's 2**20, for which
        scikit-learn reserves the nodes of every tree up front (2.5 s per training here)."""
        return RandomForest(
            scenario.configspace, log_y=True, n_trees=10, bootstrapping=True,
            ratio_features=1.0, min_samples_split=2, min_samples_leaf=1, max_depth=2**20,
            max_leaf_nodes=MAX_LEAF_NODES, instance_features=scenario.instance_features,
            seed=scenario.seed, n_jobs=1,
        )  # fmt: skip

    def _ask(self, trial_id):
        info = self._smac.ask()
        self._infos[trial_id] = info
        return Trial(trial_id, dict(info.config), instance=info.instance)

    def _tell(self, trial, loss, info):
        value = TrialValue(cost=loss, status=StatusType.SUCCESS)
        # save=False: SMAC would rewrite its whole run history to the scratch folder on
        # every tell (a cost growing with the run: a tenth of SMAC's time by the 450th
        # evaluation, profiled); nothing reads those files. Its suggestions are the same.
        self._smac.tell(self._infos.pop(trial.id), value, save=False)

    def incumbent(self):
        inc = self._smac.intensifier.get_incumbent()
        return None if inc is None else dict(inc)


@register("smac-ucb")
class SMACUCB(SMAC):
    name = "smac-ucb"

    def _acquisition(self, scenario):
        return LCB(beta=KAPPA**2, update_beta=False)  # mu - sqrt(beta) sigma
