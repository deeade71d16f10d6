"""benchmarks.signature: a benchmark's loss at fixed configurations on every instance."""

import math

from ConfigSpace import Categorical, ConfigurationSpace, Float

from benchmarks import Benchmark, Branin, Evaluation, ShiftedQuadratic, SkeletonBenchmark
from benchmarks.signature import (
    CONFIGURATIONS,
    signature,
    signature_changes,
    signature_configurations,
)


def test_the_configurations_are_the_same_on_every_call_and_inside_the_space():
    bench = SkeletonBenchmark("tiny", profile="small")
    first = signature_configurations(bench)
    assert len(first) == CONFIGURATIONS and len({str(c) for c in first}) == CONFIGURATIONS
    assert signature_configurations(SkeletonBenchmark("tiny", profile="small")) == first
    for config in first:
        bench.check_configuration(config)  # raises if outside the box


class _Choice(Benchmark):
    """A benchmark with a choice among its parameters."""

    def _space(self):
        return ConfigurationSpace(space=[Categorical("kind", ["a", "b", "c"]), Float("x", (0, 1))])

    def _evaluate(self, values, instance, seed):
        return Evaluation(values["x"] + "abc".index(values["kind"]), 1.0)


def test_a_space_with_a_choice_gets_configurations_of_plain_values_inside_it():
    bench = _Choice()
    configs = signature_configurations(bench)
    assert {type(c["kind"]) for c in configs} == {str}
    assert {c["kind"] for c in configs} <= {"a", "b", "c"} and len(configs) == CONFIGURATIONS
    for config in configs:
        bench.check_configuration(config)


def test_an_analytic_signature_is_its_loss_at_each_configuration():
    bench = Branin()
    sig = signature(bench)
    expected = [bench.evaluate(c).loss for c in signature_configurations(bench)]
    assert sig["losses"] == {"default": expected}


def test_the_signature_has_a_loss_per_configuration_on_every_instance():
    bench = ShiftedQuadratic(n_instances=3)
    sig = signature(bench)
    assert set(sig["losses"]) == {"q0", "q1", "q2"}
    assert sig["losses"]["q1"] == [bench.evaluate(c, instance="q1").loss
                                   for c in sig["configurations"]]  # fmt: skip


def test_a_skeleton_signature_tracks_each_recording_once_per_configuration():
    bench = SkeletonBenchmark("tiny", profile="small")
    sig = signature(bench)
    assert set(sig["losses"]) == {"tiny_00", "tiny_01"}
    assert all(len(v) == CONFIGURATIONS and all(math.isfinite(x) for x in v)
               for v in sig["losses"].values())  # fmt: skip
    config = sig["configurations"][2]
    assert sig["losses"]["tiny_01"][2] == bench.evaluate(config, instance="tiny_01").loss


def test_the_changes_name_the_configuration_the_instance_and_both_losses():
    old = signature(ShiftedQuadratic(n_instances=2, seed=0))
    new = {**old, "losses": {"q0": list(old["losses"]["q0"]), "q1": old["losses"]["q1"]}}
    new["losses"]["q0"][3] = 0.5
    assert signature_changes(old, old) == []
    assert signature_changes(old, new) == [
        f"configuration 3 on q0: loss {old['losses']['q0'][3]!r} -> 0.5"
    ]


def test_changed_configurations_are_named_instead_of_their_losses():
    old = signature(Branin())
    moved = [{**c, "x1": 0.0} for c in old["configurations"]]
    changes = signature_changes(old, {**old, "configurations": moved})
    assert len(changes) == CONFIGURATIONS and changes[0].startswith("configuration 0: {")
