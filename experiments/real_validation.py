"""Validation on the real labeled C3D files: strip labels, degrade, track, score.

For each file: :func:`tracker.io.c3d.read_c3d` (labels hidden, frames shuffled),
:func:`tracker.synthetic.degrade.degrade` (occlusion bursts, added ghosts),
:func:`tracker.tracking.track.track` with a given skeleton, then the scores of
:mod:`tracker.tracking.evaluate` that need no true
skeleton. The bars of the issue (purity >= 95%, no lost track, the HDM05 ghosts unlabeled
in >= 95% of frames) are checked by :func:`bars`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from tracker.body.template import Skeleton
from tracker.io.c3d import UNIT_SCALE, read_c3d
from tracker.synthetic.degrade import ADDED_GHOST, LINGERING_GHOST, degrade
from tracker.tracking import evaluate as ev
from tracker.tracking.track import track

__all__ = [
    "REAL_DIR",
    "bars",
    "fit_against_baseline",
    "format_fit_against_baseline",
    "format_references",
    "format_spread",
    "format_table",
    "ghost_sources",
    "reference_rows",
    "seed_spread",
    "validate_file",
    "validate_real",
]

REAL_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "real"
BAR = 0.95
# issue 20: a fitted bone against the lab's own labels (m)
LENGTH_BAR = {"thigh": 0.02, "shank": 0.02, "upper_arm": 0.03, "forearm": 0.03}


def validate_file(
    path: str | Path,
    skeleton: Skeleton,
    seed: int = 0,
    occlusion_share: float = 0.10,
    ghosts_per_frame: int = 2,
    lingering: int = 0,
) -> dict:
    """Scores of one file (keys in :func:`format_table`; shares are 0..1, NaN: not
    applicable). ``seed`` drives both the shuffle and the degradation; ``lingering``
    ghosts stay near the body for the whole take (:func:`degrade`)."""
    path = Path(path)
    rec = degrade(read_c3d(path, seed=seed), occlusion_share, ghosts_per_frame, seed=seed,
                  lingering=lingering)  # fmt: skip
    res = track(rec, skeleton)
    lab, ids, pts, off = rec.truth.labels, res.identities, rec.points, rec.offsets
    reinit = int(res.reinitializations)
    no_loss = ev.frames_without_loss(res)
    return {
        "file": path.stem,
        "template": skeleton.template.name,
        "seed": seed,
        "n_frames": rec.n_frames,
        "occlusion_share": rec.meta["degrade"]["occlusion_share_measured"],
        "purity": ev.labeling_purity(lab, ids, pts, off),
        "purity_literal": ev.labeling_purity(lab, ids),
        "labeled_share": ev.labeled_share(lab, ids, pts, off),
        "labeling_accuracy": res.truth.get("labeling_accuracy", math.nan),
        "frames_without_loss": no_loss,
        "reinitializations": reinit,
        "no_lost_track": bool(no_loss == 1.0),  # a restart that holds every frame is no loss
        "sides_right": ev.sides_right(rec, skeleton, res),  # low: tracked facing backwards
        "fps": res.frames_tracked / max(res.cpu_time, 1e-9),
        "loss": res.loss,
        "identities": int(res.n_markers),
        "added_ghost_unlabeled": ev.ghost_unlabeled_share(lab, ids, ADDED_GHOST),
        "lingering_ghost_unlabeled": ev.ghost_unlabeled_share(lab, ids, LINGERING_GHOST),
        "file_ghost_unlabeled": ev.ghost_unlabeled_share(lab, ids, -1),
        "file_ghost_unlabeled_by_label": _by_ghost_label(path, rec, ids),
        "copy_unlabeled": ev.copy_unlabeled_share(lab, ids, pts, off),
    }


def validate_real(
    folder: str | Path = REAL_DIR,
    skeleton_for: Skeleton | Mapping[str, Skeleton] | Callable[[str], Skeleton] | None = None,
    seed: int | Sequence[int] = 0,
    occlusion_share: float = 0.10,
    ghosts_per_frame: int = 2,
    baseline: Skeleton | None = None,
    lingering: int = 0,
) -> list[dict]:
    """:func:`validate_file` for every ``*.c3d`` in ``folder`` (sorted by name) and every
    seed (one or several; rows by file, then seed).

    ``skeleton_for``: one skeleton for all files, or a mapping / function from file stem
    to skeleton; by default the built-in ``human_male`` template. ``baseline``: a file
    tracked with another skeleton (a fit) is tracked with this one too, its row right
    after (:func:`fit_against_baseline` compares them)."""
    if skeleton_for is None:
        from tracker.body.template import load_template

        skeleton_for = load_template("human_male").skeleton()
    rows = []
    for path in sorted(Path(folder).glob("*.c3d")):
        if isinstance(skeleton_for, Skeleton):
            sk = skeleton_for
        elif isinstance(skeleton_for, Mapping):
            sk = skeleton_for[path.stem]
        else:
            sk = skeleton_for(path.stem)
        for one in [seed] if isinstance(seed, int) else seed:
            how = (occlusion_share, ghosts_per_frame, lingering)
            rows.append(validate_file(path, sk, one, *how))
            if baseline is not None and sk is not baseline:
                rows.append(validate_file(path, baseline, one, *how))
    return rows


def fit_against_baseline(rows: list[dict]) -> list[dict]:
    """Per file and seed tracked with two skeletons (:func:`validate_real` with a
    ``baseline``): the fit's and the baseline's loss, purity, markers labeled, restarts and
    identities, and whether the fit is no worse on purity, markers labeled and restarts
    (issue 19: a lower loss must mean better tracking)."""
    by_key: dict[tuple, list[dict]] = {}
    for row in rows:
        by_key.setdefault((row["file"], row["seed"]), []).append(row)
    out = []
    for (name, seed), pair in by_key.items():
        if len(pair) != 2:
            continue
        fit, base = pair
        item = {"file": name, "seed": seed, "fit": fit["template"], "baseline": base["template"]}
        for key in ("loss", "purity", "labeled_share", "reinitializations", "identities"):
            item[key] = (fit[key], base[key])
        item["no_worse"] = bool(
            fit["purity"] >= base["purity"]
            and fit["labeled_share"] >= base["labeled_share"]
            and fit["reinitializations"] <= base["reinitializations"]
        )
        out.append(item)
    return out


def format_fit_against_baseline(items: list[dict]) -> str:
    """A markdown table of :func:`fit_against_baseline`: each score as fit / baseline."""
    lines = [
        "| file | seed | Eq. 4 loss | purity | markers labeled | re-inits | identities "
        "| fit no worse |",
        "|" + "---|" * 8,
    ]
    for it in items:
        (lf, lb), (pf, pb), (sf, sb) = it["loss"], it["purity"], it["labeled_share"]
        (rf, rb), (idf, idb) = it["reinitializations"], it["identities"]
        lines.append(
            f"| {it['file']} | {it['seed']} | {lf:.4f} / {lb:.4f} | {pf:.1%} / {pb:.1%} "
            f"| {sf:.1%} / {sb:.1%} | {rf} / {rb} | {idf} / {idb} "
            f"| {'yes' if it['no_worse'] else 'no'} |"
        )
    return "\n".join(lines)


def bars(row: dict) -> dict[str, bool]:
    """The issue's bars for one row. The ghost bar applies to files with ghost points: it
    is given both literally (the ``*N`` row unlabeled) and as copies (a marker and its exact
    copy got at most one identity), since for an exact copy only the second is decidable."""
    out = {"purity": row["purity"] >= BAR, "no_lost_track": row["no_lost_track"]}
    if not math.isnan(row["file_ghost_unlabeled"]):
        out["file_ghosts_literal"] = row["file_ghost_unlabeled"] >= BAR
        if not math.isnan(row["copy_unlabeled"]):
            out["file_ghosts_as_copies"] = row["copy_unlabeled"] >= BAR
    return out


_COLUMNS = (  # key, header, format
    ("file", "file", "{}"),
    ("seed", "seed", "{}"),
    ("template", "template", "{}"),
    ("n_frames", "frames", "{}"),
    ("purity", "purity", "{:.1%}"),
    ("purity_literal", "purity (copies as ghosts)", "{:.1%}"),
    ("labeled_share", "markers labeled", "{:.1%}"),
    ("frames_without_loss", "frames not lost", "{:.1%}"),
    ("reinitializations", "re-inits", "{}"),
    ("sides_right", "sides right", "{:.0%}"),
    ("fps", "frames/s", "{:.0f}"),
    ("loss", "Eq. 4 loss", "{:.4f}"),
    ("identities", "identities", "{}"),
    ("added_ghost_unlabeled", "added ghosts unlabeled", "{:.1%}"),
    ("lingering_ghost_unlabeled", "lingering ghosts unlabeled", "{:.1%}"),
    ("copy_unlabeled", "copy not a 2nd marker", "{:.1%}"),
    ("file_ghost_unlabeled_by_label", "file ghosts unlabeled (literal)", None),
)


def format_table(rows: list[dict]) -> str:
    """A markdown table of :func:`validate_file` rows ("-" where not applicable)."""
    lines = [
        "| " + " | ".join(h for _, h, _ in _COLUMNS) + " |",
        "|" + "---|" * len(_COLUMNS),
    ]
    for row in rows:
        cells = []
        for key, _, fmt in _COLUMNS:
            v = row[key]
            if fmt is None:
                cells.append(", ".join(f"{k} {s:.1%}" for k, s in v.items()) or "-")
            elif isinstance(v, float) and math.isnan(v):
                cells.append("-")
            else:
                cells.append(fmt.format(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


SPREAD = (  # key, header, format of mean, min and max
    ("purity", "purity", "{:.1%}"),
    ("labeled_share", "markers labeled", "{:.1%}"),
    ("frames_without_loss", "frames not lost", "{:.1%}"),
    ("reinitializations", "re-inits", "{:.0f}"),
    ("sides_right", "sides right", "{:.0%}"),
    ("loss", "Eq. 4 loss", "{:.4f}"),
)


def seed_spread(rows: list[dict]) -> list[dict]:
    """Per file (and skeleton, where a file was tracked with two), over the seeds among
    ``rows``: (mean, min, max) of the main scores, and how many seeds tracked without
    loss. One seed's figures are one draw: the shuffle and the degradation move single
    files by tens of points."""
    by_file: dict[tuple, list[dict]] = {}
    for row in rows:
        by_file.setdefault((row["file"], row["template"]), []).append(row)
    several = {f for f, _ in by_file if sum(g == f for g, _ in by_file) > 1}
    out = []
    for (name, template), rs in by_file.items():
        label = f"{name} ({template})" if name in several else name
        item = {"file": label, "seeds": [r["seed"] for r in rs]}
        for key, _, _ in SPREAD:
            v = np.array([r[key] for r in rs], dtype=float)
            v = v[~np.isnan(v)]  # not applicable (sides right: markers not named for sides)
            item[key] = (
                (float(v.mean()), float(v.min()), float(v.max())) if len(v) else (math.nan,) * 3
            )
        item["no_lost_track"] = sum(bool(r["no_lost_track"]) for r in rs)
        out.append(item)
    return out


def format_spread(spread: list[dict]) -> str:
    """A markdown table of :func:`seed_spread`: mean (min to max) per score."""
    heads = ["file", "seeds"] + [f"{h}, mean (min-max)" for _, h, _ in SPREAD]
    lines = [
        "| " + " | ".join(heads + ["seeds without loss"]) + " |",
        "|" + "---|" * (len(heads) + 1),
    ]
    for item in spread:
        cells = [item["file"], ",".join(str(s) for s in item["seeds"])]
        for key, _, fmt in SPREAD:
            mean, lo, hi = item[key]
            if math.isnan(mean):
                cells.append("-")
                continue
            cells.append(f"{fmt.format(mean)} ({fmt.format(lo)}-{fmt.format(hi)})")
        cells.append(f"{item['no_lost_track']}/{len(item['seeds'])}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ghost_sources(path: str | Path) -> dict[str, str | None]:
    """For each ``*N`` point of a C3D file, the marker it is an exact copy of (equal within
    ``evaluate.COPY_TOL`` in every frame where both are seen), or None."""
    import ezc3d

    c = ezc3d.c3d(str(path))
    params = c["parameters"]["POINT"]
    names = [str(s).strip().rsplit(":", 1)[-1] for s in params["LABELS"]["value"]]
    unit = str(params.get("UNITS", {}).get("value", ["mm"])[0]).strip()
    xyz = c["data"]["points"][:3].transpose(1, 2, 0) / UNIT_SCALE.get(unit, 1000.0)
    out = {}
    for g, name in enumerate(names):
        if not name.startswith("*"):
            continue
        out[name] = None
        for m, other in enumerate(names):
            both = np.all(np.isfinite(xyz[g]), axis=1) & np.all(np.isfinite(xyz[m]), axis=1)
            if other.startswith("*") or not both.any():
                continue
            if np.abs(xyz[g][both] - xyz[m][both]).max() <= ev.COPY_TOL:
                out[name] = other
                break
    return out


def _by_ghost_label(path: Path, rec, identities) -> dict[str, float]:
    """Share of frames each ``*N`` point stayed unlabeled, by its C3D label. A ghost row is
    told apart from the others by the marker it copies; rows that copy no marker are
    pooled under ``*other``."""
    labels = rec.truth.labels
    if not np.any(labels == -1):
        return {}
    copies, originals = ev.copy_pairs(labels, rec.points, rec.offsets)
    source = np.full(len(labels), -1)
    source[copies] = labels[originals]
    names = rec.truth.marker_names
    ghost = labels == -1
    out = {}
    for gname, marker in ghost_sources(path).items():
        if marker is not None and marker in names:
            rows = ghost & (source == names.index(marker))
            if rows.any():
                out[f"{gname}={marker}"] = float(np.mean(identities[rows] < 0))
    rest = ghost & (source < 0)
    if rest.any():
        out["*other"] = float(np.mean(identities[rest] < 0))
    return out


def reference_rows(
    folder: str | Path,
    skeleton_for: Callable[[str], Skeleton],
    template: Skeleton,
) -> list[dict]:
    """Per file and bone: the reference length from the file's labels alone
    (:mod:`tracker.body.reference_lengths`), the template's and the fit's length, and
    whether the fit is within :data:`LENGTH_BAR` of the reference."""
    from tracker.body.reference_lengths import (
        bone_length,
        labeled_trajectories,
        reference_lengths,
        subject_references,
    )

    rows = []
    for path in sorted(Path(folder).glob("*.c3d")):
        refs = reference_lengths(labeled_trajectories(read_c3d(path)))
        fitted = skeleton_for(path.stem)
        for bone, ref in subject_references(refs).items():
            fit_len, tpl_len = bone_length(fitted, bone), bone_length(template, bone)
            rows.append({
                "file": path.stem, "bone": bone, "reference": ref.length, "left": ref.left,
                "right": ref.right, "method": ref.method, "expected_error": ref.expected_error,
                "why": ref.why, "template": tpl_len, "fitted": fit_len,
                "fitted_is_template": fitted is template,
                "fitted_minus_reference": fit_len - ref.length,
                "template_minus_reference": tpl_len - ref.length,
                "bar": LENGTH_BAR[bone],
                "within_bar": bool(abs(fit_len - ref.length) <= LENGTH_BAR[bone]),
            })  # fmt: skip
    return rows


def format_references(rows: list[dict]) -> str:
    """The fitted (or template) bones against the references from the labels, in cm."""

    def cm(x):
        return "-" if not np.isfinite(x) else f"{100 * x:.1f}"

    lines = [
        "Bone lengths against references from the labels alone (cm; reference = mean of "
        "left and right; bar: thigh, shank 2 cm, arms 3 cm)",
        "| file | bone | reference (L / R) | template | fitted | fitted - reference | within bar |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ref = f"{cm(r['reference'])} ({cm(r['left'])} / {cm(r['right'])})"
        if r["why"]:
            ref = f"none ({cm(r['left'])} / {cm(r['right'])}: {r['why']})"
        fitted = "(template)" if r["fitted_is_template"] else cm(r["fitted"])
        within = "-" if r["why"] else ("yes" if r["within_bar"] else "no")
        lines.append(f"| {r['file']} | {r['bone']} | {ref} | {cm(r['template'])} | {fitted} | "
                     f"{cm(r['fitted_minus_reference'])} | {within} |")  # fmt: skip
    methods = {}
    for r in rows:
        methods.setdefault(r["bone"], (r["method"], r["expected_error"]))
    lines.append("")
    for bone, (method, err) in methods.items():
        lines.append(f"- {bone}: {method}; expected error about {100 * err:.1f} cm")
    return "\n".join(lines)
