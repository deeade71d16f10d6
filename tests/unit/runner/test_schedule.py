"""runner.schedule: the resume checks through a whole study, in the runs' own processes."""

import json
from importlib.metadata import version

from runner.schedule import run_study
from runner.study import study_from_dict


def _study(budget, seeds=2, benchmark="branin"):
    return study_from_dict({"name": "s", "master_seed": 7, "seeds": seeds, "budget": budget,
                            "optimizers": ["random"],
                            "sets": [{"name": "b", "benchmark": benchmark}]})  # fmt: skip


def test_other_package_versions_are_one_warning_for_all_the_runs_that_resume(tmp_path, capsys):
    run_study(_study(3), tmp_path, workers=2, progress=False)
    for spec in _study(3).runs:
        path = tmp_path / spec.path / "run.json"
        meta = json.loads(path.read_text())
        meta["environment"]["packages"]["scipy"] = "1.0.0"
        path.write_text(json.dumps(meta))
    capsys.readouterr()
    summary = run_study(_study(5), tmp_path, workers=2, progress=False)
    assert len(summary.finished) == 2
    out = capsys.readouterr().out
    assert out.count("warning:") == 1
    assert (
        f"2 run(s) resume with other versions than they started with (scipy 1.0.0 -> "
        f"{version('scipy')})" in out
    )


def test_a_study_whose_benchmark_changed_since_its_runs_started_is_refused(tmp_path, monkeypatch):
    study = _study(3, seeds=1, benchmark="tests.runner_plugins:DriftingBranin")
    run_study(study, tmp_path, progress=False)
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "0.5")  # the runs' processes inherit it
    summary = run_study(_study(5, seeds=1, benchmark="tests.runner_plugins:DriftingBranin"),
                        tmp_path, progress=False)  # fmt: skip
    (error,) = summary.failed.values()
    assert "the benchmark's signature changed" in error and "configuration 0 on default" in error
