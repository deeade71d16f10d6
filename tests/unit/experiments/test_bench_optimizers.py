"""experiments.bench_optimizers: the optimizer overhead benchmark."""


def test_the_optimizer_overhead_benchmark_reports_ask_and_tell_times():
    from experiments.bench_optimizers import run_benchmark

    out = run_benchmark(names=["random"], repeats=2)
    assert out["random"]["median_ask_s"] >= 0 and out["random"]["first_200_s"] > 0
