"""Statistics, Fig. 2, Table I and Table II (analysis.stats, fig2, table1, table2) on small
synthetic incumbent curves and the tiny template."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from analysis.curves import Curve
from analysis.fig2 import fig2_caption, plot_fig2
from analysis.stats import (
    budget_grid,
    mark_table,
    mean_ranks,
    quantile_curves,
    significance_over_budget,
    welch_test,
)
from analysis.table1 import table1_csv, table1_latex, table1_markdown, write_table1
from analysis.table2 import joint_difference, reference_pose_joints, write_table2
from tracker.body.template import load_template


def curve(optimizer, seed, spent, loss, budget=1000.0, dataset="toy"):
    return Curve(
        dataset, optimizer, seed, np.asarray(spent, float), np.asarray(loss, float), budget
    )


def constant(optimizer, seed, value, start=10.0, budget=1000.0):
    return curve(optimizer, seed, [start], [value], budget)


# ----- Curve.at ----------------------------------------------------------------------------
def test_curve_holds_each_loss_until_the_next_change_and_is_nan_before_the_first():
    c = curve("a", 0, [10, 50], [4.0, 2.0])
    got = c.at([5, 10, 30, 49.9, 50, 999])
    assert np.isnan(got[0])
    assert got[1:].tolist() == [4.0, 4.0, 4.0, 2.0, 2.0]
    assert c.final == 2.0


# ----- grid and quantiles -----------------------------------------------------------------
def test_budget_grid_runs_from_the_earliest_incumbent_to_the_shortest_run_log_spaced():
    curves = [curve("a", 0, [20, 90], [2, 1], budget=800), curve("a", 1, [8], [3], budget=500)]
    grid = budget_grid(curves, n=5)
    assert grid[0] == pytest.approx(8) and grid[-1] == pytest.approx(500)
    assert np.allclose(np.diff(np.log(grid)), np.log(500 / 8) / 4)


def test_quantile_curves_equal_hand_computed_median_and_quartiles():
    curves = [
        curve("a", 0, [10, 50], [4, 2]),
        curve("a", 1, [10, 60], [3, 1]),
        curve("a", 2, [10], [2]),
        curve("a", 3, [10, 40], [1, 0.5]),
    ]
    q = quantile_curves(curves, [20, 100])
    # grid 20: losses 4, 3, 2, 1 -> linear interpolation between order statistics
    assert q[:, 0].tolist() == pytest.approx([1.75, 2.5, 3.25])
    # grid 100: losses 2, 1, 2, 0.5 -> sorted 0.5, 1, 2, 2
    assert q[:, 1].tolist() == pytest.approx([0.875, 1.5, 2.0])


def test_quantile_curves_skip_runs_without_incumbent_and_need_half_of_the_runs():
    curves = [constant("a", k, float(k + 1), start=10.0 * (k + 1)) for k in range(4)]
    median = quantile_curves(curves, [5, 15, 25, 35, 45], q=(0.5,))[0]
    assert np.isnan(median[0])  # nobody has an incumbent
    assert np.isnan(median[1])  # one run of four: fewer than half
    assert median[2:].tolist() == [1.5, 2.0, 2.5]  # two, three, four runs


# ----- Welch's t-test ----------------------------------------------------------------------
def test_welch_p_value_is_scipys_welch_not_students():
    a = [1.0, 2.0, 3.0, 4.0, 5.0]
    b = [2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0]
    welch = sps.ttest_ind(a, b, equal_var=False).pvalue
    student = sps.ttest_ind(a, b, equal_var=True).pvalue
    assert welch_test(a, b) == pytest.approx(welch, rel=1e-12)
    assert abs(welch - student) > 1e-3


def test_welch_identical_constant_samples_give_one_and_too_few_give_nan():
    assert welch_test([0.5] * 4, [0.5] * 6) == 1.0
    assert welch_test([0.5] * 4, [0.7] * 6) == 0.0
    assert math.isnan(welch_test([0.5], [0.1, 0.2, 0.3]))
    assert math.isnan(welch_test([0.1, np.nan], [0.1, 0.2, 0.3]))  # NaN dropped: one left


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


# ----- significance over the budget and mean ranks ----------------------------------------
def test_significance_picks_the_best_and_marks_only_where_the_curves_separate():
    # Before budget 100 "b" is slightly lower but the runs overlap; from 100 on "a" drops
    # far below "b".
    curves = {
        "a": [curve("a", k, [10, 100], [5.0 + NOISE[k], 1.0 + 0.1 * NOISE[k]]) for k in range(10)],
        "b": [constant("b", k, 4.9 + NOISE[::-1][k]) for k in range(10)],
    }
    sig = significance_over_budget(curves, [50, 99, 100, 500])
    assert sig.best.tolist() == ["b", "b", "a", "a"]
    assert sig.better["b"].tolist() == [False, False, True, True]
    assert sig.better["a"].tolist() == [False, False, False, False]
    assert sig.beats_all.tolist() == [False, False, True, True]


def test_an_optimizer_that_is_always_best_has_mean_rank_one_everywhere():
    curves = {
        o: [curve(o, k, [10, 200], [v + k, v / 2 + k]) for k in range(3)]
        for o, v in (("a", 1.0), ("b", 10.0), ("c", 20.0))
    }
    ranks = mean_ranks(curves, [10, 100, 500])
    assert ranks["a"].tolist() == [1.0, 1.0, 1.0]
    assert ranks["c"].tolist() == [3.0, 3.0, 3.0]


def test_tied_losses_share_the_average_rank_and_only_common_seeds_count():
    curves = {
        "a": [constant("a", k, 1.0) for k in range(3)] + [constant("a", 7, 99.0)],
        "b": [constant("b", k, 1.0) for k in range(3)],
        "c": [constant("c", k, 2.0) for k in range(3)],
    }
    ranks = mean_ranks(curves, [50])
    assert ranks["a"][0] == ranks["b"][0] == 1.5  # seed 7 (a only) is left out
    assert ranks["c"][0] == 3.0


# ----- Table II: joint position difference -------------------------------------------------
@pytest.fixture(scope="module")
def tiny():
    return load_template("tiny")


def _with(tpl, name, delta):
    b = tpl.default_parameters()
    b[tpl.parameter_names.index(name)] += delta
    return tpl.skeleton(b)


def test_longer_leaf_bone_moves_only_its_end_joint_along_its_direction(tiny):
    # tiny joints: root, trunk end, l_arm end, r_arm end, head end; the head is a leaf
    ref, longer = tiny.skeleton(), _with(tiny, "length_head", 0.1)
    moved = reference_pose_joints(longer) - reference_pose_joints(ref)
    head = 1 + tiny.segment_index["head"]
    expect = np.zeros_like(moved)
    expect[head] = 0.1 * tiny.directions[tiny.segment_index["head"]]
    assert np.allclose(moved, expect, atol=1e-12)
    d = joint_difference(longer, ref)  # one joint of five moves by 10 cm
    assert d["mean"] == pytest.approx(2.0, abs=1e-9)
    assert d["max"] == pytest.approx(10.0, abs=1e-9)
    assert d["std"] == pytest.approx(4.0, abs=1e-9)  # sqrt(100/5 - 2**2)


def test_longer_root_bone_moves_every_joint_downstream_of_it(tiny):
    # the trunk carries both arms and the head: four of five joints move 10 cm up
    ref, longer = tiny.skeleton(), _with(tiny, "length_trunk", 0.1)
    moved = reference_pose_joints(longer) - reference_pose_joints(ref)
    assert np.allclose(moved[0], 0.0) and np.allclose(moved[1:], [0.0, 0.0, 0.1], atol=1e-12)
    d = joint_difference(longer, ref)
    assert d["mean"] == pytest.approx(8.0, abs=1e-9)
    assert d["max"] == pytest.approx(10.0, abs=1e-9)


def test_identical_skeletons_differ_by_zero_even_from_two_loads_of_the_template(tiny):
    d = joint_difference(tiny.skeleton(), load_template("tiny").skeleton())
    assert d == {"mean": 0.0, "std": 0.0, "max": 0.0}


def test_skeletons_of_different_templates_are_refused(tiny):
    with pytest.raises(ValueError, match="different templates"):
        joint_difference(tiny.skeleton(), load_template("sheep").skeleton())


# ----- files -------------------------------------------------------------------------------
def _study():
    rng = np.random.default_rng(0)
    out = {}
    for d, scale in (("sheep", 0.02), ("male", 0.01)):
        out[d] = {}
        for o, rate in (("smac", 1.0), ("tpe", 0.6), ("random", 0.2)):
            runs = []
            for k in range(4):
                spent = np.sort(rng.uniform(50, 6e4, 12))
                spent[0] = 40 + 10 * k
                loss = scale * np.exp(-rate * np.arange(12) / 4) * (1 + 0.1 * rng.random())
                runs.append(Curve(d, o, k, spent, loss, 6e4 + 100 * k))
            out[d][o] = runs
    return out


def test_every_figure_and_table_file_is_written_and_not_empty(tmp_path):
    study = _study()
    refs = {
        "sheep": {"ground truth": 0.006, "manual guess": 0.016},
        "male": {"ground truth": 0.003},
    }
    paths = plot_fig2(study, refs, tmp_path / "fig2")
    assert [p.name for p in paths] == ["fig2.png", "fig2.pdf"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths[1].read_bytes()[:5] == b"%PDF-"
    assert "4 runs" in fig2_caption(study)

    final = {d: {o: [c.final for c in cs] for o, cs in by.items()} for d, by in study.items()}
    paths += write_table1(mark_table(final), tmp_path)
    rows = {"sheep": {"eq3": {"mean": 9.81, "std": 4.45, "max": 18.86}}, "male": {}}
    paths += write_table2(rows, tmp_path)
    names = [p.name for p in paths[2:]]
    assert names == [f"table{i}.{e}" for i in (1, 2) for e in ("md", "tex", "csv")]
    for p in paths:
        assert p.exists() and p.stat().st_size > 0, p
    assert "| sheep | 9.81 | 4.45 | 18.86 | - | - | - |" in (tmp_path / "table2.md").read_text()
