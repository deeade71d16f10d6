"""Table I (analysis.stats.mark_table, analysis.table1): the best bold, overlapping others
underlined, the paper's column order, on small synthetic final losses."""

import numpy as np
import pytest

from analysis.stats import (
    mark_table,
    welch_test,
)
from analysis.table1 import table1_csv, table1_latex, table1_markdown

# ----- Table I marking ---------------------------------------------------------------------
NOISE = np.linspace(-1.0, 1.0, 10)


def test_table_marks_best_bold_and_well_separated_other_not_underlined():
    final = {"sheep": {"smac": 0.0070 + 0.0002 * NOISE, "spearmint": 0.0120 + 0.0002 * NOISE}}
    row = mark_table(final).rows[0]
    assert row.best == "smac"
    assert row.tied == {"smac": False, "spearmint": False}
    assert row.pvalues["spearmint"] < 1e-10
    md = table1_markdown(mark_table(final))
    assert "**0.0070**" in md and "<u>" not in md


def test_table_underlines_an_overlapping_other_and_not_the_best():
    final = {"sheep": {"smac": 0.0077 + 0.002 * NOISE, "tpe": 0.0079 + 0.002 * NOISE[::-1]}}
    table = mark_table(final)
    row = table.rows[0]
    assert row.best == "smac"
    assert row.tied["tpe"] and not row.tied["smac"]
    assert row.pvalues["tpe"] == pytest.approx(
        welch_test(final["sheep"]["smac"], final["sheep"]["tpe"])
    )
    tex = table1_latex(table)
    assert r"\textbf{0.0077}" in tex and r"\underline{0.0079}" in tex


def test_table_orders_columns_like_the_paper_and_prints_missing_references_as_dash():
    final = {
        "male": {"tpe": [0.008, 0.009], "smac": [0.007, 0.0071], "spearmint": [0.012, 0.013]},
        "sheep": {"tpe": [0.009, 0.0091], "smac": [0.0077, 0.0078], "spearmint": [0.0123, 0.0124]},
    }
    refs = {"male": {"gr.truth": 0.0036}, "sheep": {"gr.truth": 0.0061, "manual": 0.0165}}
    table = mark_table(final, references=refs, n_recordings={"male": 8, "sheep": 9})
    assert table.optimizers == ["smac", "spearmint", "tpe"]
    lines = table1_markdown(table).splitlines()
    header = [cell.strip() for cell in lines[2].split("|")[1:-1]]
    assert header == ["", "#record.", "SMAC", "Spearmint", "TPE", "gr.truth", "manual"]
    assert lines[4].rstrip().endswith("| 0.0036 | - |")
    assert "across 2 runs" in lines[0] and "Welch t-test, p = 0.05" in lines[0]
    csv_head = table1_csv(table).splitlines()[0].split(",")
    assert "p_vs_best_tpe" in csv_head and "n_recordings" in csv_head


# ----- against the first manual guess --------------------------------------------------------
def test_runs_ending_clearly_below_the_manual_guess_get_a_dagger_and_the_others_none():
    guess = 0.0219
    final = {"sheep": {"smac": 0.0185 + 0.001 * NOISE, "random": 0.0219 + 0.004 * NOISE}}
    table = mark_table(final, references={"sheep": {"gr.truth": 0.0079, "manual": guess}})
    row = table.rows[0]
    assert row.below_manual["smac"] < 1e-6
    assert row.below_manual["random"] == pytest.approx(0.5)  # mean on the guess
    md = table1_markdown(table)
    assert "**0.0185**†" in md and "0.0219†" not in md
    assert "significantly below the first manual guess" in md.splitlines()[0]
    assert r"0.0185}$^\dagger$" in table1_latex(table)
    head, values = (line.split(",") for line in table1_csv(table).splitlines())
    assert float(values[head.index("p_below_manual_smac")]) == row.below_manual["smac"]


def test_the_guess_test_is_one_sided_and_absent_without_a_guess():
    final = {"sheep": {"smac": 0.0250 + 0.001 * NOISE}, "male": {"smac": 0.007 + 0.001 * NOISE}}
    refs = {"sheep": {"manual": 0.0219}, "male": {"gr.truth": 0.0036}}
    sheep, male = mark_table(final, references=refs).rows
    assert sheep.below_manual["smac"] > 0.99  # above the guess: no evidence of below
    assert np.isnan(male.below_manual["smac"])
    assert "†" not in table1_markdown(mark_table({"male": final["male"]}))
