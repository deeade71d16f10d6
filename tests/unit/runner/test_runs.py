"""runner.runs: reading a results folder."""

import json

from runner.runs import load_runs


def test_a_run_continued_to_a_larger_budget_is_read_with_that_budget(continued):
    root, _, _ = continued
    (run,) = load_runs(root)
    assert run.spec.budget == 12.0 and run.result["budget"] == 12.0


def test_a_continued_run_without_its_new_result_is_unfinished(continued):
    # a continuation killed before it wrote result.json leaves the earlier, shorter one
    root, spec, first = continued
    (root / spec.path / "result.json").write_text(json.dumps(first))
    (run,) = load_runs(root)
    assert run.status == "unfinished"
