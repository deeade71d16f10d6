"""The ``bonebench`` command: one subcommand per job, each a thin shell over a library call.

Stage modules are imported inside each handler so that ``bonebench --help`` is fast and a
subcommand pulls in only what it uses.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bonebench.errors import BonebenchError

ARTIFACT_SWITCHES = ("noise", "soft_tissue", "drift", "occlusion", "dropouts", "ghosts")


def _simulate(args) -> int:
    from tracker.synthetic.datasets import ARTIFACTS
    from tracker.synthetic.simulate import DATASETS, simulate_dataset

    names = list(DATASETS) if args.dataset == "all" else [args.dataset]
    if args.markerset and args.dataset == "all":  # the bodies whose template the set fits
        names = [n for n in names if _fits_markerset(args.markerset, DATASETS[n].template)]
    switched_off = [a for a in ARTIFACT_SWITCHES if getattr(args, f"no_{a}")]
    for name in names:
        paths = simulate_dataset(
            name,
            args.out,
            profile=args.profile,
            seed=args.seed,
            artifacts=ARTIFACTS.without(*switched_off),
            progress=not args.quiet,
            markerset=args.markerset,
            rate=args.rate,
        )
        if not args.quiet:
            print(f"{name}: {len(paths)} recordings in {paths[0].parent}")
    return 0


def _fits_markerset(markerset: str, template: str) -> bool:
    """Whether every segment the set names is one of the template's."""
    from tracker.body.markerset import load_markerset
    from tracker.body.template import load_template

    tpl = load_template(template)
    if markerset == "standard":
        return True
    return set(load_markerset(markerset).segments) <= set(tpl.segment_names)


def _markerset(args) -> int:
    from tracker.body.markerset import write_markerset
    from tracker.body.template import load_template
    from tracker.io.recording import read_recording
    from tracker.tracking.derive_markerset import MIN_AGREEMENT, derive_markerset

    template = load_template(args.template)
    rec = read_recording(args.source)
    skeleton = template.skeleton(_read_params(args.params, template)) if args.params else (
        template.skeleton())  # fmt: skip
    name = args.name or Path(args.source).stem
    derived = derive_markerset(rec, skeleton, name=name)
    mset = derived.markerset
    out = Path(args.out or f"{name}_markerset.toml")
    lines = [
        f"derived by bonebench markerset from {args.source} with template {template.name}",
        "(each marker on the segment most of its points lie on in the tracked poses)",
    ]
    for m in derived.doubtful:
        lines.append(f"check {m}: only {100 * derived.agreement[m]:.0f}% of its points chose "
                     f"{mset.segment_of()[m]}")  # fmt: skip
    for m in derived.unplaced:
        lines.append(f"{m}: never seen in a tracked frame, left out")
    write_markerset(mset, out, comment="\n".join(lines))
    counts = mset.counts(template)
    print(f"{out}: {mset.n_markers} markers on {int((counts > 0).sum())} of "
          f"{template.n_segments} segments")  # fmt: skip
    for m in derived.doubtful:
        print(f"warning: {m}: only {100 * derived.agreement[m]:.0f}% of its points lie on "
              f"{mset.segment_of()[m]} (below {100 * MIN_AGREEMENT:.0f}%): check it")  # fmt: skip
    for m in derived.unplaced:
        print(f"warning: {m}: never seen in a tracked frame; left out")
    return 0


def _show(args) -> int:
    from tracker.io.draw import draw_frame
    from tracker.io.recording import read_recording

    rec = read_recording(args.recording)
    out = draw_frame(rec, frame=args.frame, out=args.out)
    print(out)
    return 0


def _track(args) -> int:
    from tracker.body.template import load_template
    from tracker.io.recording import read_recording
    from tracker.tracking.track import track

    for out in args.out or []:  # before tracking: a wrong name fails at once
        if Path(out).suffix.lower() not in (".c3d", ".bvh"):
            raise ValueError(f"{out}: --out writes .c3d (labeled markers) or .bvh (motion)")
    rec = read_recording(args.recording)
    template = load_template(args.template)
    if args.ground_truth:
        skeleton = rec.truth.skeleton() if rec.truth is not None else None
        if skeleton is None:
            raise ValueError(
                f"{args.recording}: --ground-truth needs a recording with a known skeleton"
            )
        if skeleton.template.name != template.name:
            raise ValueError(
                f"{args.recording}: its true skeleton uses template {skeleton.template.name!r}, "
                f"not {template.name!r}"
            )
    elif args.params:
        skeleton = template.skeleton(_read_params(args.params, template))
    else:
        skeleton = template.skeleton()
    markerset = None
    if args.markerset:
        from tracker.body.markerset import load_markerset

        markerset = load_markerset(args.markerset, template)
    result = track(rec, skeleton, start_frame=args.start_frame, objective=args.objective,
                   markerset=markerset)  # fmt: skip
    summary = {"recording": str(args.recording), "template": template.name, **result.summary()}
    if args.save:
        from tracker.tracking.track import save_result

        # what bonebench view needs to draw the skeleton: B, and the template's file
        summary["parameters"] = template.parameter_dict(skeleton.parameters())
        if Path(args.template).suffix and Path(args.template).is_file():
            summary["template_path"] = str(Path(args.template).resolve())
        summary["saved"] = str(save_result(result, args.save, summary))
    for out in args.out or []:
        from tracker.io.export import write_bvh, write_labeled_c3d

        suffix = Path(out).suffix.lower()
        if suffix == ".c3d":
            summary.setdefault("written", []).append(
                str(write_labeled_c3d(rec, result, skeleton, out)))  # fmt: skip
        elif suffix == ".bvh":
            summary.setdefault("written", []).append(
                str(write_bvh(result, skeleton, out, rec.rate)))  # fmt: skip

    _print(summary, args.json)
    return 0


def _view(args) -> int:
    from tracker.io.view import write_view

    print(write_view(args.result, args.out, recording=args.recording,
                     max_frames=args.max_frames))  # fmt: skip
    return 0


def _read_params(path, template):
    """Bone parameters from JSON: {"length_femur": 0.21, ...} (all names) or a list of B."""
    from pathlib import Path

    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such parameter file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from None
    if isinstance(data, dict):
        missing = [n for n in template.parameter_names if n not in data]
        unknown = [n for n in data if n not in template.parameter_names]
        if missing or unknown:
            raise ValueError(
                f"{path}: parameters do not match template {template.name!r}: "
                f"missing {missing}, unknown {unknown}"
            )
        data = [data[n] for n in template.parameter_names]
    return template.check_parameters(data)


def _bench(args) -> int:
    takes = {"tracker": {"body", "profile", "skeletons", "study", "baseline"},
             "landscape": {"body", "profile", "dirs", "seed", "oracle"},
             "labeling": {"body", "markerset", "untold", "rate"},
             "fidelity": {"body", "profile", "skeletons", "seed", "radius"},
             "scaling": {"plot"}}  # fmt: skip
    given = {k for k in ("body", "profile", "skeletons", "study", "dirs", "seed", "oracle", "plot",
                         "markerset", "untold", "rate", "radius", "baseline")
             if getattr(args, k) not in (None, False)}  # fmt: skip
    wrong = sorted(given - takes.get(args.what, set()))
    if wrong:
        raise ValueError(f"bench {args.what} takes no {', '.join('--' + k for k in wrong)}")
    bodies = tuple(args.body) if args.body else None
    if args.what == "landscape":
        from experiments.landscape import landscape

        options = {"bodies": bodies, "profile": args.profile, "n_dirs": args.dirs,
                   "seed": args.seed, "oracle": args.oracle or None}  # fmt: skip
        options = {k: v for k, v in options.items() if v is not None}
        out = landscape(**options, progress=not args.json)
        if args.json:
            print(json.dumps(out))
        return 0
    if args.what == "fidelity":
        from experiments.fidelity import fidelity_ranking

        options = {"bodies": bodies, "profile": args.profile, "n_skeletons": args.skeletons,
                   "seed": args.seed, "radius": args.radius}  # fmt: skip
        _print(fidelity_ranking(**{k: v for k, v in options.items() if v is not None}),
               args.json)  # fmt: skip
        return 0
    if args.what == "scaling":
        from experiments.bench_scaling import bench_scaling

        _print(bench_scaling(plot=args.plot), args.json)
        return 0
    if args.what == "optimizers":
        from experiments.bench_optimizers import run_benchmark
    else:
        from experiments.bench_tracker import run_benchmark
    options = {"bodies": bodies, "profile": args.profile, "n_box": args.skeletons,
               "study": args.study, "baseline": args.baseline}  # fmt: skip
    if args.what == "labeling":
        options = {"body": bodies, "markerset": args.markerset, "told": not args.untold,
                   "rate": args.rate}  # fmt: skip
    options = {k: v for k, v in options.items() if v is not None}
    _print(run_benchmark(args.what, **options), args.json)
    return 0


def _analyze(args) -> int:
    from analysis.analyze import analyze
    from runner.retrack import prepare

    tracked = prepare(args.results, workers=args.workers, progress=not args.quiet)
    findings = analyze(args.results, out=args.out, tracked=tracked)
    for path in findings.files.get("report", []):
        print(path)
    return 0


def _surrogate(args) -> int:
    from runner.surrogate import build_surrogate

    model = build_surrogate(args.results, holdout_seeds=args.holdout_seeds)
    path = model.save(args.out)
    sets = {n: {"trained_on": s.n_train, **s.faithfulness} for n, s in model.sets.items()}
    if args.json:
        print(json.dumps({"model": str(path), "holdout_seeds": args.holdout_seeds, "sets": sets}))
        return 0
    print(f"{path}: surrogates of {', '.join(sets)}")
    for name, row in sets.items():
        line = f"  {name}: {row['trained_on']} (configuration, recording) losses"
        if "held_out" in row:
            line += (f"; {row['held_out']} held out: Spearman {row['spearman']:.3f}, best "
                     f"tenth {row['spearman_best_tenth']:.3f}, median relative error "
                     f"{row['median_relative_error']:.3f}")  # fmt: skip
        print(line)
    return 0


def _surrogate_compare(args) -> int:
    from analysis.surrogate_compare import ranking_agreement

    rows = ranking_agreement(args.real, args.surrogate)
    if args.json:
        print(json.dumps(rows))
        return 0
    for name, row in rows.items():
        order = " < ".join(row["surrogate"])
        print(f"{name}: Kendall tau {row['kendall_tau']:.2f} over {row['optimizers']} "
              f"optimizers; best {row['best_real']} (real), {row['best_surrogate']} "
              f"(surrogate: {order})")  # fmt: skip
    return 0


def _run(args) -> int:
    from runner import load_study, run_study

    study = load_study(args.study, name=args.name, master_seed=args.master_seed)
    summary = run_study(
        study, root=args.results, scheduler=args.scheduler, workers=args.workers,
        progress=not args.quiet,
    )  # fmt: skip
    print(summary.line(study.name))
    for where, why in summary.failed.items():
        print(f"  failed: {where}: {why}")
    return 1 if summary.failed else 0


def _fit(args) -> int:
    from runner.fit import fit

    start = args.start_frame
    if start not in (None, "auto"):
        try:
            start = int(start)
        except ValueError:
            raise ValueError(f"--start-frame {start!r}: a frame number or auto") from None
    o = fit(
        args.template, args.recordings, args.out, optimizer=args.optimizer,
        budget_frames=args.budget_frames, seed=args.seed, start_frame=start,
        height=args.height, scale=args.scale, objective=args.objective,
        scheduler=args.scheduler, progress=not args.quiet, markerset=args.markerset,
    )  # fmt: skip
    for name in o.fitted:
        print(
            f"{name}: loss {o.start[name]['loss']:.5g} with the start template, "
            f"{o.fitted[name]['loss']:.5g} fitted (start frame {o.start_frames[name]})"
        )
    print(f"mean loss: {o.start_loss:.5g} -> {o.fitted_loss:.5g}")
    for w in o.warnings:
        print(f"warning: {w}")
    for key in ("fitted_template", "report", "trace"):
        print(f"{key}: {o.files[key]}")
    return 0 if o.status == "finished" else 1


def _validate_real(args) -> int:
    from experiments.real_validation import (
        REAL_DIR,
        fit_against_baseline,
        format_fit_against_baseline,
        format_references,
        format_spread,
        format_table,
        reference_rows,
        seed_spread,
        validate_real,
    )
    from tracker.body.template import load_template

    folder = Path(args.folder) if args.folder else REAL_DIR
    if not folder.is_dir():
        raise ValueError(f"{folder}: no such folder of C3D files")
    default = load_template(args.template).skeleton()
    fitted = {}
    summaries = sorted(Path(args.fits).glob("*/fit.json")) if args.fits else []
    if args.fits and not summaries:  # else every file would silently get the template
        raise ValueError(
            f"{args.fits}: no bonebench fit outputs here (folders holding fit.json and "
            "fitted_template.toml, as bonebench fit --out writes them)"
        )
    for summary in summaries:
        skeleton = load_template(summary.parent / "fitted_template.toml").skeleton()
        for name in json.loads(summary.read_text())["recordings"]:
            fitted[name] = skeleton
    rows = validate_real(folder, lambda stem: fitted.get(stem, default), seed=args.seed,
                         baseline=default if fitted else None,
                         lingering=args.lingering)  # fmt: skip
    if args.json:
        for row in rows:
            print(json.dumps(row, default=float))
    else:
        print(format_table(rows))
        if len(args.seed) > 1:
            print()
            print(format_spread(seed_spread(rows)))
        if fitted:
            print()
            print(format_fit_against_baseline(fit_against_baseline(rows)))
        print()
        print(format_references(reference_rows(folder, lambda s: fitted.get(s, default),
                                               default)))  # fmt: skip
    return 0


def _print(summary: dict, as_json: bool) -> None:
    """One JSON object on stdout, or one ``key: value`` line per entry."""
    if as_json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bonebench",
        description="Bone parameter estimation for skeleton tracking as a benchmark suite.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("simulate", help="write synthetic recordings with known ground truth")
    p.add_argument("--dataset", default="all", help="sheep, female, male, tiny or all")
    p.add_argument(
        "--profile", default="default", help="full, default, study, medium, small (see README)"
    )
    p.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    p.add_argument("--out", default="results/recordings", help="output folder")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--markerset", default=None,
                   help="the markers to put on the humans: standard (the template's), dense, "
                   "lowerbody or a marker-set file")  # fmt: skip
    p.add_argument("--rate", type=float, default=None, help="frames per second (default 100)")
    for flag in ARTIFACT_SWITCHES:
        p.add_argument(f"--no-{flag.replace('_', '-')}", action="store_true", help=f"no {flag}")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("markerset", help="derive a marker-set file from one labeled trial")
    p.add_argument("--from", dest="source", required=True, help="a labeled .c3d (or .npz)")
    p.add_argument("--template", required=True, help="built-in name or template file")
    p.add_argument("--params", default=None, help="JSON file of bone parameters to track with")
    p.add_argument("--name", default=None, help="the set's name (default: the file's)")
    p.add_argument("--out", default=None, help="output .toml (default <name>_markerset.toml)")
    p.set_defaults(func=_markerset)

    p = sub.add_parser("show", help="draw one frame of a recording as a PNG")
    p.add_argument("recording", help=".npz or .c3d file")
    p.add_argument("--frame", type=int, default=None, help="frame index (default: middle)")
    p.add_argument("--out", default=None, help="PNG path (default: <name>_frame<N>.png here)")
    p.set_defaults(func=_show)

    p = sub.add_parser("track", help="track a recording with a skeleton and score it")
    p.add_argument("--template", required=True, help="built-in name or template file")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--params", help="JSON file of bone parameters (names as the "
                       "template's); default: the template's own values")  # fmt: skip
    group.add_argument("--ground-truth", action="store_true", help="the recording's true skeleton")
    p.add_argument("--recording", required=True, help=".npz or .c3d file")
    p.add_argument("--start-frame", type=int, default=None, help="default: manual, else 0")
    p.add_argument("--objective", choices=["eq4", "eq3"], default="eq4")
    p.add_argument("--markerset", default=None,
                   help="which markers sit on which segment (a marker-set file or built-in "
                   "name; default: the template's counts)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--save", default=None, help="write the result (.npz)")
    p.add_argument("--out", action="append", default=None,
                   help="labeled.c3d (markers, joints) or motion.bvh; repeatable")  # fmt: skip
    p.set_defaults(func=_track)

    p = sub.add_parser("view", help="a tracked recording as an HTML page that plays it in 3-D")
    p.add_argument("result", help="a result of bonebench track --save (.npz)")
    p.add_argument("--out", default=None, help="HTML path (default: RESULT with .html)")
    p.add_argument("--recording", default=None,
                   help="the recording, if it moved since tracking (default: the path the "
                   "result names)")  # fmt: skip
    p.add_argument("--max-frames", type=int, default=2000,
                   help="embed at most this many frames; longer recordings are subsampled "
                   "(default 2000)")  # fmt: skip
    p.set_defaults(func=_view)

    p = sub.add_parser("bench", help="speed benchmarks (figures go into README)")
    p.add_argument(
        "what",
        choices=[
            "kinematics",
            "simulate",
            "tracker",
            "loss",
            "labeling",
            "landscape",
            "optimizers",
            "scaling",
            "fidelity",
        ],
    )
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--plot", default=None, help="scaling: also draw the curves into this image")
    p.add_argument("--body", action="append", default=None,
                   help="tracker, landscape: a body (repeatable; default all three)")  # fmt: skip
    p.add_argument(
        "--profile", default=None, help="tracker, landscape: recordings' profile (study)"
    )
    p.add_argument("--skeletons", type=int, default=None,
                   help="tracker: search-box skeletons per body (default 50)")  # fmt: skip
    p.add_argument("--study", default=None,
                   help="tracker: a finished study's results folder; its incumbents are "
                   "tracked too")  # fmt: skip
    p.add_argument("--baseline", default=None,
                   help="tracker: a git revision whose tracker tracks the same skeletons in "
                   "turn, for speed-ups that do not drift with the machine")  # fmt: skip
    p.add_argument("--dirs", type=int, default=None,
                   help="landscape: random directions per radius (default 20)")  # fmt: skip
    p.add_argument("--seed", type=int, default=None,
                   help="landscape: simulation and direction seed (default 0)")  # fmt: skip
    p.add_argument("--oracle", action="store_true",
                   help="landscape: the same points tracked with the true association too "
                   "(the floor)")  # fmt: skip
    p.add_argument("--markerset", default=None,
                   help="labeling: simulate with this marker set (dense, lowerbody or a "
                   "file) and track told it")  # fmt: skip
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        help="labeling: simulate the recordings at this frame rate (Hz)",
    )
    p.add_argument("--radius", type=float, default=None,
                   help="fidelity: skeletons around the truth at this log-radius, not "
                   "from the whole box")  # fmt: skip
    p.add_argument("--untold", action="store_true",
                   help="labeling: track a --markerset's recordings with the template's "
                   "counts, not told the set")  # fmt: skip
    p.set_defaults(func=_bench)

    p = sub.add_parser("run", help="run a study (resumes; local pool or a Dask cluster)")
    p.add_argument("study", help="study file, e.g. studies/smoke.toml")
    p.add_argument("--results", default=None, help="results folder (default results/<name>)")
    p.add_argument("--name", default=None, help="study name (default: the file's)")
    p.add_argument(
        "--master-seed",
        type=int,
        default=None,
        help="the file's master_seed replaced: the same study with other run seeds",
    )
    p.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)

    p = sub.add_parser("fit", help="fit a template's bone parameters to your recordings")
    p.add_argument("--template", required=True, help="built-in name or template file")
    p.add_argument("--recordings", nargs="+", required=True, help=".c3d or .npz files")
    p.add_argument("--optimizer", default="smac", help="any registered optimizer (smac)")
    p.add_argument(
        "--budget-frames",
        type=float,
        default=None,
        help="frames to track in all (default: 50 passes over the recordings)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--start-frame",
        default=None,
        help="N for every recording, or auto (optimized per recording); default 0",
    )
    p.add_argument(
        "--height",
        type=float,
        default=None,
        help="scale a template to this standing height (m) first",
    )
    p.add_argument("--scale", type=float, default=None, help="or by this factor")
    p.add_argument("--objective", choices=["eq4", "eq3"], default="eq4")
    p.add_argument("--markerset", default=None,
                   help="your marker-set file (which markers sit on which segment; "
                   "bonebench markerset derives one from a labeled trial)")  # fmt: skip
    p.add_argument("--out", default="results/fit", help="output folder (default results/fit)")
    p.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_fit)

    p = sub.add_parser("validate-real", help="score the tracker on the real C3D files")
    p.add_argument("--folder", default=None, help="C3D folder (default ../shared/data/real)")
    p.add_argument(
        "--template",
        default="human_male",
        help="template for files no fit covers (default human_male)",
    )
    p.add_argument("--fits", default=None,
                   help="folder of bonebench fit outputs: each file is tracked with the fitted "
                   "template of the fit that includes it")  # fmt: skip
    p.add_argument("--seed", type=int, nargs="+", default=[0],
                   help="shuffle and degradation seeds; with several, a table of each "
                   "score's mean and range follows (default 0)")  # fmt: skip
    p.add_argument("--lingering", type=int, default=0,
                   help="also this many ghosts that drift near the body for the whole take "
                   "(default 0)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="one JSON object per file and seed")
    p.set_defaults(func=_validate_real)

    p = sub.add_parser("surrogate", help="a surrogate benchmark learned from a study's results")
    actions = p.add_subparsers(dest="action", required=True)
    b = actions.add_parser("build", help="train the surrogate of each Eq. 4 set of RESULTS")
    b.add_argument("results", help="a study's results folder, e.g. results/default")
    b.add_argument("--out", required=True, help="the model file to write (a pickle)")
    b.add_argument("--holdout-seeds", type=int, nargs="*", default=[],
                   help="seed indices whose runs are left out and predicted: the model's "
                   "faithfulness (default: none, train on all)")  # fmt: skip
    b.add_argument("--json", action="store_true", help="one JSON object on stdout")
    b.set_defaults(func=_surrogate)
    c = actions.add_parser("compare", help="Table I's ranking on the surrogate against the real")
    c.add_argument("real", help="the real study's results folder (analyzed)")
    c.add_argument("surrogate", help="the surrogate study's results folder (analyzed)")
    c.add_argument("--json", action="store_true", help="one JSON object on stdout")
    c.set_defaults(func=_surrogate_compare)

    p = sub.add_parser("analyze", help="figures, tables and the report of a study's results")
    p.add_argument("results", help="a study's results folder, e.g. results/default")
    p.add_argument("--out", default=None, help="report folder (default RESULTS/report)")
    p.add_argument("--workers", type=int, default=None, help="processes for validation")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_analyze)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(f"bonebench {args.command}: interrupted; what was recorded is kept, and the same "
              "command again resumes", file=sys.stderr)  # fmt: skip
        return 130
    except BonebenchError as exc:
        print(f"bonebench {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"bonebench {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
