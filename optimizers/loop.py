"""The in-process ask/evaluate/tell loop that the study runner wraps: one optimizer, one
benchmark, a budget in cost units (frames for the skeleton benchmark)."""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["Step", "optimize"]


@dataclass(frozen=True)
class Step:
    """One evaluation: the trial, its loss and cost, and the optimizer's own time."""

    trial_id: int
    config: dict
    instance: str | None
    loss: float
    cost: float
    optimizer_time: float


def optimize(benchmark, optimizer, budget: float, evaluation_seed: int = 0) -> list[Step]:
    """Ask, evaluate, tell until the summed cost reaches ``budget``. An optimizer that
    chooses instances gets its instance evaluated; any other gets the mean over all, at the
    trial's fidelity (a multi-fidelity optimizer must have been made with the benchmark's
    ``fidelity_space``)."""
    steps, spent = [], 0.0
    while spent < budget:
        t0 = time.process_time()
        trial = optimizer.ask()
        ask_time = time.process_time() - t0
        ev = benchmark.evaluate(trial.config, instance=trial.instance, seed=evaluation_seed,
                                fidelity=trial.fidelity)  # fmt: skip
        t0 = time.process_time()
        optimizer.tell(trial, ev.loss, ev.info)
        spent += ev.cost
        steps.append(
            Step(trial.id, trial.config, trial.instance, ev.loss, ev.cost,
                 ask_time + time.process_time() - t0)
        )  # fmt: skip
    return steps
