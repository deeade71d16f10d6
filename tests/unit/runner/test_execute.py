"""runner.execute: a study set's benchmark built from its options."""

from runner.study import study_from_dict
from runner.trace import read_trace


def test_a_set_of_your_own_recordings_needs_no_dataset(tmp_path):
    from runner.execute import make_benchmark
    from tracker.io.recording import save_recording
    from tracker.synthetic.simulate import simulate_recording

    files = [str(save_recording(simulate_recording("tiny", i, "small", 0), tmp_path / f"r{i}.npz"))
             for i in range(2)]  # fmt: skip
    raw = {"budget": 100, "optimizers": ["random"], "seeds": 1,
           "sets": [{"name": "mine", "benchmark_options": {"recordings": files,
                                                           "template": "tiny"}}]}  # fmt: skip
    study = study_from_dict(raw)
    assert study.runs[0].dataset is None and not study.recordings_needed()
    bench = make_benchmark(study.runs[0], tmp_path)
    assert bench.instances == ("tiny_00", "tiny_01") and bench.template.name == "tiny"


def test_a_run_continued_to_a_larger_budget_records_the_new_budget(continued):
    import json

    root, spec, _ = continued
    run = json.loads((root / spec.path / "run.json").read_text())
    assert run["spec"]["budget"] == 12.0
    assert run["continued"][0]["budget"] == 5.0  # the earlier budget stays on record


def test_a_crashed_evaluation_costs_the_frames_it_would_have_tracked(tmp_path):
    from runner.execute import execute_run, make_benchmark
    from runner.study import RunSpec

    options = {"dataset": "tiny", "profile": "small", "start_at": 100}
    spec = RunSpec(study="s", set_name="tiny", optimizer="random", seed_index=0, seed=3,
                   budget=1.0, benchmark="tests.runner_plugins:CrashingSkeleton",
                   benchmark_options=options)  # fmt: skip
    execute_run(spec, tmp_path)
    (crash,) = read_trace(tmp_path / spec.path / "trace.jsonl")
    recordings = make_benchmark(spec, tmp_path).recordings
    assert crash["status"] == "crashed"
    assert crash["cost"] == sum(r.n_frames - 100 for r in recordings)


def test_a_new_run_records_its_benchmarks_signature_in_run_json(continued):
    import json

    from benchmarks import Branin
    from benchmarks.signature import signature

    root, spec, _ = continued
    run = json.loads((root / spec.path / "run.json").read_text())
    assert run["benchmark"]["signature"] == signature(Branin())


# ----- multi-fidelity optimizers ----------------------------------------------------------
def _mf_spec(budget, **fields):
    from runner.study import RunSpec

    base = {"study": "s", "set_name": "mf", "optimizer": "hyperband", "seed_index": 0,
            "seed": 3, "budget": budget, "benchmark": "branin-mf"}  # fmt: skip
    return RunSpec(**{**base, **fields})


def test_a_multi_fidelity_run_records_each_trials_fidelity_and_is_charged_its_cost(tmp_path):
    from runner.execute import execute_run

    spec = _mf_spec(6.0)
    result = execute_run(spec, tmp_path)
    trace = read_trace(tmp_path / spec.path / "trace.jsonl")
    budgets = [r["fidelity"]["budget"] for r in trace]
    assert sorted({round(b, 9) for b in budgets}) == [round(1 / 9, 9), round(1 / 3, 9), 1.0]
    assert [r["cost"] for r in trace] == budgets  # Branin-MF costs its budget
    assert [r["reduced"] for r in trace] == [b < 1.0 for b in budgets]
    assert result["best_loss"] == min(r["loss"] for r in trace if not r["reduced"])


def test_a_multi_fidelity_run_resumed_gives_the_trace_of_a_run_never_stopped(tmp_path):
    import dataclasses

    from runner.execute import execute_run
    from runner.trace import deterministic_view

    spec = _mf_spec(3.0)
    execute_run(spec, tmp_path / "stopped")
    longer = dataclasses.replace(spec, budget=6.0)
    execute_run(longer, tmp_path / "stopped")
    execute_run(longer, tmp_path / "whole")
    stopped = read_trace(tmp_path / "stopped" / spec.path / "trace.jsonl")
    whole = read_trace(tmp_path / "whole" / spec.path / "trace.jsonl")
    assert len(stopped) > 12 and deterministic_view(stopped) == deterministic_view(whole)


def test_a_crash_at_a_lower_fidelity_costs_the_frames_of_that_fidelity(tmp_path):
    from runner.execute import execute_run, make_benchmark

    options = {"dataset": "tiny", "profile": "small"}
    spec = _mf_spec(1.0, benchmark="tests.runner_plugins:CrashingSkeleton",
                    benchmark_options=options)  # fmt: skip
    execute_run(spec, tmp_path)
    (crash,) = read_trace(tmp_path / spec.path / "trace.jsonl")
    plain = _mf_spec(1.0, benchmark="benchmarks.skeleton:SkeletonBenchmark",
                     benchmark_options=options)  # fmt: skip
    working = make_benchmark(plain, tmp_path)
    assert crash["status"] == "crashed" and crash["reduced"]
    assert crash["cost"] == working.evaluate(crash["config"], fidelity=crash["fidelity"]).cost
