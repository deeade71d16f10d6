"""``bonebench bench fidelity``: does a cheaper evaluation rank skeletons as the full one does?

The skeleton benchmark's fidelities (:meth:`benchmarks.SkeletonBenchmark._fidelity_space`)
are a prefix of each recording's scored range (``frames``) and the first few recordings
(``instances``). For seeded skeletons drawn uniformly from the search box, each recording
is tracked once in full; the tracker works frame by frame, so a prefix's loss is the mean
of the full track's per-frame terms over that prefix, exactly what tracking the prefix
gives (a test checks it). Reported per body and fidelity: the Spearman correlation of the
low-fidelity loss with the full one over all skeletons, and the share of the cost.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

__all__ = ["FRAME_SHARES", "fidelity_ranking"]

FRAME_SHARES = (0.1, 0.25, 0.5)


def _losses(job) -> list[list[float]]:
    """Per recording: the Eq. 4 loss of the scored range's prefixes (FRAME_SHARES, then 1)."""
    from tracker.tracking.track import ALPHA, TERMS, track

    body, profile, seed, b = job
    bench = _bench(body, profile, seed)
    skeleton = bench.template.skeleton(b)
    out = []
    for rec in bench.recordings:
        r = track(rec, skeleton)
        n = len(r.terms[TERMS[0]])
        row = []
        for share in (*FRAME_SHARES, 1.0):
            m = max(1, int(np.ceil(share * n)))
            terms = zip(ALPHA, TERMS, strict=True)
            row.append(float(sum(a * np.mean(r.terms[k][:m]) for a, k in terms)))
        out.append(row)
    return out


_BENCH: dict = {}


def _bench(body, profile, seed):
    from benchmarks import SkeletonBenchmark

    key = (body, profile, seed)
    if key not in _BENCH:
        _BENCH[key] = SkeletonBenchmark(body, profile=profile, seed=seed)
    return _BENCH[key]


def fidelity_ranking(
    bodies=("sheep", "female", "male"),
    profile: str = "study",
    n_skeletons: int = 200,
    seed: int = 0,
    radius: float | None = None,
) -> dict:
    """The table of the module docstring as a dict: ``<body>.frames_<share>.spearman``,
    ``<body>.instances_<k>.spearman`` and each one's ``cost_share``. With ``radius``, the
    skeletons lie around the truth instead, B_true * exp(radius * d) for random directions
    d of rms 1 (clipped to the box): where an optimizer ends, the ranking matters most."""
    from scipy.stats import spearmanr

    from benchmarks import SkeletonBenchmark

    out = {"benchmark": "fidelity", "profile": profile, "skeletons": n_skeletons, "seed": seed,
           "radius": radius}  # fmt: skip
    jobs = []
    for body in bodies:
        bench = SkeletonBenchmark(body, profile=profile, seed=seed)
        if radius is None:
            space = bench.configuration_space(seed=seed)
            skeletons = [[c[n] for n in bench.template.parameter_names]
                         for c in space.sample_configuration(n_skeletons)]  # fmt: skip
        else:
            tpl = bench.template
            truth = tpl.parameters_of(bench.recordings[0].truth.skeleton())
            lo, hi = 0.5 * tpl.default_parameters(), 2.0 * tpl.default_parameters()
            rng = np.random.default_rng(seed)
            d = rng.normal(size=(n_skeletons, tpl.n_parameters))
            d /= np.sqrt(np.mean(d**2, axis=1, keepdims=True))
            skeletons = list(np.clip(truth * np.exp(radius * d), lo, hi))
        jobs.extend((body, profile, seed, list(b)) for b in skeletons)
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(os.cpu_count(), mp_context=spawn) as ex:
        results = list(ex.map(_losses, jobs, chunksize=8))
    for body in bodies:
        mine = np.array([r for j, r in zip(jobs, results, strict=True) if j[0] == body])
        # (skeletons, recordings, prefix levels): the full loss is the mean over recordings
        full = mine[:, :, -1].mean(axis=1)
        n_rec = mine.shape[1]
        for i, share in enumerate(FRAME_SHARES):
            low = mine[:, :, i].mean(axis=1)
            out[f"{body}.frames_{share}.spearman"] = round(float(spearmanr(low, full)[0]), 3)
            out[f"{body}.frames_{share}.cost_share"] = share
        for k in range(1, n_rec):
            low = mine[:, :k, -1].mean(axis=1)
            out[f"{body}.instances_{k}.spearman"] = round(float(spearmanr(low, full)[0]), 3)
            out[f"{body}.instances_{k}.cost_share"] = round(k / n_rec, 3)
    return out
