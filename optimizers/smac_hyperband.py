"""SMAC3's multi-fidelity facades: ``hyperband``, Hyperband with random sampling (Li et al.
2018; SMAC's ``HyperbandFacade``, the baseline of the multi-fidelity optimizers), and
``smac-mf``, SMAC's random forest proposing the configurations of Hyperband's brackets
(``MultiFidelityFacade``, BOHB-like: Falkner et al. 2018 with a forest instead of a KDE).

Budgets and eta: :mod:`optimizers.multi_fidelity`. Traps handled: the multi-fidelity
facade's initial design is 10 random points per dimension with no cap when the trial count
is unbounded (240 skeletons here), so it is ``n_initial``; the Hyperband facade would
start from the space's default configuration (the template), which random search never
sees, so its one initial point is random too; the forest is the one of the ``smac`` plugin
(one thread, capped leaves). The incumbent is the base class's: the best configuration at
the highest budget reached (SMAC's own ``highest_observed_budget`` rule).
"""

import tempfile

from smac import HyperbandFacade, MultiFidelityFacade, Scenario
from smac.initial_design import RandomInitialDesign
from smac.runhistory.dataclasses import TrialInfo, TrialValue
from smac.runhistory.enumerations import StatusType

from optimizers.base import Trial
from optimizers.multi_fidelity import MultiFidelityOptimizer
from optimizers.registry import register
from optimizers.smac import SMAC, ask_tell_only

__all__ = ["Hyperband", "SMACMultiFidelity"]


@register("hyperband")
class Hyperband(MultiFidelityOptimizer):
    name = "hyperband"
    primary_import = "smac"
    facade = HyperbandFacade

    def __init__(self, space, instances=("default",), seed=0, n_initial=10, **options):
        """``n_initial``: random configurations before the forest (``smac-mf`` only)."""
        super().__init__(space, instances, seed, **options)
        self._scratch = tempfile.TemporaryDirectory(prefix=f"bonebench-{self.name}-")
        scenario = Scenario(
            space, deterministic=True, n_trials=10**9, seed=seed,
            output_directory=self._scratch.name, name=f"{self.name}-{seed}",
            min_budget=self.min_budget, max_budget=self.max_budget,
        )  # fmt: skip
        self._smac = self.facade(
            scenario, ask_tell_only, overwrite=True, logging_level=40,
            intensifier=self.facade.get_intensifier(scenario, eta=self.eta),
            **self._parts(scenario, n_initial),
        )  # fmt: skip
        self._infos: dict[int, TrialInfo] = {}

    @staticmethod
    def _parts(scenario, n_initial) -> dict:
        return {"initial_design": RandomInitialDesign(scenario, n_configs=1)}

    def _ask(self, trial_id):
        info = self._smac.ask()
        self._infos[trial_id] = info
        return Trial(trial_id, dict(info.config), fidelity=self.fidelity_of(info.budget))

    def _tell(self, trial, loss, info):
        value = TrialValue(cost=loss, status=StatusType.SUCCESS)
        self._smac.tell(self._infos.pop(trial.id), value, save=False)  # as SMAC's


@register("smac-mf")
class SMACMultiFidelity(Hyperband):
    name = "smac-mf"
    facade = MultiFidelityFacade

    @staticmethod
    def _parts(scenario, n_initial) -> dict:
        return {
            "initial_design": MultiFidelityFacade.get_initial_design(scenario, n_configs=n_initial),
            "model": SMAC._model(scenario),
        }
