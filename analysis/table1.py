"""Table I writers: Markdown, LaTeX and CSV of a marked :class:`analysis.stats.TableI`.

Columns as in the paper: dataset, number of recordings, one column per optimizer (in the
table's order), then the reference columns ``gr.truth`` and ``manual``. Bold is the best
mean of a row; underlined cells are not significantly different from it.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from analysis.files import write_texts
from analysis.stats import TableI, TableIRow

__all__ = [
    "OPTIMIZER_LABELS",
    "table1_caption",
    "table1_csv",
    "table1_latex",
    "table1_markdown",
    "write_table1",
]

# Display names of the built-in optimizers (anything else prints as given).
OPTIMIZER_LABELS = {
    "smac": "SMAC",
    "smac-ucb": "SMAC (UCB)",
    "spearmint": "Spearmint",
    "tpe": "TPE",
    "spearmint-ucb": "Spearmint (UCB)",
    "skopt-gp": "skopt GP",
    "skopt-gp-lcb": "skopt GP (LCB)",
    "random": "Random",
    "hyperband": "Hyperband",
    "smac-mf": "SMAC (MF)",
    "dehb": "DEHB",
}
MISSING = "-"


def _label(optimizer: str) -> str:
    return OPTIMIZER_LABELS.get(optimizer, optimizer)


def table1_caption(table: TableI) -> str:
    """The caption: what the numbers are and what bold and underline mean."""
    counts = table.run_counts()
    if not counts:
        runs = "0 runs"
    elif len(counts) == 1:
        runs = f"{counts[0]} runs"
    else:
        runs = f"{counts[0]} to {counts[-1]} runs"
    refs = []
    if "gr.truth" in table.reference_columns:
        refs.append("gr.truth: loss of the ground-truth skeleton")
    if "manual" in table.reference_columns:
        refs.append("manual: loss of the first manual guess")
    tail = f" {'; '.join(refs)}; {MISSING}: not available." if refs else ""
    if _has_guess(table):
        tail += (f" {DAGGER}: the runs end significantly below the first manual guess "
                 f"(one-sided one-sample t-test, p < {table.alpha:g}).")  # fmt: skip
    return (
        "Mean loss at the budget (of the incumbent when the budget ran out, where Fig. 2 "
        f"ends) across {runs}; bold: best mean; underlined: not significantly "
        f"different from the best (unpaired Welch t-test, p = {table.alpha:g}).{tail}"
    )


DAGGER = "†"


def _has_guess(table: TableI) -> bool:
    return any(r.references.get("manual") is not None for r in table.rows)


def _beats_guess(table: TableI, row: TableIRow, optimizer: str) -> bool:
    return row.below_manual.get(optimizer, float("nan")) < table.alpha


def _decimals(table: TableI) -> int:
    """Enough decimals for two significant digits of the smallest value, at least 4
    (the paper's 0.0070), so small losses do not print as 0.0000."""
    values = [v for r in table.rows for v in r.means.values()]
    values += [v for r in table.rows for v in r.references.values() if v is not None]
    small = [abs(v) for v in values if v is not None and math.isfinite(v) and v != 0]
    if not small:
        return 4
    return int(min(10, max(4, 1 - math.floor(math.log10(min(small))))))


def _fmt(value: float | None, decimals: int) -> str:
    if value is None or not math.isfinite(value):
        return MISSING
    return f"{value:.{decimals}f}"


def _header(table: TableI) -> list[str]:
    return ["", "#record.", *(_label(o) for o in table.optimizers), *table.reference_columns]


def _cells(table: TableI, row: TableIRow, bold, underline, dagger=DAGGER) -> list[str]:
    d = _decimals(table)
    out = [row.dataset, MISSING if row.n_recordings is None else str(row.n_recordings)]
    for o in table.optimizers:
        text = _fmt(row.means[o], d)
        if text != MISSING and o == row.best:
            text = bold(text)
        elif text != MISSING and row.tied[o]:
            text = underline(text)
        if text != MISSING and _beats_guess(table, row, o):
            text += dagger
        out.append(text)
    out += [_fmt(row.references.get(c), d) for c in table.reference_columns]
    return out


def table1_markdown(table: TableI) -> str:
    """Markdown table (bold ``**``, underline ``<u>``, as the paper's transcription)."""
    lines = [f"Table I: {table1_caption(table)}", ""]
    head = _header(table)
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|")
    for row in table.rows:
        cells = _cells(table, row, lambda t: f"**{t}**", lambda t: f"<u>{t}</u>")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _tex(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_")):
        text = text.replace(a, b)
    return text.replace("#", r"\#")


def table1_latex(table: TableI) -> str:
    """A LaTeX ``table`` (\\textbf for the best, \\underline for not-significantly-worse)."""
    head = _header(table)
    spec = "l" + "r" * (len(head) - 1)
    lines = [
        r"\begin{table}",
        r"\centering",
        rf"\caption{{{_tex(table1_caption(table))}}}",
        r"\label{tab:table1}",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\hline",
        " & ".join(_tex(h) for h in head) + r" \\",
        r"\hline",
    ]
    for row in table.rows:
        cells = _cells(table, row, lambda t: rf"\textbf{{{t}}}", lambda t: rf"\underline{{{t}}}",
                       r"$^\dagger$")  # fmt: skip
        cells[0] = _tex(cells[0])
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\hline", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def _plain(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return repr(float(value)) if isinstance(value, float) else str(value)


def table1_csv(table: TableI) -> str:
    """CSV of the plain numbers: means, references, the best, runs per cell, Welch's p
    of every optimizer against the best (empty for the best itself and missing cells) and
    the one-sided p of ending below the manual guess (empty without one)."""
    opts = table.optimizers
    head = ["dataset", "n_recordings", *opts, *table.reference_columns, "best"]
    head += [f"n_runs_{o}" for o in opts] + [f"p_vs_best_{o}" for o in opts]
    head += [f"p_below_manual_{o}" for o in opts]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    for r in table.rows:
        w.writerow(
            [r.dataset, _plain(r.n_recordings)]
            + [_plain(r.means[o]) for o in opts]
            + [_plain(r.references.get(c)) for c in table.reference_columns]
            + [r.best or ""]
            + [str(r.n_runs[o]) for o in opts]
            + [_plain(r.pvalues[o]) for o in opts]
            + [_plain(r.below_manual.get(o)) for o in opts]
        )
    return buf.getvalue()


def write_table1(table: TableI, out_dir: Path) -> list[Path]:
    """Write ``table1.md``, ``table1.tex`` and ``table1.csv`` into ``out_dir``."""
    return write_texts(out_dir, {
        "table1.md": table1_markdown(table),
        "table1.tex": table1_latex(table),
        "table1.csv": table1_csv(table),
    })  # fmt: skip
