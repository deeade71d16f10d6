"""Find benchmarks by name, as optimizers are found: the built-in table, entry points (group
``bonebench.benchmarks``), or a ``module:Class`` path, so a benchmark can live in another
package. The runner and the study reader ask here; nothing else keeps a list of names."""

from __future__ import annotations

from importlib.metadata import entry_points

from benchmarks.base import Benchmark
from bonebench.errors import BonebenchError
from bonebench.plugins import checked, load_class

__all__ = ["BUILTIN", "BenchmarkError", "available", "get_benchmark"]

ENTRY_POINT_GROUP = "bonebench.benchmarks"

# Built-in names and their classes, as ``module:Class`` (pyproject.toml declares the same
# entry points; this table makes them work without installing the package).
BUILTIN = {
    "skeleton": "benchmarks.skeleton:SkeletonBenchmark",
    "branin": "benchmarks.analytic:Branin",
    "branin-mf": "benchmarks.analytic:MultiFidelityBranin",
    "hartmann6": "benchmarks.analytic:Hartmann6",
    "shifted-quadratic": "benchmarks.analytic:ShiftedQuadratic",
    "surrogate": "benchmarks.surrogate:SurrogateBenchmark",
}


class BenchmarkError(BonebenchError, ValueError):
    """A benchmark name that names no benchmark, or a class that is not one."""


def available() -> list[str]:
    """Every name :func:`get_benchmark` knows: built-ins first, then entry points."""
    extra = {ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)} - set(BUILTIN)
    return [*BUILTIN, *sorted(extra)]


def get_benchmark(name: str) -> type[Benchmark]:
    """The benchmark class for ``name``: a built-in, an entry point, or ``module:Class``."""
    if name in BUILTIN:
        return load_class(BUILTIN[name], Benchmark, BenchmarkError, name)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return checked(ep.load(), Benchmark, BenchmarkError, name)
    if ":" in name:
        return load_class(name, Benchmark, BenchmarkError)
    raise BenchmarkError(f"unknown benchmark {name!r}; known: {', '.join(available())}, or a "
                         "'module:Class' path to a Benchmark subclass")  # fmt: skip
