"""The benchmark interface: spaces, validation, instances, deterministic cost."""

import numpy as np
import pytest

from benchmarks import Branin, ConfigurationError, Hartmann6, ShiftedQuadratic, SkeletonBenchmark
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def tiny():
    return SkeletonBenchmark("tiny", profile="small")


def test_branin_and_hartmann6_reach_their_known_minima():
    assert Branin().evaluate({"x1": np.pi, "x2": 2.275}).loss == pytest.approx(0.397887, abs=1e-5)
    x = [0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573]
    h = Hartmann6().evaluate({f"x{i}": v for i, v in enumerate(x)})
    assert h.loss == pytest.approx(-3.32237, abs=1e-4)


def test_evaluation_has_hpobench_shape():
    d = Branin().evaluate({"x1": 0.0, "x2": 0.0}).as_dict()
    assert set(d) == {"function_value", "cost", "info"} and d["cost"] == 1.0
    assert d["info"]["cpu_time"] >= 0.0


@pytest.mark.parametrize(
    "config, message",
    [
        ({"x1": 0.0}, "missing parameters \\['x2'\\]"),
        ({"x1": 0.0, "x2": 0.0, "x3": 1.0}, "unknown parameters \\['x3'\\]"),
        ({"x1": 11.0, "x2": 0.0}, "x1=11.0 outside \\[-5.0, 10.0\\]"),
        ({"x1": float("nan"), "x2": 0.0}, "x1=nan outside"),
    ],
)
def test_bad_configurations_are_clear_errors(config, message):
    with pytest.raises(ConfigurationError, match=message):
        Branin().evaluate(config)


def test_no_instance_means_the_mean_over_instances():
    q = ShiftedQuadratic(n_instances=4, dim=2, seed=1)
    cfg = {"x0": 0.1, "x1": -0.2}
    each = [q.evaluate(cfg, instance=i).loss for i in q.instances]
    both = q.evaluate(cfg)
    assert both.loss == pytest.approx(np.mean(each))
    assert both.cost == 4.0 and set(both.info["instances"]) == set(q.instances)


def test_unknown_instance_is_a_clear_error():
    with pytest.raises(ConfigurationError, match="unknown instance 'q9'"):
        ShiftedQuadratic(n_instances=2).evaluate({"x0": 0, "x1": 0, "x2": 0}, instance="q9")


def test_skeleton_space_is_half_to_twice_the_template():
    sheep = SkeletonBenchmark("sheep", profile="small")
    space = sheep.configuration_space(seed=0)
    assert len(list(space.keys())) == 24
    hp = space["length_femur"]
    assert (hp.lower, hp.upper) == pytest.approx((0.5 * 0.21, 2 * 0.21))
    human = SkeletonBenchmark("male", profile="small")
    assert len(list(human.configuration_space().keys())) == 18
    assert sheep.instances == ("sheep_00", "sheep_01")


def test_start_frame_joins_the_space_for_a_single_recording():
    from tracker.synthetic.simulate import simulate_recording

    rec = simulate_recording("sheep", 0, "small", 0)
    bench = SkeletonBenchmark("sheep", start_frame=True, recordings=[rec])
    hp = bench.configuration_space()["start_frame"]
    manual = rec.truth.manual_start_frame
    assert (hp.lower, hp.upper) == (max(0, manual - 1000), min(rec.n_frames - 1, manual + 500))


def test_several_recordings_get_one_start_frame_each_used_on_its_own_recording():
    bench = SkeletonBenchmark("tiny", start_frame=True, profile="small")
    space = bench.configuration_space()
    names = [f"start_frame:{r}" for r in bench.instances]
    assert all(n in space for n in names) and "start_frame" not in space
    cfg = dict(space.get_default_configuration())
    cfg[names[0]], cfg[names[1]] = 7, 11
    assert bench.evaluate(cfg, instance=bench.instances[1]).info["start_frame"] == 11
    assert bench.evaluate(cfg, instance=bench.instances[0]).info["start_frame"] == 7


def test_start_at_fixes_the_start_of_every_recording():
    bench = SkeletonBenchmark("tiny", profile="small", start_at=5)
    cfg = dict(bench.configuration_space().get_default_configuration())
    assert bench.evaluate(cfg, instance=bench.instances[0]).info["start_frame"] == 5
    with pytest.raises(ValueError, match="start frame 100000 outside"):
        SkeletonBenchmark("tiny", profile="small", start_at=100_000)


def test_skeleton_cost_is_frames_tracked_and_deterministic(tiny):
    cfg = dict(tiny.configuration_space().get_default_configuration())
    a = tiny.evaluate(cfg, instance="tiny_00")
    b = tiny.evaluate(cfg, instance="tiny_00")
    assert a.loss == b.loss and a.cost == b.cost
    assert a.cost == a.info["frames"] > 0
    assert {"mean_fhat", "mean_cy", "mean_uo", "mean_cov", "labeling_accuracy"} <= set(a.info)


def test_skeleton_default_configuration_beats_a_bad_one(tiny):
    space = tiny.configuration_space()
    good = tiny.evaluate(dict(space.get_default_configuration()))
    bad = tiny.evaluate({n: space[n].lower for n in space.keys()})
    assert good.loss < bad.loss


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
