"""Checks before a run is resumed or continued: is its objective still the one its trace
was made with? The tracker is deterministic, so the checks expect bit-identical losses:

- the benchmark's signature (:mod:`benchmarks.signature`) must equal the one in
  ``run.json``, else the run is refused (the folder, the configuration and instance, both
  losses);
- the last evaluation of the trace that did not crash is evaluated again and must give the
  recorded loss, else the run is refused (the folder, the evaluation, both losses);
- the versions of the packages that affect results (numpy, scipy, numba, the optimizer's
  primary library) are compared with the recorded ones. A difference is a warning, printed
  once per study invocation and recorded in ``run.json`` under ``resumed``, not an error:
  what a version could break is checked directly, bit for bit (the replayed suggestions,
  the signature, the last evaluation), and refusing on a version string would strand runs
  after an upgrade that changed nothing. What is left, that the rest of the run would not
  be reproduced from scratch in one environment, is what the record says.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from runner.study import RunSpec, StudyError

__all__ = [
    "ResumeError",
    "check_last_evaluation",
    "check_signature",
    "listed",
    "package_changes",
    "packages_warning",
    "result_packages",
]

RESULT_PACKAGES = ("numpy", "scipy", "numba")


class ResumeError(StudyError):
    """Resuming, the objective is not the one the run's trace was made with."""


@cache
def result_packages(optimizer: str) -> tuple[str, ...]:
    """Distributions whose version may change a run's results: numpy, scipy, numba and the
    one of the optimizer's ``primary_import``."""
    from optimizers.registry import get_optimizer

    dist = get_optimizer(optimizer).primary_distribution()
    return tuple(dict.fromkeys([*RESULT_PACKAGES, *([dist] if dist else [])]))


def package_changes(recorded: dict, now: dict, packages) -> dict[str, list]:
    """``{package: [recorded version, version now]}`` of ``packages`` that differ between
    two ``environment()`` records (a package the older record lacks is not compared)."""
    old, new = recorded.get("packages", {}), now.get("packages", {})
    return {p: [old[p], new.get(p)] for p in packages if p in old and old[p] != new.get(p)}


def listed(changes: dict[str, list]) -> str:
    """``numpy 2.3.0 -> 2.4.6, scipy ...``: the package changes as a reader wants them."""
    return ", ".join(f"{p} {a} -> {b}" for p, (a, b) in sorted(changes.items()))


def packages_warning(changes: dict[str, list], runs: int) -> str:
    """The warning of resuming ``runs`` runs with the versions ``changes``."""
    return (f"warning: {runs} run(s) resume with other versions than they started with "
            f"({listed(changes)}); resuming, since the replay, the signature and the last "
            "evaluation are checked bit for bit, but such a run is not reproducible in one "
            "environment (recorded in its run.json under 'resumed')")  # fmt: skip


def check_signature(folder: Path, recorded: dict | None, now: dict) -> None:
    """Refuse unless the benchmark's signature ``now`` equals the ``recorded`` one (a run
    made before signatures were recorded has none: nothing to compare)."""
    from benchmarks.signature import signature_changes

    changes = signature_changes(recorded, now) if recorded is not None else []
    if changes:
        more = f"; and {len(changes) - 5} more" if len(changes) > 5 else ""
        shown = "; ".join(changes[:5]) + more
        raise ResumeError(
            f"{folder}: the benchmark's signature changed since the run started ({shown}): "
            "the objective is not the one its trace was made with, so the run cannot be "
            "resumed or continued (its trace is kept as it is); restore what changed, or "
            "give the study another name"
        )


def check_last_evaluation(folder: Path, bench, spec: RunSpec, records: list[dict]) -> None:
    """Evaluate the trace's last evaluation that did not crash again; refuse unless it gives
    the recorded loss bit for bit."""
    last = next((r for r in reversed(records) if r["status"] == "ok"), None)
    if last is None:
        return
    try:
        loss = bench.evaluate(last["config"], instance=last["instance"], seed=spec.seed,
                              fidelity=last.get("fidelity")).loss  # fmt: skip
    except Exception as exc:  # a crash now where the trace has a loss is a mismatch too
        loss = f"{type(exc).__name__}: {exc}"
    if loss != last["loss"]:
        raise ResumeError(
            f"{folder}: evaluation {last['trial']} of the trace, evaluated again on resume, "
            f"gives loss {loss!r}, but the trace recorded {last['loss']!r}: the objective "
            "is not the one the trace was made with, so the run cannot be resumed or "
            "continued (its trace is kept as it is)"
        )
