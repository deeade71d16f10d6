"""runner.resume: a run resumes or continues only with the objective its trace was made
with (signature, last evaluation); other package versions are a recorded warning."""

import dataclasses
import json
from importlib.metadata import version

import pytest

from runner.execute import execute_run
from runner.resume import result_packages
from runner.study import RunSpec
from runner.trace import read_trace

DRIFTING = "tests.runner_plugins:DriftingBranin"


def _spec(budget):
    return RunSpec(study="s", set_name="b", optimizer="random", seed_index=0, seed=3,
                   budget=float(budget), benchmark=DRIFTING)  # fmt: skip


def _interrupted(root, kept=5):
    """A run of 8 evaluations cut back to its first ``kept``, as a kill leaves it."""
    spec = _spec(8)
    execute_run(spec, root)
    trace = root / spec.path / "trace.jsonl"
    trace.write_text("".join(trace.read_text().splitlines(keepends=True)[:kept]))
    (root / spec.path / "result.json").unlink()
    return spec


def _recorded_with(root, spec, package, version):
    """Edit ``run.json`` as if the run had started with ``version`` of ``package``."""
    path = root / spec.path / "run.json"
    meta = json.loads(path.read_text())
    meta["environment"]["packages"][package] = version
    path.write_text(json.dumps(meta))
    return path


def test_resuming_a_run_whose_benchmark_changed_is_refused_and_its_trace_kept(
    tmp_path, monkeypatch
):
    spec = _interrupted(tmp_path)
    folder = tmp_path / spec.path
    before = (folder / "trace.jsonl").read_bytes()
    old = json.loads((folder / "run.json").read_text())["benchmark"]["signature"]
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "0.5")
    result = execute_run(spec, tmp_path)
    assert result["status"] == "failed"
    first = old["losses"]["default"][0]
    assert str(folder) in result["error"]
    assert f"configuration 0 on default: loss {first!r} -> {first + 0.5!r}" in result["error"]
    assert (folder / "trace.jsonl").read_bytes() == before


def test_continuing_a_run_whose_benchmark_changed_is_refused_and_its_budget_kept(
    tmp_path, monkeypatch
):
    spec = _spec(5)
    execute_run(spec, tmp_path)
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "0.5")
    result = execute_run(dataclasses.replace(spec, budget=8.0), tmp_path)
    assert result["status"] == "failed" and "signature changed" in result["error"]
    assert json.loads((tmp_path / spec.path / "run.json").read_text())["spec"]["budget"] == 5.0


def test_a_run_whose_last_evaluation_gives_another_loss_is_refused(tmp_path, monkeypatch):
    spec = _interrupted(tmp_path)
    last = read_trace(tmp_path / spec.path / "trace.jsonl")[-1]
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT_AT", repr(last["config"]["x1"]))  # not in the
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "0.25")  # signature: only this point moves
    result = execute_run(spec, tmp_path)
    assert result["status"] == "failed"
    assert str(tmp_path / spec.path) in result["error"]
    assert (f"evaluation 4 of the trace, evaluated again on resume, gives loss "
            f"{last['loss'] + 0.25!r}, but the trace recorded {last['loss']!r}"
            in result["error"])  # fmt: skip


def test_a_resumed_run_whose_objective_is_unchanged_goes_on(tmp_path):
    spec = _interrupted(tmp_path)
    result = execute_run(spec, tmp_path)
    assert result["status"] == "finished" and result["replayed"] == 5 and result["trials"] == 8


def test_other_package_versions_are_a_warning_recorded_in_run_json(tmp_path, capsys):
    spec = _interrupted(tmp_path)
    path = _recorded_with(tmp_path, spec, "numpy", "1.0.0")
    assert execute_run(spec, tmp_path)["status"] == "finished"
    assert f"numpy 1.0.0 -> {version('numpy')}" in capsys.readouterr().err
    (resumed,) = json.loads(path.read_text())["resumed"]
    assert resumed["packages"] == {"numpy": ["1.0.0", version("numpy")]}


def test_a_run_made_before_signatures_gets_one_when_resumed(tmp_path):
    spec = _interrupted(tmp_path)
    path = tmp_path / spec.path / "run.json"
    meta = json.loads(path.read_text())
    signature = meta["benchmark"].pop("signature")
    path.write_text(json.dumps(meta))
    assert execute_run(spec, tmp_path)["status"] == "finished"
    assert json.loads(path.read_text())["benchmark"]["signature"] == signature


@pytest.mark.parametrize(("optimizer", "library"), [("skopt-gp", "scikit-optimize"),
                                                    ("random", "ConfigSpace")])  # fmt: skip
def test_the_packages_compared_are_numpy_scipy_numba_and_the_optimizers_library(optimizer, library):
    assert result_packages(optimizer) == ("numpy", "scipy", "numba", library)


def test_a_refused_resume_names_the_package_versions_that_changed(tmp_path, monkeypatch):
    spec = _interrupted(tmp_path)
    _recorded_with(tmp_path, spec, "numba", "0.1.0")
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "0.5")
    result = execute_run(spec, tmp_path)
    assert result["status"] == "failed" and "signature changed" in result["error"]
    assert f"perhaps why: numba 0.1.0 -> {version('numba')}" in result["error"]
