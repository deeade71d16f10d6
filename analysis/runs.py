"""Read a study's results folder: every run's spec, trace and result (format: README,
"Results format"). The analysis reads only these files; it never runs an optimizer."""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path

from runner.study import RunSpec
from runner.trace import read_trace

__all__ = ["Run", "incumbent_changes", "load_runs"]


@dataclass
class Run:
    folder: Path
    spec: RunSpec
    records: list[dict]
    result: dict | None  # None while running, or if its process died before writing it
    benchmark: dict  # the benchmark's meta, from run.json
    environment: dict

    @property
    def status(self) -> str:
        return self.result["status"] if self.result else "unfinished"


def load_runs(root: str | Path) -> list[Run]:
    """Every run under ``root`` (folders holding a ``run.json``), sorted by path."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such results folder")
    runs = []
    for run_json in sorted(root.glob("*/*/*/run.json")):
        folder = run_json.parent
        meta = json.loads(run_json.read_text())
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            records = read_trace(folder / "trace.jsonl")
        for w in caught:
            warnings.warn(str(w.message), w.category, stacklevel=2)
        try:
            result = json.loads((folder / "result.json").read_text())
        except FileNotFoundError:
            result = None
        runs.append(Run(folder, RunSpec.from_dict(meta["spec"]), records, result,
                        meta.get("benchmark", {}), meta.get("environment", {})))  # fmt: skip
    return runs


def incumbent_changes(records: list[dict]) -> list[tuple[float, dict]]:
    """(budget spent, configuration) each time the run's incumbent changed, in order."""
    out, last = [], None
    for r in records:
        inc = r.get("incumbent")
        if inc is not None and inc != last:
            out.append((float(r["spent"]), inc))
            last = inc
    return out
