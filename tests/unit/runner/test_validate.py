"""runner.validate: incumbents tracked once into validation.jsonl."""

from benchmarks.analytic import Branin
from runner.study import RunSpec
from runner.trace import read_trace
from runner.validate import Validator

SPEC = RunSpec(study="s", set_name="branin", optimizer="random", seed_index=0, seed=0,
               budget=1.0, benchmark="branin")  # fmt: skip


def _tracked(root) -> int:
    validator = Validator(root, workers=1)
    validator.learn(SPEC, ["default"], [])
    validator.need(SPEC, {"x1": 0.0, "x2": 1.0})
    validator.run(progress=False)
    return validator.tracked


def test_a_validated_loss_is_tracked_again_after_the_benchmark_version_changes(
    tmp_path, monkeypatch
):
    assert _tracked(tmp_path) == 1
    monkeypatch.setattr(Branin, "version", Branin.version + "-next")
    assert _tracked(tmp_path) == 1
    assert len(read_trace(tmp_path / "validation.jsonl")) == 2  # the old entry is kept
