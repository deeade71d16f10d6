"""Stage 4 of bonebench: the study runner. It reads a study file, runs every (set,
optimizer, seed) in its own process, locally or on a Dask cluster, and writes one trace per
run that the analysis reads. It knows benchmarks and optimizers; they know nothing of it."""

from runner.schedule import StudySummary, run_study
from runner.study import RunSpec, Study, StudyError, load_study
from runner.trace import deterministic_view, read_trace

__all__ = [
    "RunSpec",
    "Study",
    "StudyError",
    "StudySummary",
    "deterministic_view",
    "load_study",
    "read_trace",
    "run_study",
]
