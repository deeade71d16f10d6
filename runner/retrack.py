"""Re-tracking for the report: the recordings tracked again with the skeletons the figures
show (Fig. 3, Fig. 4, the tracked-frame picture), stored as figure data
(:mod:`runner.figure_data`) for the analysis, which tracks nothing. :func:`prepare` is what
``bonebench analyze`` runs before the analysis: validation, then this."""

from __future__ import annotations

import shutil
from pathlib import Path

from runner.execute import make_benchmark
from runner.figure_data import FOLDER, write_data
from runner.runs import FIGURE_OPTIMIZER, GT, GT_FIRST, MANUAL, best_run, main_sets
from runner.validate import validate_results

__all__ = ["prepare", "retrack"]

_SEP = "|"  # between the parts of an array's name


def prepare(root: str | Path, workers: int | None = None, progress: bool = True) -> int:
    """Validate the study in ``root`` and re-track its figures; returns how many
    (configuration, recording) evaluations the validation tracked."""
    sets, validator = validate_results(root, workers=workers, progress=progress)
    retrack(root, sets, validator)
    return validator.tracked


def retrack(root: str | Path, sets: dict, losses) -> None:
    """Write every figure's tracked data afresh into ``<root>/figure_data/``."""
    folder = Path(root) / FOLDER
    shutil.rmtree(folder, ignore_errors=True)
    main = main_sets(sets)
    for name, rs in main.items():
        if rs.spec.benchmark == "skeleton" and GT in rs.references:
            _fig3(folder, root, name, rs, losses)
            _pictures(folder, root, name, rs, losses)
    _fig4(folder, root, sets, losses)


def _skeleton(template, config):
    return template.skeleton([config[n] for n in template.parameter_names])


def _ints(frame_range) -> list[int]:
    return [int(v) for v in frame_range]


def _track(rec, skeleton, start=None):
    from tracker.tracking.track import track

    return track(rec, skeleton, start_frame=start)


def _fig3(folder, root, name, rs, losses) -> None:
    """Root trajectories of every recording with the truth, the optimized skeleton and the
    first manual guess."""
    best = best_run(rs, losses, FIGURE_OPTIMIZER)
    if best is None:
        return
    bench = make_benchmark(rs.spec, Path(root))
    recs, tpl = bench.recordings, bench.template
    skeletons = {GT: _skeleton(tpl, rs.references[GT]), "optimized": _skeleton(tpl, best[1])}
    if MANUAL in rs.references:
        skeletons["first manual guess"] = _skeleton(tpl, rs.references[MANUAL])
    results = {k: [_track(rec, s) for rec in recs] for k, s in skeletons.items()}
    meta = {"labels": list(skeletons), "recordings": [r.name for r in recs],
            "rates": [float(r.rate) for r in recs], "n_frames": [int(r.n_frames) for r in recs],
            "ranges": [_ints(r.frame_range) for r in results[GT]]}  # fmt: skip
    arrays = {f"{k}{_SEP}{i}": res.root for k, rr in results.items() for i, res in enumerate(rr)}
    write_data(folder / f"fig3_{name}.npz", meta, arrays)


def _fig4(folder, root, sets, losses) -> None:
    """Per start-frame set: the root trajectory from the optimized start frame and from
    the truth started at the first and at the manual frame."""
    by_dataset: dict[str, list] = {}
    for rs in sets.values():
        if rs.spec.start_frame and GT in rs.references:
            by_dataset.setdefault(rs.spec.dataset, []).append(rs)
    for dataset, members in by_dataset.items():
        meta, arrays = [], {}
        for rs in sorted(members, key=lambda s: s.name):
            best = best_run(rs, losses, FIGURE_OPTIMIZER)
            if best is None:
                continue
            bench = make_benchmark(rs.spec, Path(root))
            rec, tpl = bench.recordings[0], bench.template
            configs = {"optimized": best[1], GT_FIRST: rs.references[GT_FIRST],
                       GT: rs.references[GT]}  # fmt: skip
            results = {k: _track(rec, _skeleton(tpl, c), int(c["start_frame"]))
                       for k, c in configs.items()}  # fmt: skip
            for k, res in results.items():
                arrays[f"{len(meta)}{_SEP}{k}"] = res.root
            starts = {k: int(c["start_frame"]) for k, c in configs.items()}
            meta.append({"recording": rec.name, "rate": float(rec.rate), "labels": list(configs),
                         "n_frames": int(rec.n_frames), "range": _ints(results[GT].frame_range),
                         "starts": starts})  # fmt: skip
        if meta:
            write_data(folder / f"fig4_{dataset}.npz", {"members": meta}, arrays)


def _pictures(folder, root, name, rs, losses) -> None:
    """The best run's skeleton and one frame (the middle of the scored range) tracked with
    it, as a :class:`~tracker.io.frame_view.FrameView`."""
    from tracker.io.frame_view import frame_view

    best = best_run(rs, losses)
    if best is None:
        return
    run, config, _ = best
    bench = make_benchmark(rs.spec, Path(root))
    tpl, rec = bench.template, bench.recordings[0]
    skeleton = _skeleton(tpl, config)
    result = _track(rec, skeleton)
    frame = (result.frame_range[0] + result.frame_range[1]) // 2
    view_meta, arrays = frame_view(rec, result, frame, skeleton).as_arrays()
    meta = {"optimizer": run.spec.optimizer, "seed_index": run.spec.seed_index,
            "config": config, "view": view_meta}  # fmt: skip
    write_data(folder / f"pictures_{name}.npz", meta, arrays)
