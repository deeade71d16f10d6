"""The skeleton benchmark's search box, on the paper's linear scale or on a log scale."""

import numpy as np
import pytest

from benchmarks import SkeletonBenchmark


def _median_ratio(log_scale: bool) -> float:
    bench = SkeletonBenchmark("tiny", profile="small", log_scale=log_scale)
    space = bench.configuration_space()
    space.seed(0)
    names = bench.template.parameter_names
    b0 = bench.template.default_parameters()
    samples = np.array([[c[n] for n in names] for c in space.sample_configuration(2000)])
    return float(np.median(samples / b0))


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
