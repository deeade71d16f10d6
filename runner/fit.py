"""``bonebench fit``: the paper's method as a tool. Optimize a template's bone parameters B
(and, with ``start_frame="auto"``, each recording's start frame) on a user's own recordings,
through the study runner (so a fit resumes, shows progress and can run on a Dask cluster),
then write the fitted skeleton as a template file, a report and the trace.

Layout of the output folder::

    start_template.toml    the template as scaled to the subject (the centre of the box)
    fitted_template.toml   the fitted skeleton as a template (its defaults are the fit)
    fitted_params.json     the fitted B by name (``bonebench track --params``)
    fit.json               what was fitted to what, the chosen configuration, the losses
    report.md, skeletons.png
    runs/fit/<optimizer>/0/trace.jsonl, run.json, result.json, log.txt   (the runner's)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bonebench.errors import BonebenchError

__all__ = ["FitError", "FitOutcome", "fit", "standing_height"]

SET_NAME = "fit"
EVALUATIONS_BY_DEFAULT = 50  # default budget: this many evaluations of every recording
MAX_CANDIDATES = 10  # the run's last incumbents scored on every recording to choose the fit
POOR_SHARE = 0.25  # a fit leaving this share of observations unlabeled (or segments
# uncovered) is reported as poor: the template probably does not match the subject


class FitError(BonebenchError, ValueError):
    """The fit cannot start: bad options, or recordings that cannot be fitted together."""


@dataclass
class FitOutcome:
    """What :func:`fit` returns: per recording, the summary of tracking it with the start
    template and with the fit, and the files written."""

    out: Path
    status: str  # the run's status: "finished" or "failed"
    start: dict[str, dict] = field(default_factory=dict)
    fitted: dict[str, dict] = field(default_factory=dict)
    start_frames: dict[str, int] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    validated: dict = field(default_factory=dict)  # how the fit was chosen
    config: dict = field(default_factory=dict)  # the chosen configuration (B, start frames)
    # per bone, the fitted length against the reference from the recordings' labels
    references: dict = field(default_factory=dict)

    @property
    def start_loss(self) -> float:
        return float(np.mean([s["loss"] for s in self.start.values()]))

    @property
    def fitted_loss(self) -> float:
        return float(np.mean([s["loss"] for s in self.fitted.values()]))


def standing_height(template) -> float:
    """Height of the template's reference pose from the sole to the top joint: the extent
    of its joints plus the muscle width of the lowest segment (the foot's half thickness).
    For the built-in male template this gives 1.738 m (its stature is 1.741 m)."""
    from tracker.body.kinematics import forward_kinematics, identity_quaternions

    sk = template.skeleton()
    bones = forward_kinematics(sk, np.zeros(3), identity_quaternions(template.n_bodies))
    z = np.concatenate([bones.start[:, 2], bones.end[:, 2]])
    lowest = int(np.argmin(np.minimum(bones.start[:, 2], bones.end[:, 2])))
    return float(z.max() - z.min() + sk.widths[lowest])


def _scale(template, height, scale) -> float:
    if height is not None and scale is not None:
        raise FitError("give --height or --scale, not both")
    if height is not None:
        if not np.isfinite(height) or not 0.3 <= height <= 3.0:
            raise FitError(f"--height {height}: expected a standing height in metres (0.3 to 3)")
        return float(height / standing_height(template))
    if scale is None:
        return 1.0
    if not np.isfinite(scale) or not 0.1 <= scale <= 10.0:
        raise FitError(f"--scale {scale}: expected a factor between 0.1 and 10")
    return float(scale)


def _template_ref(template: str) -> str:
    """A built-in template by name, a file by absolute path (runs may change directory)."""
    from tracker.body.template import builtin_templates

    if template in builtin_templates():
        return template
    path = Path(template)
    if not path.is_file():
        raise FitError(f"{template}: no such template file or built-in template "
                       f"(built-ins: {', '.join(builtin_templates())})")  # fmt: skip
    return str(path.resolve())


def fit(
    template: str,
    recordings: list[str | Path],
    out: str | Path,
    optimizer: str = "smac",
    budget_frames: float | None = None,
    seed: int = 0,
    start_frame: str | int | None = None,
    height: float | None = None,
    scale: float | None = None,
    objective: str = "eq4",
    scheduler: str | None = None,
    progress: bool = True,
    markerset: str | None = None,
) -> FitOutcome:
    """Fit ``template`` to ``recordings`` and write the results into ``out``. Running the
    same call again resumes an interrupted fit (or, with a larger budget, continues it).
    ``markerset``: the lab's marker-set file (which markers sit on which segment)."""
    from benchmarks import SkeletonBenchmark
    from runner import run_study
    from runner.study import RunSpec, Study
    from tracker.body.template import load_template

    out = Path(out)
    if not recordings:
        raise FitError("no recordings given")
    paths = []
    for r in recordings:
        p = Path(r)
        if not p.is_file():
            raise FitError(f"{r}: no such recording file")
        paths.append(str(p.resolve()))
    if len(set(paths)) != len(paths):
        raise FitError("a recording is listed twice")
    ref = _template_ref(template)
    factor = _scale(load_template(ref), height, scale)
    auto = start_frame == "auto"
    start_at = None if start_frame in (None, "auto") else int(start_frame)
    options = {"recordings": paths, "template": ref, "scale": factor, "start_at": start_at}
    if markerset is not None:
        is_file = Path(markerset).is_file()
        options["markerset"] = str(Path(markerset).resolve()) if is_file else markerset
    try:  # read and check everything here, before any run starts
        bench = SkeletonBenchmark("own", objective=objective, start_frame=auto, **options)
    except ValueError as exc:
        raise FitError(str(exc)) from None
    _check_observed(bench)
    if budget_frames is None:
        budget_frames = EVALUATIONS_BY_DEFAULT * sum(r.n_frames for r in bench.recordings)
    if not budget_frames > 0:
        raise FitError(f"--budget-frames {budget_frames}: must be positive")

    spec = RunSpec(
        study="fit", set_name=SET_NAME, optimizer=optimizer, seed_index=0, seed=int(seed),
        budget=float(budget_frames), benchmark="skeleton", dataset=None, objective=objective,
        start_frame=auto, benchmark_options=options,
        optimizer_options=_optimizer_options(optimizer, len(paths)),
    )  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    summary = run_study(Study("fit", None, int(seed), (spec,)), root=out / "runs",
                        scheduler=scheduler, workers=1, progress=progress)  # fmt: skip
    folder = out / "runs" / spec.path
    if summary.failed:
        why = next(iter(summary.failed.values()))
        raise FitError(f"the fit's run failed: {why} (see {folder}/log.txt, error.txt)")
    result = json.loads((folder / "result.json").read_text())
    result["optimizer"] = optimizer
    config, validated = _best_incumbent(bench, spec, out / "runs", folder, progress)
    return _finish(bench, result, config, validated, out, folder)


def _optimizer_options(optimizer: str, n_recordings: int) -> dict:
    """A racing optimizer (SMAC) starts from the template when it races over several
    recordings: without it, the incumbent that challengers race against may fit one take
    and fail the other. On one recording the template's basin holds the search instead."""
    from optimizers.registry import get_optimizer

    if get_optimizer(optimizer).racing and n_recordings > 1:
        return {"include_default": True}
    return {}


def _best_incumbent(bench, spec, root: Path, folder: Path, progress: bool):
    """The run's incumbents (the last few, and the start template) scored on every
    recording, and the best of them. SMAC races: its incumbent may have been seen on one
    recording only, so the fit is chosen by the mean over all (Eq. 12). Losses in the
    trace are reused; the rest is tracked once and cached in ``runs/validation.jsonl``."""
    from runner.trace import read_trace
    from runner.validate import Validator

    records = read_trace(folder / "trace.jsonl")
    seen, candidates = set(), []
    for c in [r.get("incumbent") for r in reversed(records)]:
        key = json.dumps(c, sort_keys=True)
        if c and key not in seen and len(candidates) < MAX_CANDIDATES:
            seen.add(key)
            candidates.append(c)
    default = dict(bench.configuration_space().get_default_configuration())
    candidates.append(default)
    validator = Validator(root, workers=1)
    validator.learn(spec, bench.instances, records)
    for c in candidates:
        validator.need(spec, c)
    validator.run(progress=progress)
    scored = [(validator.loss(spec, c), k, c) for k, c in enumerate(candidates)]
    loss, _, best = min(scored, key=lambda item: item[:2])
    return best, {"loss": loss, "candidates": len(candidates), "is_start": best == default}


def _check_observed(bench) -> None:
    for r in bench.recordings:
        if len(r.points) == 0:
            where = r.meta.get("source") or r.name
            raise FitError(f"{where}: no marker is observed in any of its {r.n_frames} "
                           "frames; nothing to fit")  # fmt: skip


def _finish(bench, result: dict, config: dict, validated: dict, out: Path, folder: Path):
    """Track every recording with the start template and the fit; write the files."""
    from tracker.body.template_file import write_template
    from tracker.io.draw_skeletons import draw_skeletons
    from tracker.tracking.track import track

    tpl = bench.template
    start_sk = tpl.skeleton()
    fitted_sk = tpl.skeleton([config[n] for n in tpl.parameter_names])
    outcome = FitOutcome(out=out, status=result["status"], validated=validated, config=config)
    for rec in bench.recordings:
        start = config.get(bench.start_parameter(rec.name), bench.start_at)
        outcome.start_frames[rec.name] = int(start or 0)
        how = {"objective": bench.objective, "markerset": bench.markerset}
        outcome.start[rec.name] = track(rec, start_sk, start_frame=bench.start_at,
                                        **how).summary()  # fmt: skip
        outcome.fitted[rec.name] = track(rec, fitted_sk, start_frame=start, **how).summary()
    name = f"{tpl.name}_fitted"
    describe = (f"{tpl.name} fitted by bonebench fit ({result['trials']} trials, "
                f"{result['spent']:.0f} frames) to: {', '.join(outcome.fitted)}")  # fmt: skip
    files = outcome.files
    files["start_template"] = write_template(tpl, out / "start_template.toml")
    files["fitted_template"] = write_template(tpl, out / "fitted_template.toml",
                                              skeleton=fitted_sk, name=name,
                                              description=describe)  # fmt: skip
    params = {n: float(v) for n, v in zip(tpl.parameter_names, fitted_sk.parameters(),
                                          strict=True)}  # fmt: skip
    files["fitted_params"] = out / "fitted_params.json"
    files["fitted_params"].write_text(json.dumps(params, indent=1) + "\n")
    files["skeletons"] = draw_skeletons(fitted_sk, start_sk, out / "skeletons.png",
                                        labels=("fitted", "start template"))  # fmt: skip
    files["trace"] = folder / "trace.jsonl"
    outcome.references = _references(bench, fitted_sk)
    outcome.warnings = _warnings(outcome)
    files["summary"] = out / "fit.json"
    files["summary"].write_text(json.dumps({
        "template": tpl.name, "scale": bench.scale, "objective": bench.objective,
        "markerset": bench.markerset_name,
        "recordings": {r.name: r.meta.get("source") for r in bench.recordings},
        "config": config, "start_frames": outcome.start_frames, "validated": validated,
        "start_loss": outcome.start_loss, "fitted_loss": outcome.fitted_loss,
        "start": outcome.start, "fitted": outcome.fitted, "warnings": outcome.warnings,
        "trials": result["trials"], "spent": result["spent"], "optimizer": result["optimizer"],
        "references": outcome.references,
    }, indent=1, default=float) + "\n")  # fmt: skip
    files["report"] = out / "report.md"
    files["report"].write_text(_report(outcome, bench, result))
    return outcome


WARN_LENGTH = 0.03  # m: a fitted bone this far from the labels' reference is warned about


def _references(bench, fitted_sk) -> dict:
    """Per bone, the reference length from the recordings' labels (the mean over the
    recordings that give one; :mod:`tracker.body.reference_lengths`) and the fitted one."""
    from tracker.body.reference_lengths import (
        BONES,
        bone_length,
        labeled_trajectories,
        reference_lengths,
        subject_references,
    )

    per = {b: [] for b in BONES}
    methods = {}
    for rec in bench.recordings:
        if rec.truth is None or not rec.truth.marker_names:
            continue
        for bone, ref in subject_references(reference_lengths(labeled_trajectories(rec))).items():
            methods[bone] = ref.method
            if np.isfinite(ref.length):
                per[bone].append(ref.length)
    out = {}
    for bone, lengths in per.items():
        fitted = bone_length(fitted_sk, bone)
        if not lengths or not np.isfinite(fitted):
            continue
        out[bone] = {"reference": float(np.mean(lengths)), "recordings": len(lengths),
                     "fitted": fitted, "method": methods[bone]}  # fmt: skip
    return out


def _warnings(o: FitOutcome) -> list[str]:
    w = []
    for bone, r in o.references.items():
        if abs(r["fitted"] - r["reference"]) > WARN_LENGTH:
            w.append(f"fitted {bone} {100 * r['fitted']:.1f} cm, but the labels give "
                     f"{100 * r['reference']:.1f} cm ({r['method']}): the fit is not "
                     "anatomical there")  # fmt: skip
    if o.validated.get("is_start"):
        w.append("no incumbent of the run beats the start template on all recordings; the "
                 "start template is returned as the fit")  # fmt: skip
    elif o.fitted_loss >= o.start_loss:
        w.append(f"the fit ({o.fitted_loss:.4g}) is not better than the start template "
                 f"({o.start_loss:.4g}): a larger budget, or another template")  # fmt: skip
    for name, s in o.fitted.items():
        if s["mean_uo"] > POOR_SHARE or s["mean_cov"] > POOR_SHARE:
            w.append(
                f"{name}: poor fit: {100 * s['mean_uo']:.0f}% of observations stay "
                f"unlabeled and {100 * s['mean_cov']:.0f}% of segments have no marker; the "
                "template probably does not match the subject"
            )
    return w


def _report(o: FitOutcome, bench, result: dict) -> str:
    keys = ("loss", "mean_fhat", "mean_cy", "mean_uo", "mean_cov", "reinitializations")
    lines = [
        f"# Fit of {bench.template.name} ({bench.objective})",
        "",
        f"- {result['optimizer']}: {result['trials']} trials, {result['spent']:.0f} frames tracked "
        f"(budget {result['budget']:.0f}), status {result['status']}",
        f"- template scaled by {bench.scale:.4f} before the search (box 0.5 to 2 times)",
        f"- the fit is the best of {o.validated['candidates']} candidates (the run's last "
        "incumbents and the start template) by the mean loss over all recordings",
        f"- mean loss over the recordings: start template {o.start_loss:.5g}, "
        f"fitted {o.fitted_loss:.5g}",
        "",
        "| recording | skeleton | start frame | " + " | ".join(keys) + " |",
        "|---|---|---|" + "---|" * len(keys),
    ]
    for name in o.fitted:
        for label, s in (("start template", o.start[name]), ("fitted", o.fitted[name])):
            cells = [f"{s[k]:.4g}" if isinstance(s[k], float) else str(s[k]) for k in keys]
            lines.append(f"| {name} | {label} | {s['start_frame']} | " + " | ".join(cells) + " |")
    lines += ["", "Fitted parameters (m):", ""]
    params = json.loads(o.files["fitted_params"].read_text())
    start = bench.template.default_parameters()
    lines += ["| parameter | start | fitted | ratio |", "|---|---|---|---|"]
    for (n, v), v0 in zip(params.items(), start, strict=True):
        lines.append(f"| {n} | {v0:.4f} | {v:.4f} | {v / v0:.3f} |")
    if o.references:
        lines += [
            "",
            "Fitted bones against references from the labels alone (cm):",
            "",
            "| bone | reference | fitted | difference | method |",
            "|---|---|---|---|---|",
        ]
        for bone, r in o.references.items():
            lines.append(
                f"| {bone} | {100 * r['reference']:.1f} | {100 * r['fitted']:.1f} | "
                f"{100 * (r['fitted'] - r['reference']):+.1f} | {r['method']} |"
            )
    if o.warnings:
        lines += ["", "## Warnings", "", *[f"- {w}" for w in o.warnings]]
    rel = {k: p.relative_to(o.out) for k, p in o.files.items() if k != "report"}
    lines += ["", "![start template and fit](skeletons.png)", "", "Files: " + ", ".join(
        f"`{p}`" for p in rel.values()), ""]  # fmt: skip
    return "\n".join(lines)
