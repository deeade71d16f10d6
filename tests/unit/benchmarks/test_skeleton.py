"""benchmarks.skeleton: the skeleton benchmark's search box, start frames and deterministic
cost."""

import numpy as np
import pytest

from benchmarks import SkeletonBenchmark


@pytest.fixture(scope="module")
def tiny():
    return SkeletonBenchmark("tiny", profile="small")


def _median_ratio(log_scale: bool) -> float:
    bench = SkeletonBenchmark("tiny", profile="small", log_scale=log_scale)
    space = bench.configuration_space()
    space.seed(0)
    names = bench.template.parameter_names
    b0 = bench.template.default_parameters()
    samples = np.array([[c[n] for n in names] for c in space.sample_configuration(2000)])
    return float(np.median(samples / b0))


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


def test_linear_box_samples_have_their_median_at_one_and_a_quarter_times_the_template():
    assert _median_ratio(False) == pytest.approx(1.25, abs=0.03)


def test_log_box_samples_have_their_median_at_the_template():
    assert _median_ratio(True) == pytest.approx(1.0, abs=0.03)


def test_log_box_keeps_the_paper_bounds_and_names_itself():
    bench = SkeletonBenchmark("tiny", profile="small", log_scale=True)
    b0 = bench.template.default_parameters()
    for name, v in zip(bench.template.parameter_names, b0, strict=True):
        hp = bench.configuration_space()[name]
        assert hp.log and hp.lower == pytest.approx(0.5 * v) and hp.upper == pytest.approx(2 * v)
    assert bench.name.endswith("-log") and bench.meta["log_scale"] is True


def test_a_marker_set_benchmark_simulates_with_the_set_tracks_told_it_and_names_itself():
    bench = SkeletonBenchmark("male", profile="small", markerset="lowerbody")
    assert bench.name == "skeleton-male-eq4-lowerbody"
    assert all(r.meta["markerset"] == "lowerbody" for r in bench.recordings)
    ev = bench.evaluate(bench.configuration_space().get_default_configuration(),
                        instance=bench.instances[0])  # fmt: skip
    assert ev.info["mean_cov"] < 0.1  # the unmarked arms and head are not counted


def test_a_marker_set_that_does_not_fit_the_template_is_refused_at_once():
    with pytest.raises(ValueError, match="is not in template 'sheep'"):
        SkeletonBenchmark("sheep", profile="small", markerset="dense")


# ----- fidelities ----------------------------------------------------------------------
def test_a_frames_fidelity_scores_a_prefix_exactly_as_the_full_track_scores_it(tiny):
    from tracker.tracking.track import ALPHA, TERMS, track

    cfg = tiny.configuration_space().get_default_configuration()
    inst = tiny.instances[0]
    rec = tiny._by_name[inst]
    full = track(rec, tiny.template.skeleton([cfg[n] for n in tiny.template.parameter_names]))
    ev = tiny.evaluate(cfg, instance=inst, fidelity={"frames": 0.25})
    m = int(np.ceil(0.25 * len(full.terms["fhat"])))
    prefix = sum(a * np.mean(full.terms[k][:m]) for a, k in zip(ALPHA, TERMS, strict=True))
    assert ev.loss == pytest.approx(prefix, rel=1e-12)
    assert ev.cost < 0.3 * full.frames_tracked


def test_cost_grows_with_each_fidelity_and_the_default_is_the_full_evaluation(tiny):
    cfg = tiny.configuration_space().get_default_configuration()
    costs = [tiny.evaluate(cfg, fidelity={"frames": f}).cost for f in (0.1, 0.5, 1.0)]
    assert costs[0] < costs[1] < costs[2] == tiny.evaluate(cfg).cost
    one = tiny.evaluate(cfg, fidelity={"instances": 1})
    assert one.cost < costs[2] and one.loss == tiny.evaluate(cfg, instance=tiny.instances[0]).loss


def test_an_unknown_or_out_of_range_fidelity_is_refused_by_name(tiny):
    from benchmarks.base import ConfigurationError

    cfg = tiny.configuration_space().get_default_configuration()
    with pytest.raises(ConfigurationError, match="unknown fidelities \\['epochs'\\]"):
        tiny.evaluate(cfg, fidelity={"epochs": 3})
    with pytest.raises(ConfigurationError, match="fidelity frames=1.5 outside"):
        tiny.evaluate(cfg, fidelity={"frames": 1.5})


def test_the_nominal_cost_at_a_fidelity_is_what_the_evaluation_there_costs(tiny):
    cfg = dict(tiny.configuration_space().get_default_configuration())
    for fidelity in ({"frames": 0.1}, {"frames": 0.5, "instances": 1}, None):
        ev = tiny.evaluate(cfg, fidelity=fidelity)
        assert tiny.nominal_cost(cfg, None, fidelity) == ev.cost


def test_fewer_frames_reduce_the_loss_fewer_recordings_do_not(tiny):
    assert tiny.reduces({"frames": 0.5})
    assert not tiny.reduces({"instances": 1})
    assert not tiny.reduces({"frames": 1.0}) and not tiny.reduces(None)
