"""The paper's figures and tables from validated findings: one function per item of the
report, each writing its files into ``out`` and noting paths, captions and numbers in the
:class:`~analysis.analyze.Findings`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.analyze import SECONDS_PER_FRAME, best_run

__all__ = ["fig2", "fig3", "fig4", "pictures", "table1", "table2"]

GT, MANUAL, GT_FIRST = "ground truth", "manual guess", "ground truth from the first frame"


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
    """Mean final validated loss per set and optimizer, with Welch t-test marks."""
    from analysis.stats import mark_table
    from analysis.table1 import table1_caption, table1_markdown, write_table1

    final = {n: {o: [c.final for c in cs] for o, cs in f.curves[n].items()} for n in main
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
        best = best_run(rs, validator, "smac")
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


def _track_all(recordings, skeleton, start=None):
    from tracker.tracking.track import track

    return [track(rec, skeleton, start_frame=start) for rec in recordings]


def _speeds(recordings, results):
    from analysis.smoothness import root_speed

    return [root_speed(res.root, rec.rate) for rec, res in zip(recordings, results, strict=True)]


def fig3(f, out: Path, validator, main: dict) -> None:
    """Root speed with the truth, the optimized skeleton and the first guess (per body)."""
    from analysis.smoothness import fig3_caption, plot_root_speed, speed_differences
    from runner.execute import make_benchmark

    f.numbers.setdefault("fig3", {})
    for name, rs in main.items():
        if rs.spec.benchmark != "skeleton" or GT not in rs.references:
            continue
        best = best_run(rs, validator, "smac")
        if best is None:
            continue
        bench = make_benchmark(rs.spec, f.root)
        recs, tpl = bench.recordings, bench.template
        skeletons = {GT: _skeleton(tpl, rs.references[GT]), "optimized": _skeleton(tpl, best[1])}
        if MANUAL in rs.references:
            skeletons["first manual guess"] = _skeleton(tpl, rs.references[MANUAL])
        results = {k: _track_all(recs, s) for k, s in skeletons.items()}
        speeds = {k: _speeds(recs, r) for k, r in results.items()}
        ranges = [r.frame_range for r in results[GT]]
        diffs = {k: speed_differences(v, speeds[GT], ranges) for k, v in speeds.items() if k != GT}
        caption = fig3_caption(diffs["optimized"], diffs.get("first manual guess"))
        t = np.arange(recs[0].n_frames) / recs[0].rate
        series = {k: (t, v[0]) for k, v in speeds.items()}
        title = f"{name}: root speed ({recs[0].name})"
        paths = plot_root_speed(series, out / f"fig3_{name}", title=title, caption=caption)
        f.files[f"fig3_{name}"] = paths
        f.captions[f"fig3_{name}"] = caption
        f.numbers["fig3"][name] = diffs


def fig4(f, out: Path, validator) -> None:
    """Root speed with an optimized start frame against the truth from the first and the
    manual frame, over the start-frame sets of each body."""
    from analysis.smoothness import fig4_caption, plot_root_speed, speed_differences
    from runner.execute import make_benchmark

    by_dataset: dict[str, list] = {}
    for rs in f.sets.values():
        if rs.spec.start_frame and GT in rs.references:
            by_dataset.setdefault(rs.spec.dataset, []).append(rs)
    f.numbers.setdefault("fig4", {})
    for dataset, members in by_dataset.items():
        speeds = {"optimized": [], GT_FIRST: [], GT: []}
        ranges, starts, first_series = [], [], None
        for rs in sorted(members, key=lambda s: s.name):
            best = best_run(rs, validator, "smac")
            if best is None:
                continue
            bench = make_benchmark(rs.spec, f.root)
            rec, tpl = bench.recordings[0], bench.template
            configs = {"optimized": best[1], GT_FIRST: rs.references[GT_FIRST],
                       GT: rs.references[GT]}  # fmt: skip
            results = {k: _track_all([rec], _skeleton(tpl, c), int(c["start_frame"]))[0]
                       for k, c in configs.items()}  # fmt: skip
            for k, res in results.items():
                speeds[k].extend(_speeds([rec], [res]))
            ranges.append(results[GT].frame_range)
            starts.append((rec.name, int(best[1]["start_frame"]),
                           int(rs.references[GT]["start_frame"])))  # fmt: skip
            if first_series is None:
                t = np.arange(rec.n_frames) / rec.rate
                label = {"optimized": "optimized", GT_FIRST: GT_FIRST,
                         GT: "ground truth from the manual frame"}  # fmt: skip
                first_series = (rec.name, {
                    f"{label[k]} (start frame {int(c['start_frame'])})": (t, speeds[k][-1])
                    for k, c in configs.items()
                })  # fmt: skip
        if first_series is None:
            continue
        d_opt = speed_differences(speeds["optimized"], speeds[GT], ranges)
        d_first = speed_differences(speeds[GT_FIRST], speeds[GT], ranges)
        caption = fig4_caption(d_opt, d_first)
        paths = plot_root_speed(first_series[1], out / f"fig4_{dataset}",
                                title=f"{dataset}: root speed by start frame ({first_series[0]})",
                                caption=caption)  # fmt: skip
        f.files[f"fig4_{dataset}"] = paths
        f.captions[f"fig4_{dataset}"] = caption
        f.numbers["fig4"][dataset] = {
            "optimized": d_opt,
            "first frame": d_first,
            "start frames (recording, optimized, manual)": starts,
        }


def pictures(f, out: Path, validator, main: dict) -> None:
    """The best skeleton of each body beside the truth, and one tracked frame."""
    from analysis.look import draw_skeletons, draw_tracked_frame
    from runner.execute import make_benchmark

    for name, rs in main.items():
        if rs.spec.benchmark != "skeleton" or GT not in rs.references:
            continue
        best = best_run(rs, validator)
        if best is None:
            continue
        run, config, _ = best
        bench = make_benchmark(rs.spec, f.root)
        tpl, rec = bench.template, bench.recordings[0]
        skeleton = _skeleton(tpl, config)
        who = f"best: {run.spec.optimizer} seed {run.spec.seed_index}"
        paths = [draw_skeletons(skeleton, _skeleton(tpl, rs.references[GT]),
                                out / f"skeleton_{name}.png", labels=(who, GT))]  # fmt: skip
        result = _track_all([rec], skeleton)[0]
        frame = (result.frame_range[0] + result.frame_range[1]) // 2
        paths.append(
            draw_tracked_frame(rec, result, frame, out / f"tracked_{name}.png", skeleton=skeleton)
        )
        f.files[f"pictures_{name}"] = paths
