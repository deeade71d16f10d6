"""``bonebench bench landscape``: is the Eq. 4 loss lowest at the true skeleton?

The one property a skeleton benchmark must have (issue 19): on the recordings a study uses,
the loss is lowest at the true bone parameters B* and rises as B moves away. Around B*,
for N seeded random directions d (rms 1) at log-radii r, the skeleton B = B* exp(r d)
(clipped to the benchmark's search box, 0.5 to 2 times the template, paper VI-A) is
tracked on every recording of the profile; the loss of a skeleton is the mean over the
recordings, as a benchmark's full evaluation. Reported per body, and per recording so that
a recording that breaks the property is named:

* ``worse_share.<r>``: the share of skeletons at radius r that score worse than B*;
* ``best``: the lowest-scoring perturbed skeleton's loss and joint difference;
* ``spearman``: rank correlation of loss and joint difference (Table II's metric, cm)
  over all points, B* included;
* ``cut_kendall_min``: the lowest Kendall tau of loss against radius along 5 line cuts of
  11 points each from B* out to radius 0.4.

With ``oracle``, the same points are tracked with the true association as well
(:func:`tracker.tracking.track.track`, ``oracle=True``), reported under ``oracle``: the
floor of what the solve and the loss can tell, which the tracker's own decisions add to.

Figures, not assertions; a regression test checks the bar on the small profile.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context

import numpy as np
from scipy import stats as sps

__all__ = ["LandscapePoint", "landscape", "landscape_points"]

RADII = (0.02, 0.05, 0.1, 0.2)
N_CUTS = 5
CUT_POINTS = 11
CUT_RADIUS = 0.4
BOX = (0.5, 2.0)  # the search box, times the template's values (benchmarks.skeleton)


@dataclass(frozen=True)
class LandscapePoint:
    """One skeleton of the landscape: where it lies (``kind`` "truth", "ball" or "cut",
    its radius and the index of its direction or cut) and its parameter vector B."""

    kind: str
    radius: float
    index: int
    parameters: np.ndarray


def landscape_points(truth_b, template_b, n_dirs: int = 20, seed: int = 0) -> list:
    """B* itself, ``n_dirs`` directions at each of :data:`RADII`, and :data:`N_CUTS` cuts of
    :data:`CUT_POINTS` points from B* out to :data:`CUT_RADIUS` (the cut's first point is
    B* itself and is not repeated), all clipped to the search box around ``template_b``."""
    truth_b = np.asarray(truth_b, dtype=np.float64)
    lo, hi = BOX[0] * np.asarray(template_b), BOX[1] * np.asarray(template_b)
    rng = np.random.default_rng(seed)

    def direction():
        d = rng.standard_normal(truth_b.size)
        return d / math.sqrt(np.mean(d * d))

    def at(r, d):
        return np.clip(truth_b * np.exp(r * d), lo, hi)

    points = [LandscapePoint("truth", 0.0, 0, truth_b.copy())]
    for r in RADII:
        points += [LandscapePoint("ball", r, i, at(r, direction())) for i in range(n_dirs)]
    for c in range(N_CUTS):
        d = direction()
        for r in np.linspace(0.0, CUT_RADIUS, CUT_POINTS)[1:]:
            points.append(LandscapePoint("cut", float(r), c, at(r, d)))
    return points


def _track_one(job) -> list:
    """The means of Eq. 4's terms (f-hat, CY, UO, COV) of one skeleton on one recording
    (run in a worker process)."""
    from tracker.tracking.track import TERMS, track

    body, profile, seed, b, recording, oracle = job
    bench = _benchmark(body, profile, seed)
    rec = bench.recordings[recording]
    result = track(rec, bench.template.skeleton(b), objective="eq4", oracle=oracle)
    return [result.components[k] for k in TERMS]


_CACHE: dict = {}


def _benchmark(body, profile, seed):
    """One benchmark per worker process and (body, profile, seed): recordings are
    simulated once."""
    from benchmarks.skeleton import SkeletonBenchmark

    key = (body, profile, seed)
    if key not in _CACHE:
        _CACHE[key] = SkeletonBenchmark(body, profile=profile, seed=seed)
    return _CACHE[key]


def _kendall(x, y) -> float:
    tau = sps.kendalltau(x, y).statistic
    return float(tau) if np.isfinite(tau) else 0.0


def _summary(points, losses, joint_cm) -> dict:
    """The landscape's figures from per-point losses (one per point, B* first)."""
    truth = losses[0]
    out = {"truth_loss": round(float(truth), 6), "worse_share": {}}
    for r in RADII:
        sel = [i for i, p in enumerate(points) if p.kind == "ball" and p.radius == r]
        out["worse_share"][str(r)] = round(float(np.mean(losses[sel] > truth)), 3)
    perturbed = np.arange(1, len(points))
    best = perturbed[np.argmin(losses[perturbed])]
    out["best"] = {
        "loss": round(float(losses[best]), 6),
        "joint_cm": round(float(joint_cm[best]), 2),
        "radius": points[best].radius,
        "kind": points[best].kind,
    }
    out["spearman"] = round(float(sps.spearmanr(losses, joint_cm).statistic), 3)
    taus = []
    for c in range(N_CUTS):
        sel = [0] + [i for i, p in enumerate(points) if p.kind == "cut" and p.index == c]
        taus.append(_kendall([points[i].radius for i in sel], losses[sel]))
    out["cut_kendall"] = [round(t, 3) for t in taus]
    out["cut_kendall_min"] = round(min(taus), 3)
    return out


def landscape(
    bodies=("sheep", "female", "male"),
    profile: str = "study",
    n_dirs: int = 20,
    seed: int = 0,
    workers: int | None = None,
    progress: bool = False,
    oracle: bool = False,
) -> dict:
    """The landscape around each body's true skeleton (see the module docstring), tracked
    on every core. ``seed`` is the simulation seed of the recordings and of the directions;
    ``oracle`` adds the landscape under the true association."""
    from tracker.body.compare import joint_difference

    out = {
        "benchmark": "landscape",
        "profile": profile,
        "dirs": n_dirs,
        "seed": seed,
        "radii": list(RADII),
        "oracle": bool(oracle),
    }
    spawn = get_context("spawn")
    with ProcessPoolExecutor(workers or os.cpu_count(), mp_context=spawn) as ex:
        for body in bodies:
            bench = _benchmark(body, profile, seed)
            truth = bench.recordings[0].truth.skeleton()
            tpl = bench.template
            points = landscape_points(truth.parameters(), tpl.default_parameters(), n_dirs, seed)
            joint = np.array(
                [joint_difference(tpl.skeleton(p.parameters), truth)["mean"] for p in points]
            )
            names = [r.name for r in bench.recordings]
            row = _landscape_of(ex, body, profile, seed, points, names, joint, False)
            if oracle:
                row["oracle"] = _landscape_of(ex, body, profile, seed, points, names, joint, True)
            out[body] = row
            if progress:
                print(f"{body}: {format_row(row)}", flush=True)
                if oracle:
                    print(f"{body} (oracle): {format_row(row['oracle'])}", flush=True)
    return out


def _landscape_of(ex, body, profile, seed, points, names, joint, oracle) -> dict:
    """Every point tracked on every recording (in the pool ``ex``): the figures over the
    mean loss, and per recording; under ``points``, each point's place, joint difference
    and term means per recording, so that the figures can be recomputed for another alpha
    (:func:`summarize`)."""
    n_rec = len(names)
    jobs = [(body, profile, seed, p.parameters, j, oracle) for p in points for j in range(n_rec)]
    terms = np.array(list(ex.map(_track_one, jobs, chunksize=4))).reshape(len(points), n_rec, -1)
    row = summarize(points, names, joint, terms)
    row["points"] = [
        {"kind": p.kind, "radius": p.radius, "index": p.index, "joint_cm": round(float(j), 3),
         "terms": np.round(t, 7).tolist()}
        for p, j, t in zip(points, joint, terms, strict=True)
    ]  # fmt: skip
    return row


def summarize(points, names, joint, terms, alpha=None) -> dict:
    """The landscape's figures from term means ``terms`` (points, recordings, 4) under the
    weights ``alpha`` of Eq. 4 (default :data:`tracker.tracking.track.ALPHA`): over the
    mean loss of the recordings, and per recording."""
    from tracker.tracking.track import ALPHA

    per_rec = np.asarray(terms) @ np.asarray(alpha or ALPHA)
    row = _summary(points, per_rec.mean(axis=1), joint)
    row["recordings"] = {n: _summary(points, per_rec[:, j], joint) for j, n in enumerate(names)}
    return row


def format_row(row: dict) -> str:
    ws = " / ".join(f"{v:.2f}" for v in row["worse_share"].values())
    return (
        f"truth {row['truth_loss']:.4f}; worse share {ws}; best {row['best']['loss']:.4f} "
        f"at {row['best']['joint_cm']:.1f} cm; Spearman {row['spearman']:.2f}; "
        f"cut tau min {row['cut_kendall_min']:.2f}"
    )
