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
