"""The ``bonebench`` command: one subcommand per job, each a thin shell over a library call.

Stage modules are imported inside each handler so that ``bonebench --help`` is fast and a
subcommand pulls in only what it uses.
"""

from __future__ import annotations

import argparse
import json
import sys

from bonebench.errors import BonebenchError

ARTIFACT_SWITCHES = ("noise", "soft_tissue", "drift", "occlusion", "dropouts", "ghosts")


def _simulate(args) -> int:
    from tracker.datasets import ARTIFACTS
    from tracker.simulate import DATASETS, simulate_dataset

    names = list(DATASETS) if args.dataset == "all" else [args.dataset]
    switched_off = [a for a in ARTIFACT_SWITCHES if getattr(args, f"no_{a}")]
    for name in names:
        paths = simulate_dataset(
            name,
            args.out,
            profile=args.profile,
            seed=args.seed,
            artifacts=ARTIFACTS.without(*switched_off),
            progress=not args.quiet,
        )
        if not args.quiet:
            print(f"{name}: {len(paths)} recordings in {paths[0].parent}")
    return 0


def _show(args) -> int:
    from tracker.draw import draw_frame
    from tracker.recording import read_recording

    rec = read_recording(args.recording)
    out = draw_frame(rec, frame=args.frame, out=args.out)
    print(out)
    return 0


def _bench(args) -> int:
    from tracker.bench import run_benchmark

    result = run_benchmark(args.what)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bonebench",
        description="Bone parameter estimation for skeleton tracking as a benchmark suite.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("simulate", help="write synthetic recordings with known ground truth")
    p.add_argument("--dataset", default="all", help="sheep, female, male, tiny or all")
    p.add_argument("--profile", default="default", help="full, default, small (see README)")
    p.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    p.add_argument("--out", default="results/recordings", help="output folder")
    p.add_argument("--quiet", action="store_true")
    for flag in ARTIFACT_SWITCHES:
        p.add_argument(f"--no-{flag.replace('_', '-')}", action="store_true", help=f"no {flag}")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("show", help="draw one frame of a recording as a PNG")
    p.add_argument("recording", help=".npz or .c3d file")
    p.add_argument("--frame", type=int, default=None, help="frame index (default: middle)")
    p.add_argument("--out", default=None, help="PNG path (default: <name>_frame<N>.png here)")
    p.set_defaults(func=_show)

    p = sub.add_parser("bench", help="speed benchmarks (figures go into README)")
    p.add_argument("what", choices=["kinematics", "simulate"])
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=_bench)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BonebenchError as exc:
        print(f"bonebench {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"bonebench {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
