"""benchmarks.registry: built-in names, entry points, module paths, and clear errors."""

import pytest

from benchmarks import Branin, SkeletonBenchmark
from tests.conftest import ROOT


def test_builtin_benchmarks_are_found_by_name():
    from benchmarks.registry import get_benchmark

    assert get_benchmark("branin") is Branin
    assert get_benchmark("skeleton") is SkeletonBenchmark


def test_pyproject_declares_the_builtin_table_as_entry_points():
    import tomllib

    from benchmarks.registry import BUILTIN, ENTRY_POINT_GROUP

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert project["project"]["entry-points"][ENTRY_POINT_GROUP] == BUILTIN


def test_a_benchmark_published_as_an_entry_point_is_found(monkeypatch):
    from importlib.metadata import EntryPoint

    from benchmarks import registry
    from tests.runner_plugins import CrashingBranin

    published = EntryPoint(
        "crashy", "tests.runner_plugins:CrashingBranin", registry.ENTRY_POINT_GROUP
    )
    monkeypatch.setattr(registry, "entry_points", lambda group: [published])
    assert "crashy" in registry.available()
    assert registry.get_benchmark("crashy") is CrashingBranin


def test_a_benchmark_is_found_by_module_path():
    from benchmarks.registry import get_benchmark
    from tests.runner_plugins import CrashingBranin

    assert get_benchmark("tests.runner_plugins:CrashingBranin") is CrashingBranin


def test_an_unknown_benchmark_name_lists_the_known_ones():
    from benchmarks.registry import BenchmarkError, get_benchmark

    with pytest.raises(BenchmarkError, match="unknown benchmark 'rosenbrock'; known: skeleton"):
        get_benchmark("rosenbrock")


def test_a_class_that_is_no_benchmark_is_refused():
    from benchmarks.registry import BenchmarkError, get_benchmark

    with pytest.raises(BenchmarkError, match="not a bonebench Benchmark"):
        get_benchmark("tests.runner_plugins:CrashingOptimizer")
