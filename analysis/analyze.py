"""``bonebench analyze RESULTS``: from a study's traces to the paper's figures and tables.

Each step is a function on the results folder's runs, callable from Python to redo one
plot. :func:`analyze` chains them: load runs, validate incumbents on every recording
(cached), then Fig. 2, Table I, Table II, Fig. 3, Fig. 4, pictures, and the report.
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis.curves import Curve
from analysis.runs import Run, incumbent_changes, load_runs
from analysis.validate import Validator, reference_configs

__all__ = ["Findings", "analyze", "collect", "curves_of", "redo"]

SECONDS_PER_FRAME = 200.0 / 6000.0  # paper: 150 to 250 s per recording of ~6,000 frames


@dataclass
class RunSet:
    """Runs of one set (same benchmark): the curves' panel, a row of Table I."""

    name: str
    runs: list[Run]
    instances: tuple[str, ...]
    references: dict[str, dict] = field(default_factory=dict)  # label -> configuration

    @property
    def spec(self):
        return self.runs[0].spec


@dataclass
class Findings:
    """Everything the report shows: numbers and the files written."""

    root: Path
    sets: dict[str, RunSet]
    curves: dict[str, dict[str, list[Curve]]]  # set -> optimizer -> curves
    reference_losses: dict[str, dict[str, float]]  # set -> label -> validated loss
    files: dict[str, list[Path]] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)
    numbers: dict = field(default_factory=dict)
    tracked_for_validation: int = 0


def collect(root: str | Path, workers: int | None = None, progress: bool = True):
    """Runs grouped by set, every incumbent and reference validated; (sets, validator)."""
    root = Path(root)
    runs = [r for r in load_runs(root) if r.records]
    if not runs:
        raise FileNotFoundError(f"{root}: no runs with a trace; run a study first")
    by_set: dict[str, list[Run]] = defaultdict(list)
    for r in runs:
        by_set[r.spec.set_name].append(r)
    validator = Validator(root, workers=workers)
    sets = {}
    for name, members in sorted(by_set.items()):
        instances = tuple(members[0].benchmark.get("instances", ()))
        rs = RunSet(name, members, instances)
        for r in members:
            validator.learn(r.spec, instances, r.records)
        for r in members:
            for _, config in incumbent_changes(r.records):
                validator.need(r.spec, config)
        if rs.spec.benchmark == "skeleton":
            rs.references = reference_configs(rs.spec, root)
            for config in rs.references.values():
                validator.need(rs.spec, config)
        sets[name] = rs
    validator.run(progress=progress)
    return sets, validator


def curves_of(rs: RunSet, validator: Validator) -> dict[str, list[Curve]]:
    """Validated incumbent curves of a set's finished runs, by optimizer."""
    out: dict[str, list[Curve]] = defaultdict(list)
    for r in rs.runs:
        if r.status != "finished":
            continue
        changes = incumbent_changes(r.records)
        if not changes:
            continue
        spent = np.array([s for s, _ in changes])
        loss = np.array([validator.loss(r.spec, c) for _, c in changes])
        out[r.spec.optimizer].append(
            Curve(rs.name, r.spec.optimizer, r.spec.seed_index, spent, loss, r.spec.budget)
        )
    return dict(out)


def best_run(rs: RunSet, validator: Validator, optimizer: str | None = None):
    """(run, final incumbent, validated loss) of the set's best finished run; SMAC's when
    ``optimizer="smac"`` and it ran (the paper uses SMAC's skeleton from Table II on)."""
    candidates = []  # (run, final incumbent)
    for r in rs.runs:
        changes = incumbent_changes(r.records) if r.status == "finished" else []
        if changes:
            candidates.append((r, changes[-1][1]))
    if optimizer is not None and any(r.spec.optimizer == optimizer for r, _ in candidates):
        candidates = [(r, c) for r, c in candidates if r.spec.optimizer == optimizer]
    if not candidates:
        return None
    scored = [(validator.loss(r.spec, c), r.spec.seed_index, r, c) for r, c in candidates]
    loss, _, run, config = min(scored, key=lambda t: (t[0], t[1]))
    return run, config, loss


def _findings(root, sets, validator) -> Findings:
    curves = {n: curves_of(s, validator) for n, s in sets.items()}
    ref_losses = {
        n: {label: validator.loss(s.spec, c) for label, c in s.references.items()}
        for n, s in sets.items()
    }
    return Findings(Path(root), sets, curves, ref_losses)


def _main_sets(sets):
    """Sets of Fig. 2 and Table I: the Eq. 4 sets without a start frame."""
    return {n: s for n, s in sets.items() if s.spec.objective == "eq4" and not s.spec.start_frame}


def analyze(root: str | Path, out: str | Path | None = None, workers: int | None = None,
            progress: bool = True) -> Findings:  # fmt: skip
    """Every figure and table of the paper for the study in ``root``, and the report."""
    from analysis import figures
    from analysis.report import write_report

    root = Path(root)
    out = Path(out) if out is not None else root / "report"
    out.mkdir(parents=True, exist_ok=True)
    sets, validator = collect(root, workers=workers, progress=progress)
    findings = _findings(root, sets, validator)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # NaN quantiles early in the budget
        figures.fig2(findings, out, _main_sets(sets))
        figures.table1(findings, out, _main_sets(sets))
        figures.table2(findings, out, validator)
        figures.fig3(findings, out, validator, _main_sets(sets))
        figures.fig4(findings, out, validator)
        figures.pictures(findings, out, validator, _main_sets(sets))
    findings.tracked_for_validation = validator.tracked
    write_report(findings, out)
    return findings


FIGURES = ("fig2", "table1", "table2", "fig3", "fig4", "pictures")


def redo(root: str | Path, which: str, out: str | Path | None = None, progress: bool = False):
    """One figure or table of the report, from a results folder:
    ``redo("results/default", "fig3", out="my_plots")``; returns the files written."""
    from analysis import figures

    if which not in FIGURES:
        raise ValueError(f"unknown figure {which!r}; known: {', '.join(FIGURES)}")
    root = Path(root)
    out = Path(out) if out is not None else root / "report"
    out.mkdir(parents=True, exist_ok=True)
    sets, validator = collect(root, progress=progress)
    f = _findings(root, sets, validator)
    fn = getattr(figures, which)
    main = _main_sets(sets)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if which in ("fig2", "table1"):
            fn(f, out, main)
        elif which in ("fig3", "pictures"):
            fn(f, out, validator, main)
        else:
            fn(f, out, validator)
    return [p for k, paths in f.files.items() if k.startswith(which) for p in paths]
