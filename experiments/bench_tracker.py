"""Benchmarks of the tracker stage (``bonebench bench ...``, ``make bench``): its speed, and
figures too slow for the tests (is the loss informative; labeling over many recordings).

Figures, not assertions: machines here are shared and noisy, so README reports what these
print and tests never time anything. Each speed benchmark warms up (numba compiles on
first call) and reports the median of several repeats on one core.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

__all__ = ["run_benchmark"]


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up: compilation and caches
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def bench_kinematics() -> dict:
    """Forward kinematics of the sheep (20 segments, 18 bodies): one call per frame, as in
    the tracker's inner loop, and a batch of frames, as in the simulator."""
    from scipy.spatial.transform import Rotation

    from tracker.body.kinematics import forward_kinematics
    from tracker.body.template import load_template
    from tracker.kernels.kinematics import forward_kinematics as fk_kernel

    sk = load_template("sheep").skeleton()
    tpl = sk.template
    n = 6000
    q = Rotation.random(n * tpl.n_bodies, random_state=0).as_quat(scalar_first=True)
    q = q.reshape(n, tpl.n_bodies, 4)
    root = np.zeros((n, 3))
    bones = tpl.directions * sk.lengths[:, None]
    rot = np.empty((tpl.n_bodies, 3, 3))
    start = np.empty((tpl.n_segments, 3))
    end = np.empty_like(start)
    parent, body = tpl.parent_index, tpl.body_of_segment

    def per_frame():
        for t in range(n):
            fk_kernel(root[t], q[t], parent, body, bones, rot, start, end)

    single = _median_time(per_frame, 5)
    batch = _median_time(lambda: forward_kinematics(sk, root, q), 5)
    return {
        "benchmark": "kinematics",
        "body": "sheep",
        "frames": n,
        "per_frame_calls_frames_per_s": round(n / single),
        "per_frame_call_us": round(1e6 * single / n, 2),
        "batch_frames_per_s": round(n / batch),
        **_machine(),
    }


def bench_simulate() -> dict:
    """Seconds to simulate one default-profile recording (about 20 s at 100 Hz) per body."""
    from tracker.synthetic.simulate import simulate_recording

    out = {"benchmark": "simulate", "profile": "default"}
    for ds in ("sheep", "male"):
        seconds = _median_time(lambda ds=ds: simulate_recording(ds, 0, "default", 0), 3)
        out[f"{ds}_seconds_per_recording"] = round(seconds, 3)
    return {**out, **_machine()}


def _machine() -> dict:
    return {
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
    }


def _box_skeletons(template, n: int, seed: int = 0) -> list:
    """``n`` skeletons drawn uniformly from the benchmark's search box (0.5 to 2 times the
    template's value of every parameter, paper VI-A): what an optimizer's early trials
    look like, and most of what a study tracks."""
    rng = np.random.default_rng(seed)
    b0 = template.default_parameters()
    return [template.skeleton(b0 * rng.uniform(0.5, 2.0, b0.size)) for _ in range(n)]


def _incumbents(results, dataset: str, template) -> list:
    """The final incumbents of every finished run of ``dataset`` in a study's results."""
    import json
    from pathlib import Path

    out = []
    for path in sorted(Path(results).glob("*/*/*/result.json")):
        run = json.loads((path.parent / "run.json").read_text())
        inc = json.loads(path.read_text()).get("incumbent")
        if run["spec"]["dataset"] != dataset or not inc:
            continue
        out.append(template.skeleton([inc[n] for n in template.parameter_names]))
    return out


def _fps(recordings, skeletons, baseline=None) -> dict:
    """Frames per CPU-second over tracking skeleton i on recording i mod n, each from the
    recording's manual start (what a benchmark evaluation does), the restarts, and where
    the time went (:func:`_time_shares`). With ``baseline`` (another revision's ``track``,
    :mod:`experiments.baseline`) each track is run by both, one right after the other,
    alternating which goes first, and ``baseline_fps`` and ``speedup`` (the ratio of
    their CPU times) come out too."""
    from tracker.tracking.track import track

    results, base_cpu = [], 0.0
    for i, sk in enumerate(skeletons):
        rec = recordings[i % len(recordings)]
        if baseline is not None and i % 2 == 1:
            base_cpu += baseline(rec, sk).cpu_time
        results.append(track(rec, sk))
        if baseline is not None and i % 2 == 0:
            base_cpu += baseline(rec, sk).cpu_time
    frames = sum(r.frames_tracked for r in results)
    cpu = sum(r.cpu_time for r in results)
    out = {
        "fps": round(frames / cpu),
        "frames": frames,
        "restarts": sum(r.reinitializations for r in results),
        "time_shares": _time_shares(results),
        # frames the facing window's losing starts tracked, per frame of the tracks
        "lookahead_share": round(sum(r.timing["lookahead_frames"] for r in results) / frames, 3),
    }
    if baseline is not None:
        out["baseline_fps"] = round(frames / base_cpu)
        out["speedup"] = round(base_cpu / cpu, 3)
    return out


def _time_shares(results) -> dict:
    """Where tracking spent its CPU time, as shares of the whole: the start fits (at the
    start and at every restart), each phase of the compiled frame loop (its CPU time split
    by the cycle counter's ticks per phase, tracker.kernels.clock), and Python around them
    (building the skeleton's arrays, the buffers, the result)."""
    cpu = sum(r.cpu_time for r in results)
    fits = sum(r.timing["start_fits_s"] for r in results)
    loop = sum(r.timing["frame_loop_s"] for r in results)
    ticks = {}
    for r in results:
        for phase, n in r.timing["phase_ticks"].items():
            ticks[phase] = ticks.get(phase, 0) + n
    total_ticks = sum(ticks.values())
    shares = {"start_fits": fits / cpu}
    for phase, n in ticks.items():
        shares[phase] = loop / cpu * n / total_ticks if total_ticks else float("nan")
    shares["python_other"] = max(0.0, 1.0 - (fits + loop) / cpu)
    return {k: round(v, 3) for k, v in shares.items()}


def bench_tracker(
    bodies=("sheep", "female", "male"),
    profile: str = "study",
    n_box: int = 50,
    study: str | None = None,
    baseline: str | None = None,
) -> dict:
    """Frames per second of :func:`tracker.tracking.track.track` on one core, after warm-up,
    for what a study pays: per body, the profile's recordings tracked from their manual
    start with (a) the true skeleton (``<body>.truth_fps``), (b) ``n_box`` seeded skeletons
    drawn uniformly from the search box (``<body>.box_fps``) and (c) the incumbents of a
    finished study's results folder if one is given (``<body>.incumbent_fps``). Also the
    shares of CPU time (start fits, each phase of the frame loop, Python) for the truth
    and the box skeletons (``<body>.truth_time_shares``, ``box_time_shares``), the ground
    truth's frames/s on the first default-profile recording from frame 0
    (``<body>.truth_fps_default_from_0``: long tracking without the start fit's fixed
    cost) and the process's peak memory. ``baseline`` (a git revision): its tracker tracks
    the same skeletons in turn with today's (:mod:`experiments.baseline`), giving
    ``<body>.baseline_truth_fps``, ``baseline_box_fps`` and the speed-ups, ratios of CPU
    time that do not drift with the machine's speed."""
    import resource

    from threadpoolctl import threadpool_limits

    out = {"benchmark": "tracker", "profile": profile, "box_skeletons": n_box,
           "paper_frames_per_s": "24 to 40"}  # fmt: skip
    base = None
    if baseline is not None:
        from experiments.baseline import BaselineProcess

        base = BaselineProcess(baseline)
        out["baseline"] = base.commit
    try:
        with threadpool_limits(1):
            _bench_bodies(out, bodies, profile, n_box, study, base)
    finally:
        if base is not None:
            base.close()
    out["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    return {**out, **_machine()}


def _bench_bodies(out, bodies, profile, n_box, study, base) -> None:
    """:func:`bench_tracker`'s rows, one per body, into ``out``."""
    import tracemalloc

    from tracker.synthetic.simulate import PROFILES, simulate_recording
    from tracker.tracking.track import track

    for ds in bodies:
        recs = [
            simulate_recording(ds, i, profile, 0) for i in range(PROFILES[profile].recordings[ds])
        ]
        truth = recs[0].truth.skeleton()
        boxed = _box_skeletons(truth.template, n_box)
        # warm-up: compilation, also of what only a bad skeleton reaches (restarts)
        for warm in (truth, boxed[0]):
            track(recs[0], warm)
            if base is not None:
                base(recs[0], warm)
        at_truth = _fps(recs, [truth] * (2 * len(recs)), base)
        box = _fps(recs, boxed, base)
        row = {
            "truth_fps": at_truth["fps"],
            "box_fps": box["fps"],
            "box_restarts_per_track": round(box["restarts"] / n_box, 2),
            "truth_lookahead_share": at_truth["lookahead_share"],
            "box_lookahead_share": box["lookahead_share"],
            "truth_time_shares": at_truth["time_shares"],
            "box_time_shares": box["time_shares"],
        }
        if base is not None:
            row["baseline_truth_fps"] = at_truth["baseline_fps"]
            row["baseline_box_fps"] = box["baseline_fps"]
            row["truth_speedup"] = at_truth["speedup"]
            row["box_speedup"] = box["speedup"]
        if study is not None:
            inc = _incumbents(study, ds, truth.template)
            if inc:
                row["incumbent_fps"] = _fps(recs, inc)["fps"]
                row["incumbents"] = len(inc)
        long = simulate_recording(ds, 0, "default", 0)
        track(long, truth, start_frame=0)
        cpu = np.median(
            [track(long, long.truth.skeleton(), start_frame=0).cpu_time for _ in range(3)]
        )
        row["truth_fps_default_from_0"] = round(long.n_frames / cpu)
        tracemalloc.start()
        track(long, long.truth.skeleton(), start_frame=0)
        row["track_peak_alloc_mb"] = round(tracemalloc.get_traced_memory()[1] / 2**20, 1)
        tracemalloc.stop()
        out[ds] = row


def bench_loss(n_random: int = 500) -> dict:
    """Is the Eq. 4 loss informative? For each body, the ground truth's loss against
    ``n_random`` skeletons drawn uniformly from the paper's 0.5 to 2 times box around the
    template (small-profile recording 0, seed 0). Also the gap, per term, between the
    median random skeleton and the truth: alpha weights each term by the inverse of that
    gap (geometric mean over the bodies), so each term separates good from bad skeletons
    equally."""
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.track import TERMS, track

    out = {"benchmark": "loss", "random_skeletons": n_random, "profile": "small"}
    gaps = []
    for ds in ("sheep", "female", "male"):
        rec = simulate_recording(ds, 0, "small", 0)
        tpl = rec.truth.skeleton().template
        truth = track(rec, rec.truth.skeleton())
        rng = np.random.default_rng(0)
        b0 = tpl.default_parameters()
        results = [
            track(rec, tpl.skeleton(b0 * rng.uniform(0.5, 2.0, b0.size))) for _ in range(n_random)
        ]
        losses = np.array([r.loss for r in results])
        terms = np.array([[r.components[k] for k in TERMS] for r in results])
        gaps.append(np.median(terms, axis=0) - [truth.components[k] for k in TERMS])
        out[f"{ds}_truth_loss"] = round(truth.loss, 5)
        out[f"{ds}_random_better_than_truth"] = int(np.sum(losses < truth.loss))
        out[f"{ds}_best_random_loss"] = round(float(losses.min()), 5)
        out[f"{ds}_median_random_loss"] = round(float(np.median(losses)), 5)
    geo = np.exp(np.mean(np.log(np.maximum(np.array(gaps), 1e-12)), axis=0))
    out["alpha_from_gaps"] = [round(float(geo[0] / g), 4) for g in geo]
    return {**out, **_machine()}


def _labeling_row(job: tuple) -> dict:
    from tracker.body.markerset import load_markerset
    from tracker.io.export import marker_segments
    from tracker.synthetic.simulate import simulate_recording
    from tracker.tracking.evaluate import labeled_share
    from tracker.tracking.track import track

    ds, index, seed, markerset, told, rate = job
    rec = simulate_recording(ds, index, "default", seed, markerset=markerset, rate=rate)
    skeleton = rec.truth.skeleton()
    mset = load_markerset(markerset, skeleton.template) if told and markerset else None
    res = track(rec, skeleton, markerset=mset)
    # the labeled output's names: is a marker named for the segment it is on?
    segment = marker_segments(rec, res, skeleton)
    first = rec.offsets[res.start_frame]
    ids, labels = res.identities[first:], rec.truth.labels[first:]
    on_marker = (ids >= 0) & (labels >= 0)
    named = np.array([segment[int(i)] for i in ids[on_marker]], dtype=np.int64)
    # the tracker's own attachment: was the labeling marker on the observation's true bone?
    true_segment = rec.truth.marker_segment[labels[on_marker]]
    attached = res.segments[first:][on_marker]
    return {
        "accuracy": res.truth["labeling_accuracy"],
        "root_within_5cm": res.truth["root_within_5cm"],
        "restarts": res.reinitializations,
        "named_right": float(np.mean(named == true_segment)),
        "attached_right": float(np.mean(attached == true_segment)),
        "labeled": labeled_share(labels, ids),
        "ghosts_labeled": float(np.mean(ids[labels < 0] >= 0)) if np.any(labels < 0) else 0.0,
    }


def bench_labeling(
    seeds=(0, 1, 2),
    accuracy_bar: float = 0.98,
    root_bar: float = 0.99,
    markerset: str | None = None,
    told: bool = True,
    body=None,
    rate: float | None = None,
) -> dict:
    """How well the ground-truth skeleton tracks the default recordings (manual start,
    default artifacts) of several simulation seeds, against issue 3's bars (labeling
    accuracy, root within 5 cm), not only seed 0's twelve that the tests check: tracker
    changes move single misses from one recording to another, so judge them on many.
    Also the share of labeled marker observations the labeled output names for their true
    segment (``named_right``) and whose labeling marker the tracker had attached to that
    segment in that frame (``attached_right``: a marker on the wrong bone, kept from a
    start or moved there, biases the pose and the loss), the share of marker observations
    labeled (``labeled``) and of the simulator's ghost observations labeled
    (``ghosts_labeled``).
    ``markerset`` simulates the recordings with that set of markers (``dense``,
    ``lowerbody``, a file) and tracks them told the set (``told``) or not; ``rate``
    simulates them at that frame rate (Hz; default 100). ``body``: the
    bodies (default all three; a human set fits the humans only). Runs on every core; the
    figures do not depend on it."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    bodies = tuple(body) if body else ("sheep", "female", "male")
    if markerset and not body:
        bodies = ("female", "male")  # the built-in sets are the human templates'
    jobs = [(ds, i, s, markerset, told, rate) for ds in bodies for s in seeds for i in range(4)]
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(os.cpu_count(), mp_context=spawn) as ex:
        rows = dict(zip(jobs, ex.map(_labeling_row, jobs), strict=True))
    out = {
        "benchmark": "labeling",
        "profile": "default",
        "seeds": list(seeds),
        "bars": {"accuracy": accuracy_bar, "root_within_5cm": root_bar},
        "markerset": markerset or "standard",
        "told_the_markerset": bool(told and markerset),
        "rate_hz": rate or 100.0,
    }
    for ds in bodies:
        mine = {(s, i): r for (d, i, s, *_), r in sorted(rows.items()) if d == ds}
        acc = np.array([r["accuracy"] for r in mine.values()])
        out[f"{ds}_accuracy_mean"] = round(float(acc.mean()), 4)
        out[f"{ds}_accuracy_min"] = round(float(acc.min()), 4)
        out[f"{ds}_root_within_5cm_min"] = round(
            min(r["root_within_5cm"] for r in mine.values()), 4
        )
        out[f"{ds}_restarts"] = sum(r["restarts"] for r in mine.values())
        named = np.array([r["named_right"] for r in mine.values()])
        out[f"{ds}_named_right_mean"] = round(float(named.mean()), 4)
        out[f"{ds}_named_right_min"] = round(float(named.min()), 4)
        attached = np.array([r["attached_right"] for r in mine.values()])
        out[f"{ds}_attached_right_mean"] = round(float(attached.mean()), 4)
        out[f"{ds}_attached_right_min"] = round(float(attached.min()), 4)
        labeled = np.array([r["labeled"] for r in mine.values()])
        out[f"{ds}_labeled_mean"] = round(float(labeled.mean()), 4)
        out[f"{ds}_labeled_min"] = round(float(labeled.min()), 4)
        ghosts = np.array([r["ghosts_labeled"] for r in mine.values()])
        out[f"{ds}_ghosts_labeled_mean"] = round(float(ghosts.mean()), 4)
        out[f"{ds}_ghosts_labeled_max"] = round(float(ghosts.max()), 4)
        out[f"{ds}_misses"] = [
            f"seed {s} recording {i}: accuracy {r['accuracy']:.4f}, root {r['root_within_5cm']:.4f}"
            for (s, i), r in sorted(mine.items())
            if r["accuracy"] < accuracy_bar or r["root_within_5cm"] < root_bar
        ]
    out["recordings"] = len(jobs)
    out["recordings_missing_a_bar"] = sum(len(out[f"{ds}_misses"]) for ds in bodies)
    return {**out, **_machine()}


BENCHMARKS = {
    "labeling": bench_labeling,
    "loss": bench_loss,
    "kinematics": bench_kinematics,
    "simulate": bench_simulate,
    "tracker": bench_tracker,
}


def run_benchmark(name: str, **options) -> dict:
    """Run benchmark ``name``; ``options`` go to it (None values are left at defaults)."""
    if name not in BENCHMARKS:
        raise ValueError(f"unknown benchmark {name!r}; known: {', '.join(BENCHMARKS)}")
    return BENCHMARKS[name](**{k: v for k, v in options.items() if v is not None})
