"""The surrogate benchmark (benchmarks.surrogate, runner.surrogate): learned from a
small real study of the tiny body, it has the real benchmark's space, recordings and costs,
follows the losses it learned, is rebuilt identically from the same traces, scores held-out
runs, and a study on it repeats itself."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import spearmanr

from benchmarks.base import ConfigurationError
from benchmarks.skeleton import SkeletonBenchmark
from benchmarks.surrogate import SurrogateBenchmark
from runner import read_trace, run_study
from runner.losses import record_losses
from runner.runs import run_sets
from runner.study import study_from_dict
from runner.surrogate import build_surrogate
from runner.trace import deterministic_view
from tests.conftest import ROOT

TINY = {"dataset": "tiny", "profile": "small"}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Random search, three seeds of about ten evaluations of both tiny recordings."""
    root = tmp_path_factory.mktemp("real")
    study = study_from_dict({"name": "real", "master_seed": 5, "seeds": 3, "budget": 6000,
                             "optimizers": ["random"], "sets": [TINY]})  # fmt: skip
    assert not run_study(study, root, workers=2, progress=False).failed
    return root


@pytest.fixture(scope="module")
def model_file(results):
    return build_surrogate(results).save(results / "surrogate.pkl")


def _trained_pairs(root):
    rs = run_sets(root)["tiny"]
    return {
        (ck, i): loss for r in rs.runs for ck, i, loss, _ in record_losses(r.records, rs.instances)
    }


def test_the_surrogate_has_the_real_benchmarks_space_recordings_and_costs(results, model_file):
    surrogate = SurrogateBenchmark(model_file, set="tiny")
    real = SkeletonBenchmark("tiny", profile="small")
    assert surrogate.configuration_space() == real.configuration_space()
    assert surrogate.instances == real.instances
    config = dict(real.configuration_space().get_default_configuration())
    for instance in real.instances:
        assert surrogate.evaluate(config, instance).cost == real.nominal_cost(config, instance)


def test_it_ranks_the_losses_it_learned_as_they_were(results, model_file):
    surrogate = SurrogateBenchmark(model_file, set="tiny")
    pairs = sorted(_trained_pairs(results).items())
    assert len(pairs) >= 50
    true = [loss for _, loss in pairs]
    pred = [surrogate.evaluate(json.loads(ck), i).loss for (ck, i), _ in pairs]
    assert spearmanr(pred, true).statistic > 0.8  # leaves of 3 points average neighbours


def test_a_surrogate_rebuilt_from_the_same_traces_is_the_same_file(results, model_file, tmp_path):
    again = build_surrogate(results).save(tmp_path / "again.pkl")
    assert again.read_bytes() == model_file.read_bytes()


def test_held_out_seeds_are_left_out_of_the_training_and_scored(results):
    model = build_surrogate(results, holdout_seeds=[2])
    tiny = model.sets["tiny"]
    rs = run_sets(results)["tiny"]
    held = {(ck, i) for r in rs.runs if r.spec.seed_index == 2
            for ck, i, _, _ in record_losses(r.records, rs.instances)}  # fmt: skip
    assert tiny.n_train == len(set(_trained_pairs(results)) - held)
    assert tiny.faithfulness["held_out"] == len(held)
    assert -1.0 <= tiny.faithfulness["spearman"] <= 1.0


def test_a_study_on_the_surrogate_repeats_itself(model_file, tmp_path):
    options = {"model": str(model_file), "set": "tiny"}
    raw = {"name": "sur", "master_seed": 1, "seeds": 1, "budget": 6000,
           "optimizers": ["smac", "hyperband"],  # racing on recordings; their fidelity
           "optimizer_options": {"smac": {"n_initial": 3}, "hyperband": {"eta": 2}},
           "sets": [{"name": "tiny", "benchmark": "surrogate",
                     "benchmark_options": options}]}  # fmt: skip
    traces = []
    for where in ("first", "second"):
        study = study_from_dict(raw)
        assert not run_study(study, tmp_path / where, workers=2, progress=False).failed
        traces.append([deterministic_view(read_trace(tmp_path / where / r.path / "trace.jsonl"))
                       for r in study.runs])  # fmt: skip
    assert traces[0] == traces[1]
    assert all(len(t) > 5 for t in traces[0])
    (k,) = [k for k, r in enumerate(study.runs) if r.optimizer == "hyperband"]
    hyperband = traces[0][k]
    assert {r["fidelity"]["instances"] for r in hyperband} == {1, 2}  # the recordings fidelity


def test_a_missing_model_or_set_is_refused_naming_it(model_file, tmp_path):
    with pytest.raises(ConfigurationError, match="no such surrogate model file"):
        SurrogateBenchmark(tmp_path / "none.pkl", set="tiny")
    (tmp_path / "junk.pkl").write_bytes(b"not a pickle")
    with pytest.raises(ConfigurationError, match="junk.pkl: not a surrogate model file"):
        SurrogateBenchmark(tmp_path / "junk.pkl", set="tiny")
    with pytest.raises(ConfigurationError, match="no set 'sheep'; it has \\['tiny'\\]"):
        SurrogateBenchmark(model_file, set="sheep")


def test_bonebench_surrogate_build_writes_the_model_and_reports_the_held_out_scores(results):
    out = results / "cli.pkl"
    done = subprocess.run(
        [sys.executable, "-m", "bonebench.cli", "surrogate", "build", str(results), "--out",
         str(out), "--holdout-seeds", "2", "--json"],
        capture_output=True, text=True, cwd=ROOT, check=True,
    )  # fmt: skip
    report = json.loads(done.stdout)
    assert report["model"] == str(out) and out.exists()
    assert set(report["sets"]["tiny"]) >= {"trained_on", "held_out", "spearman"}
    assert np.isfinite(report["sets"]["tiny"]["median_relative_error"])
