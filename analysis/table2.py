"""Table II: joint position difference [cm] between an optimized skeleton and the ground
truth, for the skeleton optimized under Meyer et al.'s loss (Eq. 3) and under ours (Eq. 4).

Both skeletons are put in the same fixed reference pose, every joint rotation identity and
the root at the origin ("root aligned"), so the difference reflects bone parameters only,
not tracking. The joints are the root plus every segment's end joint, as in
``tracker.tracking.evaluate.joint_positions``; the geometry is the body model's
(:mod:`tracker.body.compare`), read here, never tracked.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from pathlib import Path

from analysis.files import write_texts
from tracker.body.compare import joint_difference, reference_pose_joints

__all__ = [
    "LOSSES",
    "joint_difference",
    "reference_pose_joints",
    "table2_caption",
    "table2_csv",
    "table2_latex",
    "table2_markdown",
    "write_table2",
]

# Column groups of Table II: key in a row, heading.
LOSSES = (("eq3", "Meyer et al. Eq. (3)"), ("eq4", "ours Eq. (4)"))
STATS = ("mean", "std", "max")
MISSING = "-"


def table2_caption() -> str:
    return (
        "Joint position difference [cm] to the ground-truth skeleton (root aligned, "
        "reference pose), of the best skeleton found optimizing Meyer et al.'s measure "
        f"(Eq. (3)) and ours (Eq. (4)); {MISSING}: not available."
    )


def _cells(row: Mapping[str, Mapping[str, float]] | None) -> list[str]:
    out = []
    for key, _ in LOSSES:
        part = (row or {}).get(key) or {}
        for s in STATS:
            v = part.get(s)
            out.append(MISSING if v is None or not math.isfinite(v) else f"{v:.2f}")
    return out


def table2_markdown(rows: Mapping[str, Mapping[str, Mapping[str, float]]]) -> str:
    """Markdown table; the loss is named in each column heading (one header row only)."""
    head = [""] + [f"{label} {s}" for _, label in LOSSES for s in STATS]
    lines = [f"Table II: {table2_caption()}", ""]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|")
    for dataset, row in rows.items():
        lines.append("| " + " | ".join([dataset, *_cells(row)]) + " |")
    return "\n".join(lines) + "\n"


def table2_latex(rows: Mapping[str, Mapping[str, Mapping[str, float]]]) -> str:
    """LaTeX ``table`` with the paper's two-level header (loss, then mean/std/max)."""
    n = len(STATS)
    groups = " & ".join(rf"\multicolumn{{{n}}}{{c}}{{{label}}}" for _, label in LOSSES)
    lines = [
        r"\begin{table}",
        r"\centering",
        rf"\caption{{{table2_caption()}}}",
        r"\label{tab:table2}",
        rf"\begin{{tabular}}{{l{'r' * n * len(LOSSES)}}}",
        r"\hline",
        rf" & {groups} \\",
        " & " + " & ".join(s for _ in LOSSES for s in STATS) + r" \\",
        r"\hline",
    ]
    for dataset, row in rows.items():
        name = dataset.replace("_", r"\_").replace("&", r"\&")
        lines.append(" & ".join([name, *_cells(row)]) + r" \\")
    lines += [r"\hline", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def table2_csv(rows: Mapping[str, Mapping[str, Mapping[str, float]]]) -> str:
    """CSV of the plain numbers in cm (empty where missing)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["dataset"] + [f"{key}_{s}" for key, _ in LOSSES for s in STATS])
    for dataset, row in rows.items():
        cells = []
        for key, _ in LOSSES:
            part = (row or {}).get(key) or {}
            for s in STATS:
                v = part.get(s)
                cells.append("" if v is None or not math.isfinite(v) else repr(float(v)))
        w.writerow([dataset, *cells])
    return buf.getvalue()


def write_table2(
    rows: Mapping[str, Mapping[str, Mapping[str, float]]], out_dir: Path
) -> list[Path]:
    """Write ``table2.md``, ``table2.tex`` and ``table2.csv`` into ``out_dir``."""
    return write_texts(out_dir, {
        "table2.md": table2_markdown(rows),
        "table2.tex": table2_latex(rows),
        "table2.csv": table2_csv(rows),
    })  # fmt: skip
