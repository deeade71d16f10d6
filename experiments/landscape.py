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


def _track_one(job) -> float:
    """The Eq. 4 loss of one skeleton on one recording (run in a worker process)."""
    from tracker.tracking.track import track

    body, profile, seed, b, recording = job
    bench = _benchmark(body, profile, seed)
    rec = bench.recordings[recording]
    return float(track(rec, bench.template.skeleton(b), objective="eq4").loss)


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
) -> dict:
    """The landscape around each body's true skeleton (see the module docstring), tracked
    on every core. ``seed`` is the simulation seed of the recordings and of the directions."""
    from tracker.body.compare import joint_difference

    out = {
        "benchmark": "landscape",
        "profile": profile,
        "dirs": n_dirs,
        "seed": seed,
        "radii": list(RADII),
    }
    spawn = get_context("spawn")
    with ProcessPoolExecutor(workers or os.cpu_count(), mp_context=spawn) as ex:
        for body in bodies:
            bench = _benchmark(body, profile, seed)
            truth = bench.recordings[0].truth.skeleton()
            tpl = bench.template
            points = landscape_points(truth.parameters(), tpl.default_parameters(), n_dirs, seed)
            n_rec = len(bench.recordings)
            jobs = [(body, profile, seed, p.parameters, j) for p in points for j in range(n_rec)]
            done = list(ex.map(_track_one, jobs, chunksize=4))
            per_rec = np.array(done).reshape(len(points), n_rec)
            joint = np.array(
                [joint_difference(tpl.skeleton(p.parameters), truth)["mean"] for p in points]
            )
            row = _summary(points, per_rec.mean(axis=1), joint)
            row["recordings"] = {
                bench.recordings[j].name: _summary(points, per_rec[:, j], joint)
                for j in range(n_rec)
            }
            out[body] = row
            if progress:
                print(f"{body}: {format_row(row)}", flush=True)
    return out


def format_row(row: dict) -> str:
    ws = " / ".join(f"{v:.2f}" for v in row["worse_share"].values())
    return (
        f"truth {row['truth_loss']:.4f}; worse share {ws}; best {row['best']['loss']:.4f} "
        f"at {row['best']['joint_cm']:.1f} cm; Spearman {row['spearman']:.2f}; "
        f"cut tau min {row['cut_kendall_min']:.2f}"
    )
