"""`bonebench analyze` on a small real study: validation, every output file, the cache,
and a kill in the middle of the validation."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from analysis.analyze import analyze, collect, curves_of
from runner import read_trace, run_study
from runner.study import study_from_dict
from tests.conftest import ROOT

TINY = {"dataset": "tiny", "profile": "small"}


@pytest.fixture(scope="module")
def study_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("study")
    study = study_from_dict({
        "name": "mini", "master_seed": 3, "seeds": 2, "budget": 2000,
        "optimizers": ["random", "smac"],
        "sets": [
            {**TINY},
            {**TINY, "name": "tiny-eq3", "objective": "eq3", "optimizers": ["smac"]},
            {**TINY, "name": "tiny-start", "per_recording": True, "recordings": [0],
             "start_frame": True, "optimizers": ["smac"], "budget": 1000},
        ],
    })  # fmt: skip
    summary = run_study(study, root, workers=2, progress=False)
    assert not summary.failed
    return root


@pytest.fixture(scope="module")
def findings(study_root):
    from runner.retrack import prepare

    return analyze(study_root, tracked=prepare(study_root, progress=False))


def test_every_figure_table_and_report_file_is_written_and_not_empty(findings, study_root):
    out = study_root / "report"
    names = ["report.md", "report.html", "fig2.png", "fig2.pdf", "table1.md", "table1.tex",
             "table1.csv", "table2.md", "table2.tex", "table2.csv", "fig3_tiny.png",
             "fig3_tiny.pdf", "fig4_tiny.png", "fig4_tiny.pdf", "skeleton_tiny.png",
             "tracked_tiny.png", "ecdf.png", "ecdf.pdf", "ert.md", "ert.csv", "regret.png",
             "regret.pdf", "regret.csv", "timing.md", "timing.csv", "measures.json"]  # fmt: skip
    for name in names:
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    for name in names[2:]:
        if name.endswith(".png"):
            assert f"({name})" in report, name
    assert "<table>" in (out / "report.html").read_text()


def test_the_report_shows_the_viewer_page_of_the_tracked_frame_and_its_still(findings, study_root):
    from tracker.io.view import find_chromium

    out = study_root / "report"
    assert (out / "viewer_tiny.html").stat().st_size > 0
    report = (out / "report.md").read_text()
    assert "`viewer_tiny.html`" in report
    if find_chromium() is None:
        assert "apt-get install chromium" in report
    else:
        assert "(viewer_tiny.png)" in report and (out / "viewer_tiny.png").stat().st_size > 0


def _measures(study_root):
    import json

    return json.loads((study_root / "report" / "measures.json").read_text())


def test_the_ert_and_ecdf_written_agree_with_the_incumbent_curves(findings, study_root):
    import math

    from analysis.ecdf import expected_running_time

    tiny = _measures(study_root)["ecdf"]["tiny"]
    assert tiny["targets"]["2 x truth"] == pytest.approx(
        2 * findings.reference_losses["tiny"]["ground truth"]
    )
    for o, by in tiny["optimizers"].items():
        for label, r in by.items():
            ert = expected_running_time(findings.curves["tiny"][o], tiny["targets"][label])
            assert r["ert"] == (ert if math.isfinite(ert) else None), (o, label)
            assert r["ecdf"][-1] == pytest.approx(r["successes"] / r["runs"]), (o, label)


def test_random_search_has_normalized_regret_one_at_the_budget(findings, study_root):
    regret = _measures(study_root)["regret"]["tiny"]
    assert regret["at_budget"]["random"] == pytest.approx(1.0)
    assert regret["best_known"] <= min(c.final for cs in findings.curves["tiny"].values()
                                       for c in cs)  # fmt: skip


def test_seconds_per_evaluation_count_every_evaluation_of_the_traces(findings, study_root):
    timing = _measures(study_root)["timing"]["tiny"]
    for o, t in timing.items():
        runs = [r for r in findings.sets["tiny"].runs if r.spec.optimizer == o]
        assert t["evaluations"] == sum(len(r.records) for r in runs)
        assert t["optimizer_seconds"] > 0


def test_too_few_recordings_for_a_critical_difference_diagram_are_reported(findings, study_root):
    # one body, two recordings, two optimizers: no Friedman test is possible
    assert "critical_difference.png" not in {p.name for p in (study_root / "report").iterdir()}
    assert ("No critical-difference diagram: 2 recordings, and 2 optimizers ran"
            in (study_root / "report" / "report.md").read_text())  # fmt: skip


def test_incumbents_are_scored_on_every_recording(findings):
    """SMAC's incumbents may have been seen on one recording; the curve holds the mean over
    both, equal to a fresh evaluation of the same skeleton."""
    from benchmarks import SkeletonBenchmark
    from runner.runs import incumbent_changes

    bench = SkeletonBenchmark("tiny", profile="small")
    rs = findings.sets["tiny"]
    smac_runs = [r for r in rs.runs if r.spec.optimizer == "smac"]
    for curve, run in zip(findings.curves["tiny"]["smac"], smac_runs, strict=True):
        final = incumbent_changes(run.records)[-1][1]
        assert curve.final == pytest.approx(bench.evaluate(final).loss, rel=1e-12)


def test_table_one_has_every_optimizer_and_the_ground_truth(findings):
    table = findings.numbers["table1"]
    (row,) = table.rows
    assert set(row.means) == {"random", "smac"}
    assert row.references["gr.truth"] == pytest.approx(
        findings.reference_losses["tiny"]["ground truth"]
    )


def test_table_two_compares_eq3_and_eq4_skeletons(findings):
    rows = findings.numbers["table2"]
    assert set(rows["tiny"]) == {"eq3", "eq4"}
    assert all(rows["tiny"][k]["max"] >= rows["tiny"][k]["mean"] >= 0 for k in ("eq3", "eq4"))


def test_a_second_analysis_tracks_nothing(findings, study_root):
    from runner.validate import validate_results

    _, again_validated = validate_results(study_root, progress=False)
    assert again_validated.tracked == 0 and not again_validated.pending
    sets, validator = collect(study_root)
    again = {n: curves_of(s, validator) for n, s in sets.items()}
    assert [c.final for c in again["tiny"]["smac"]] == [
        c.final for c in findings.curves["tiny"]["smac"]
    ]


def test_one_figure_can_be_redone_from_the_results_folder(findings, study_root, tmp_path):
    from analysis.analyze import redo

    paths = redo(study_root, "fig3", out=tmp_path)
    assert sorted(p.name for p in paths) == ["fig3_tiny.pdf", "fig3_tiny.png"]
    assert all(p.stat().st_size > 0 for p in paths)
    with pytest.raises(ValueError, match="unknown figure 'fig9'"):
        redo(study_root, "fig9")


def test_a_script_without_a_main_guard_is_told_why_the_workers_died(tmp_path):
    # the validation pool spawns fresh interpreters, which import the calling script again
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "unguarded.py"
    script.write_text(
        "from runner.validate import Validator\n"
        "from runner.study import RunSpec\n"
        "spec = RunSpec(study='s', set_name='b', optimizer='random', seed_index=0, seed=0,\n"
        "               budget=1.0, benchmark='branin')\n"
        f"v = Validator({str(tmp_path / 'results')!r}, workers=1)\n"
        "v.learn(spec, ['default'], [])\n"
        "v.need(spec, {'x1': 0.0, 'x2': 1.0})\n"
        "v.run(progress=False)\n"
    )
    (tmp_path / "results").mkdir()
    repo = Path(__file__).resolve().parents[2]
    done = subprocess.run(
        [sys.executable, str(script)], cwd=repo, capture_output=True, text=True, timeout=300,
        env={"PYTHONPATH": str(repo), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert done.returncode != 0
    assert 'if __name__ == "__main__":' in done.stderr
    assert "validation.jsonl" in done.stderr


def _poll(path, lines, proc, timeout=120):
    """Wait until ``path`` holds ``lines`` complete lines (or ``proc`` ended)."""
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        if path.exists() and path.read_bytes().count(b"\n") >= lines:
            return
        time.sleep(0.02)


def _entries(records) -> dict:
    """validation.jsonl's records as {(benchmark, configuration, recording): loss}."""
    return {(r["benchmark"], r["config_key"], r["instance"]): r["loss"] for r in records}


def test_analyze_killed_while_validating_resumes_keeping_every_entry_and_tracking_none_twice(
    tmp_path, monkeypatch
):
    """`bonebench analyze` SIGKILLed in the middle of writing validation.jsonl, a torn line
    left at its end: validating again keeps every entry, tracks only what is missing, and
    ends with the entries of an undisturbed validation of the same study."""
    from runner.losses import config_key
    from runner.validate import validate_results

    study = study_from_dict({
        "name": "fault", "master_seed": 3, "seeds": 1, "budget": 24,
        "optimizers": ["tests.runner_plugins:OneInstanceOptimizer"],
        "sets": [{"benchmark": "tests.runner_plugins:SlowQuadratic", "name": "q"}],
    })  # fmt: skip
    root, whole = tmp_path / "killed", tmp_path / "whole"
    assert not run_study(study, root, workers=1, progress=False).failed
    shutil.copytree(root, whole)
    cache = root / "validation.jsonl"
    killed = subprocess.Popen(
        [sys.executable, "-m", "bonebench.cli", "analyze", str(root), "--quiet", "--workers",
         "1"], env={**os.environ, "PYTHONPATH": str(ROOT), "BONEBENCH_TEST_DELAY": "0.1"},
        cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    _poll(cache, 4, killed)
    os.killpg(killed.pid, signal.SIGKILL)  # the command and its validation worker
    killed.wait()
    assert killed.returncode == -signal.SIGKILL  # it was still validating
    kept = cache.read_bytes()
    with open(cache, "ab") as f:  # as if killed in the middle of writing a line
        f.write(b'{"benchmark":"{\\"benchmark\\": ')
    log = tmp_path / "evaluations.jsonl"
    monkeypatch.setenv("BONEBENCH_TEST_EVALUATIONS", str(log))  # the workers inherit it
    with pytest.warns(UserWarning, match="torn last line"):
        _, resumed = validate_results(root, workers=1, progress=False)  # what analyze does first
    monkeypatch.delenv("BONEBENCH_TEST_EVALUATIONS")
    validate_results(whole, workers=1, progress=False)
    records = read_trace(cache)
    final = _entries(records)
    assert final == _entries(read_trace(whole / "validation.jsonl"))
    assert len(records) == len(final)  # no entry twice
    assert cache.read_bytes().startswith(kept)  # nothing written before the kill lost
    assert (root / "validation.jsonl.torn").read_bytes().startswith(b'{"benchmark":')
    before = _entries(map(json.loads, kept.splitlines()))
    assert 4 <= len(before) < len(final)
    tracked = [(config_key(e["config"]), e["instance"]) for e in map(json.loads, open(log))]
    assert sorted(tracked) == sorted((ck, inst) for _, ck, inst in set(final) - set(before))
    assert resumed.tracked == len(tracked)
