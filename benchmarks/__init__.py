"""Stage 2 of bonebench: the tracker as a black box behind one benchmark interface, and
cheap analytic benchmarks. Benchmarks know the tracker; they know nothing of optimizers."""

from benchmarks.analytic import Branin, Hartmann6, MultiFidelityBranin, ShiftedQuadratic
from benchmarks.base import Benchmark, ConfigurationError, Evaluation
from benchmarks.skeleton import SkeletonBenchmark

__all__ = [
    "Benchmark",
    "Branin",
    "ConfigurationError",
    "Evaluation",
    "Hartmann6",
    "MultiFidelityBranin",
    "ShiftedQuadratic",
    "SkeletonBenchmark",
]
