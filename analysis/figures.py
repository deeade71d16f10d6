"""The paper's figures and tables, and the measures beyond the paper (runtimes to loss
targets, normalized regret, critical differences, seconds per evaluation), from validated
findings: one function per item of the report, each writing its files into ``out`` and
noting paths, captions and numbers in the :class:`~analysis.analyze.Findings`. What needs
tracking (Fig. 3, Fig. 4, the tracked frame) is read from the figure data that
:mod:`runner.retrack` stored; skeletons are built from the body model (:mod:`tracker.body`),
which is reading a template, not tracking."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

from analysis.analyze import SECONDS_PER_FRAME
from analysis.files import write_texts
from runner.figure_data import FOLDER, read_data
from runner.runs import FIGURE_OPTIMIZER, GT, GT_FIRST, MANUAL, best_run

__all__ = [
    "critical_difference",
    "ecdf",
    "fig2",
    "fig3",
    "fig4",
    "pictures",
    "regret",
    "table1",
    "table2",
    "timing",
]


def fig2(f, out: Path, main: dict) -> None:
    """Incumbent loss over budget (median, quartiles, significance, mean rank)."""
    from analysis.fig2 import fig2_caption, plot_fig2

    by = {n: f.curves[n] for n in main if f.curves.get(n)}
    if not by:
        return
    refs = {n: {k: v for k, v in f.reference_losses[n].items() if k in (GT, MANUAL)} for n in by}
    f.files["fig2"] = plot_fig2(by, refs, out / "fig2", seconds_per_frame=SECONDS_PER_FRAME)
    f.captions["fig2"] = fig2_caption(by, seconds_per_frame=SECONDS_PER_FRAME)


def table1(f, out: Path, main: dict) -> None:
    """Mean validated loss at the budget per set and optimizer (``Curve.at_budget``, the
    cut of Fig. 2), with Welch t-test marks."""
    from analysis.stats import mark_table
    from analysis.table1 import table1_caption, table1_markdown, write_table1

    final = {n: {o: [c.at_budget for c in cs] for o, cs in f.curves[n].items()} for n in main
             if f.curves.get(n)}  # fmt: skip
    if not final:
        return
    refs = {n: {"gr.truth": f.reference_losses[n].get(GT),
                "manual": f.reference_losses[n].get(MANUAL)} for n in final}  # fmt: skip
    table = mark_table(final, references=refs,
                       n_recordings={n: len(main[n].instances) for n in final})  # fmt: skip
    f.files["table1"] = write_table1(table, out)
    f.captions["table1"] = table1_caption(table)
    f.numbers["table1"] = table
    f.numbers["table1_markdown"] = table1_markdown(table)


def _skeleton(template, config):
    return template.skeleton([config[n] for n in template.parameter_names])


def _template(rs):
    from tracker.body.template import load_template

    return load_template(rs.runs[0].benchmark["template"])


def table2(f, out: Path, validator) -> None:
    """Joint difference to the truth of SMAC's best skeleton, Eq. 3 against Eq. 4."""
    from analysis.table2 import joint_difference, table2_markdown, write_table2

    rows, who = {}, {}
    for rs in f.sets.values():
        spec = rs.spec
        if spec.benchmark != "skeleton" or spec.start_frame or GT not in rs.references:
            continue
        best = best_run(rs, validator, FIGURE_OPTIMIZER)
        if best is None:
            continue
        run, config, _ = best
        tpl = _template(rs)
        diff = joint_difference(_skeleton(tpl, config), _skeleton(tpl, rs.references[GT]))
        rows.setdefault(spec.dataset, {})[spec.objective] = diff
        who[(spec.dataset, spec.objective)] = f"{run.spec.optimizer} seed {run.spec.seed_index}"
    if not rows:
        return
    f.files["table2"] = write_table2(rows, out)
    f.numbers["table2"] = rows
    f.numbers["table2_markdown"] = table2_markdown(rows)
    f.numbers["table2_runs"] = who


def _bench_template(rs):
    """The template the set's benchmark used: its file or built-in, scaled as it was."""
    from tracker.body.template import load_template
    from tracker.body.template_file import scale_template

    tpl = load_template(
        rs.spec.benchmark_options.get("template") or rs.runs[0].benchmark["template"]
    )
    scale = rs.runs[0].benchmark.get("scale", 1.0)
    return tpl if scale == 1.0 else scale_template(tpl, scale)


def _data(f, key: str):
    return read_data(f.root / FOLDER / f"{key}.npz")


def _speeds(roots, rates):
    from analysis.smoothness import root_speed

    return [root_speed(root, rate) for root, rate in zip(roots, rates, strict=True)]


def fig3(f, out: Path, validator, main: dict) -> None:
    """Root speed with the truth, the optimized skeleton and the first guess (per body)."""
    from analysis.smoothness import fig3_caption, plot_root_speed, speed_differences

    f.numbers.setdefault("fig3", {})
    for name, rs in main.items():
        if rs.spec.benchmark != "skeleton" or GT not in rs.references:
            continue
        if best_run(rs, validator, FIGURE_OPTIMIZER) is None:
            continue
        meta, arrays = _data(f, f"fig3_{name}")
        n_recs = len(meta["recordings"])
        speeds = {k: _speeds([arrays[f"{k}|{i}"] for i in range(n_recs)], meta["rates"])
                  for k in meta["labels"]}  # fmt: skip
        ranges = [tuple(r) for r in meta["ranges"]]
        diffs = {k: speed_differences(v, speeds[GT], ranges) for k, v in speeds.items() if k != GT}
        caption = fig3_caption(diffs["optimized"], diffs.get("first manual guess"))
        t = np.arange(meta["n_frames"][0]) / meta["rates"][0]
        series = {k: (t, v[0]) for k, v in speeds.items()}
        title = f"{name}: root speed ({meta['recordings'][0]})"
        paths = plot_root_speed(series, out / f"fig3_{name}", title=title, caption=caption)
        f.files[f"fig3_{name}"] = paths
        f.captions[f"fig3_{name}"] = caption
        f.numbers["fig3"][name] = diffs


def fig4(f, out: Path, validator) -> None:
    """Root speed with an optimized start frame against the truth from the first and the
    manual frame, over the start-frame sets of each body."""
    from analysis.smoothness import fig4_caption, plot_root_speed, speed_differences

    by_dataset: dict[str, list] = {}
    for rs in f.sets.values():
        if rs.spec.start_frame and GT in rs.references:
            by_dataset.setdefault(rs.spec.dataset, []).append(rs)
    f.numbers.setdefault("fig4", {})
    for dataset, members in by_dataset.items():
        if not any(best_run(rs, validator, FIGURE_OPTIMIZER) for rs in members):
            continue  # no start-frame run of this body finished
        meta, arrays = _data(f, f"fig4_{dataset}")
        speeds = {"optimized": [], GT_FIRST: [], GT: []}
        ranges, starts = [], []
        for i, m in enumerate(meta["members"]):
            for k in m["labels"]:
                speeds[k].extend(_speeds([arrays[f"{i}|{k}"]], [m["rate"]]))
            ranges.append(tuple(m["range"]))
            starts.append((m["recording"], m["starts"]["optimized"], m["starts"][GT]))
        first = meta["members"][0]
        t = np.arange(first["n_frames"]) / first["rate"]
        label = {"optimized": "optimized", GT_FIRST: GT_FIRST,
                 GT: "ground truth from the manual frame"}  # fmt: skip
        series = {f"{label[k]} (start frame {first['starts'][k]})": (t, speeds[k][0])
                  for k in first["labels"]}  # fmt: skip
        d_opt = speed_differences(speeds["optimized"], speeds[GT], ranges)
        d_first = speed_differences(speeds[GT_FIRST], speeds[GT], ranges)
        caption = fig4_caption(d_opt, d_first)
        title = f"{dataset}: root speed by start frame ({first['recording']})"
        paths = plot_root_speed(series, out / f"fig4_{dataset}", title=title, caption=caption)
        f.files[f"fig4_{dataset}"] = paths
        f.captions[f"fig4_{dataset}"] = caption
        f.numbers["fig4"][dataset] = {
            "optimized": d_opt,
            "first frame": d_first,
            "start frames (recording, optimized, manual)": starts,
        }


def pictures(f, out: Path, validator, main: dict) -> None:
    """The best skeleton of each body beside the truth, and one tracked frame: drawn, and
    in the viewer's page with its still (when Chromium is installed)."""
    from analysis.look import draw_frame_view, draw_skeletons, viewer_still
    from tracker.io.frame_view import FrameView

    for name, rs in main.items():
        if rs.spec.benchmark != "skeleton" or GT not in rs.references:
            continue
        if best_run(rs, validator) is None:
            continue
        meta, arrays = _data(f, f"pictures_{name}")
        tpl = _bench_template(rs)
        skeleton = _skeleton(tpl, meta["config"])
        who = f"best: {meta['optimizer']} seed {meta['seed_index']}"
        paths = [draw_skeletons(skeleton, _skeleton(tpl, rs.references[GT]),
                                out / f"skeleton_{name}.png", labels=(who, GT))]  # fmt: skip
        view = FrameView.from_arrays(meta["view"], arrays)
        paths.append(draw_frame_view(view, out / f"tracked_{name}.png"))
        files, f.captions[f"viewer_{name}"] = viewer_still(view, out, name, who)
        f.files[f"pictures_{name}"] = paths + files


# ----- beyond the paper -----------------------------------------------------------------------
N_BOOT, BAND = 1000, 0.9  # bootstrap resamples of the runs, and the band's level
N_GRID = 100


def ecdf(f, out: Path, main: dict) -> None:
    """Runtimes to loss targets per body: their ECDF with a bootstrap band, and the ERT."""
    from analysis.anytime_plots import plot_ecdf
    from analysis.ecdf import bootstrap_band, loss_targets, target_runtimes
    from analysis.ecdf import ecdf as shares
    from analysis.measures import ecdf_caption, ert_csv, ert_markdown

    grids, panels, numbers = {}, {}, {}
    for name in main:
        curves, refs = f.curves.get(name), f.reference_losses.get(name, {})
        targets = loss_targets(refs.get(GT), refs.get(MANUAL))
        started = [c for cs in (curves or {}).values() for c in cs if len(c.spent)]
        if not started or not targets:
            continue
        lo, hi = min(c.spent[0] for c in started), max(c.budget for c in started)
        grid = np.geomspace(lo, hi, N_GRID) if hi > lo > 0 else np.array([lo, hi])
        grids[name], panels[name] = grid, {}
        per = {}
        for o, by in target_runtimes(curves, targets).items():
            per[o] = {}
            for label, t in by.items():
                y = shares(t.runtimes, grid)
                low, high = bootstrap_band(t.runtimes, grid, N_BOOT, BAND)
                panels[name].setdefault(label, {})[o] = (y, low, high)
                per[o][label] = {"runs": len(t.runtimes), "successes": t.successes,
                                 "ert": t.ert, "runtimes": list(t.runtimes), "ecdf": y.tolist(),
                                 "low": low.tolist(), "high": high.tolist()}  # fmt: skip
        numbers[name] = {"targets": targets, "grid": grid.tolist(), "optimizers": per}
    if not numbers:
        return
    f.files["ecdf"] = plot_ecdf(grids, panels, {n: v["targets"] for n, v in numbers.items()},
                                out / "ecdf")  # fmt: skip
    f.numbers["ecdf"] = numbers
    f.numbers["ert_markdown"] = ert_markdown(numbers)
    texts = {"ert.md": f.numbers["ert_markdown"], "ert.csv": ert_csv(numbers)}
    f.files["ecdf"] += write_texts(out, texts)
    f.captions["ecdf"] = ecdf_caption(N_BOOT, BAND)


def regret(f, out: Path, main: dict) -> None:
    """Normalized regret curves per body (sets with random-search runs)."""
    from analysis.anytime_plots import plot_regret
    from analysis.measures import regret_caption, regret_csv, regret_markdown
    from analysis.regret import BASELINE, best_known, normalized_regret
    from analysis.stats import budget_grid

    grids, curves_of_set, numbers = {}, {}, {}
    for name in main:
        curves = f.curves.get(name) or {}
        if BASELINE not in curves:
            continue
        every = [c for cs in curves.values() for c in cs]
        best = best_known(every, f.reference_losses.get(name, {}).values())
        grid = budget_grid(every, n=N_GRID)
        reg = normalized_regret(curves, grid, best)
        grids[name], curves_of_set[name] = grid, reg
        numbers[name] = {"best_known": best, "grid": grid.tolist(),
                         "optimizers": {o: v.tolist() for o, v in reg.items()},
                         "at_budget": {o: float(v[-1]) for o, v in reg.items()}}  # fmt: skip
    if not numbers:
        return
    f.files["regret"] = plot_regret(grids, curves_of_set, out / "regret")
    f.files["regret"] += write_texts(out, {"regret.csv": regret_csv(numbers)})
    f.captions["regret"] = regret_caption()
    f.numbers["regret"] = numbers
    f.numbers["regret_markdown"] = regret_markdown(numbers)


def critical_difference(f, out: Path, validator, main: dict) -> None:
    """Critical-difference diagram of the optimizers over the bodies, or over their
    recordings where there are too few bodies for a Friedman test."""
    from analysis.critical_difference import (
        MIN_BLOCKS,
        blocks,
        plot_critical_difference,
        rank_optimizers,
        recording_values,
    )
    from analysis.measures import cd_caption
    from analysis.table1 import OPTIMIZER_LABELS

    final = {n: {o: [c.at_budget for c in cs] for o, cs in f.curves[n].items()}
             for n in main if f.curves.get(n)}  # fmt: skip
    table, kind = blocks(final), "run sets"
    if len(table) < MIN_BLOCKS:
        table, kind = blocks(recording_values(main, validator)), "recordings"
    try:
        ranking = rank_optimizers(table, kind)
    except ValueError as exc:
        f.numbers["critical_difference"] = {"skipped": str(exc), "kind": kind}
        f.captions["critical_difference"] = cd_caption(f.numbers["critical_difference"])
        return
    f.numbers["critical_difference"] = cd = {
        "kind": kind, "blocks": ranking.blocks, "mean_ranks": ranking.mean_ranks,
        "pvalue": ranking.pvalue, "critical_difference": ranking.critical_difference,
        "alpha": ranking.alpha, "min_blocks": MIN_BLOCKS,
        "values": {o: table[o].tolist() for o in table.columns},
    }  # fmt: skip
    f.files["critical_difference"] = plot_critical_difference(
        ranking, out / "critical_difference", OPTIMIZER_LABELS
    )
    rows = "optimizer,mean_rank\n" + "".join(f"{o},{r!r}\n" for o, r in ranking.mean_ranks.items())
    f.files["critical_difference"] += write_texts(out, {"critical_difference.csv": rows})
    f.captions["critical_difference"] = cd_caption(cd)


def timing(f, out: Path) -> None:
    """The tracker's and the optimizers' own seconds per evaluation, per set."""
    from analysis.measures import timing_caption, timing_csv, timing_markdown
    from analysis.timing import timing as timing_of

    rows = {}
    for name, rs in f.sets.items():
        by: dict[str, list] = {}
        for r in rs.runs:
            by.setdefault(r.spec.optimizer, []).append(r.records)
        rows[name] = {o: asdict(timing_of(recs, SECONDS_PER_FRAME)) for o, recs in by.items()}
    f.numbers["timing"] = rows
    f.numbers["timing_markdown"] = timing_markdown(rows)
    f.files["timing"] = write_texts(out, {"timing.md": f.numbers["timing_markdown"],
                                          "timing.csv": timing_csv(rows)})  # fmt: skip
    f.captions["timing"] = timing_caption(SECONDS_PER_FRAME)
