"""analysis.analyze: what the analysis refuses to put together."""

import pytest

from analysis.analyze import collect
from runner.execute import execute_run
from runner.study import RunSpec, StudyError


def test_runs_of_one_set_made_with_different_signatures_are_refused(tmp_path, monkeypatch):
    def run(seed_index):
        spec = RunSpec(study="s", set_name="b", optimizer="random", seed_index=seed_index,
                       seed=seed_index, budget=3.0,
                       benchmark="tests.runner_plugins:DriftingBranin")  # fmt: skip
        execute_run(spec, tmp_path)

    run(0)
    monkeypatch.setenv("BONEBENCH_TEST_DRIFT", "0.5")  # the benchmark changed in between
    run(1)
    with pytest.raises(StudyError, match=r"set b: .* different benchmark signatures "
                       r"\(configuration 0 on default: loss [-\d.e]+ -> [-\d.e]+"):  # fmt: skip
        collect(tmp_path)
