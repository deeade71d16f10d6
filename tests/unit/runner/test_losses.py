"""runner.losses: validated losses read from traces and validation.jsonl."""

import pytest

from runner.losses import ValidatedLosses
from runner.study import RunSpec

SPEC = RunSpec(study="s", set_name="branin", optimizer="random", seed_index=0, seed=0,
               budget=1.0, benchmark="branin")  # fmt: skip
CONFIG = {"x1": 0.0, "x2": 1.0}
RECORD = {"status": "ok", "config": CONFIG, "instance": None, "loss": 17.5, "cost": 1.0, "info": {}}


def test_a_trace_made_with_another_benchmark_version_teaches_nothing(tmp_path):
    losses = ValidatedLosses(tmp_path)
    made_with = {**losses.identity(SPEC), "benchmark": "0"}
    losses.learn(SPEC, ["default"], [RECORD], made_with)
    with pytest.raises(KeyError, match="not validated"):
        losses.loss(SPEC, CONFIG)


def test_a_loss_at_a_reduced_fidelity_is_not_taken_for_the_full_one(tmp_path):
    losses = ValidatedLosses(tmp_path)
    reduced = {**RECORD, "fidelity": {"budget": 0.25}, "reduced": True}
    losses.learn(SPEC, ["default"], [reduced])
    with pytest.raises(KeyError, match="not validated"):
        losses.loss(SPEC, CONFIG)
    losses.learn(SPEC, ["default"], [{**reduced, "fidelity": {"budget": 1.0}, "reduced": False}])
    assert losses.loss(SPEC, CONFIG) == 17.5
