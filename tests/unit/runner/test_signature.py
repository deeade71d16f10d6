"""runner.signature: a set's benchmark signature, computed once per study invocation."""

import pytest

from runner.execute import make_benchmark
from runner.objective import objective_identity
from runner.signature import run_signature
from runner.study import RunSpec

DRIFTING = "tests.runner_plugins:DriftingBranin"


@pytest.fixture
def signature_of(tmp_path):
    """``signature_of(session, seed_index)``: the signature a run of the drifting Branin
    gets, as the benchmark is now."""

    def get(session, seed_index=0):
        spec = RunSpec(study="s", set_name="b", optimizer="random", seed_index=seed_index,
                       seed=seed_index, budget=3.0, benchmark=DRIFTING)  # fmt: skip
        bench = make_benchmark(spec, tmp_path)
        return run_signature(spec, tmp_path, bench, objective_identity(spec, tmp_path), session)

    return get


def test_the_runs_of_one_session_share_the_signature_its_first_run_computed(
    signature_of, monkeypatch
):
    first = signature_of("session-1", seed_index=0)
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "1.0")  # would change a computed one
    assert signature_of("session-1", seed_index=1) == first


def test_another_session_computes_the_signature_again(signature_of, monkeypatch):
    first = signature_of("session-1")
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "1.0")
    again = signature_of("session-2")
    assert again["losses"]["default"] == [x + 1.0 for x in first["losses"]["default"]]


def test_without_a_session_the_signature_is_computed_anew(signature_of, monkeypatch):
    first = signature_of(None)
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "1.0")
    assert signature_of(None) != first
