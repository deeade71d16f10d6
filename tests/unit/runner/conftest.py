"""Shared by the runner tests."""

import dataclasses

import pytest

from runner.execute import execute_run
from runner.study import RunSpec


@pytest.fixture
def continued(tmp_path):
    """A random-search run on Branin to a budget of 5, then continued to 12: (results
    root, the spec of 12, the first run's result)."""
    spec = RunSpec(study="s", set_name="branin", optimizer="random", seed_index=0, seed=3,
                   budget=5.0, benchmark="branin")  # fmt: skip
    first = execute_run(spec, tmp_path)
    spec = dataclasses.replace(spec, budget=12.0)
    execute_run(spec, tmp_path)
    return tmp_path, spec, first
