"""Synthetic motion-capture recordings with a known ground truth (``bonebench simulate``).

One recording = a subject skeleton (the template scaled per parameter group by a fixed
individual factor), procedural motion (:mod:`tracker.synthetic.motion`), skin markers with
soft-tissue artifact and drift (:mod:`tracker.synthetic.markers`), camera occlusion and dropouts
(:mod:`tracker.synthetic.occlusion`), ghosts and measurement noise; each frame is then shuffled so
order carries no identity. Everything is drawn from one seed: the same seed gives the same
file, bit for bit.
"""

from __future__ import annotations

import dataclasses
import json
import zlib
from pathlib import Path

import numpy as np

from tracker.body.template import Skeleton, load_template
from tracker.io.recording import GroundTruth, Recording, save_recording
from tracker.synthetic.datasets import (
    ARTIFACTS,
    DATASETS,
    PROFILES,
    TINY_DURATION,
    Artifacts,
    Dataset,
)
from tracker.synthetic.markers import marker_trajectories, place_markers
from tracker.synthetic.motion import simulate_motion
from tracker.synthetic.occlusion import camera_rig, dropout_mask, visibility

SIMULATOR_VERSION = 4  # 4: the sheep's trunk bends into a turn smoothly
MANUAL_VISIBLE_SHARE = 0.9  # the "manual" start: first frame with 0.5 s this well visible

__all__ = [
    "DATASETS",
    "PROFILES",
    "SIMULATOR_VERSION",
    "simulate_dataset",
    "simulate_recording",
    "subject_skeleton",
]


def _rng(seed: int, *keys) -> np.random.Generator:
    words = [seed] + [zlib.crc32(str(k).encode()) for k in keys]
    return np.random.default_rng(np.random.SeedSequence(words))


def subject_skeleton(dataset: Dataset, seed: int = 0) -> Skeleton:
    """The dataset's true skeleton: the template with each group's length and width scaled
    by an individual factor (log-normal, ``subject_variation``, within +-15%)."""
    tpl = load_template(dataset.template)
    rng = _rng(seed, dataset.name, "subject")
    factors = np.exp(rng.normal(0.0, dataset.subject_variation, tpl.n_parameters))
    return tpl.skeleton(tpl.default_parameters() * np.clip(factors, 0.85, 1.15))


def _ghosts(rng, n_t, true_pos, volume, mean_per_frame):
    """Spurious points: reflections near markers, static reflections, single-frame specks."""
    frames, points = [], []
    if mean_per_frame <= 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    lx, ly = volume
    spots = np.column_stack([rng.uniform(0, lx, 2), rng.uniform(0, ly, 2), rng.uniform(0, 2.4, 2)])
    kinds = (("reflection", 0.5, 15.0), ("static", 0.3, 40.0), ("speck", 0.2, 1.0))
    for kind, share, mean_len in kinds:
        n_tracks = rng.poisson(share * mean_per_frame * n_t / mean_len)
        for _ in range(n_tracks):
            t0 = int(rng.integers(n_t))
            t = np.arange(t0, min(n_t, t0 + rng.geometric(1.0 / mean_len)))
            if kind == "reflection":
                m = int(rng.integers(true_pos.shape[1]))
                off = rng.normal(size=3)
                off *= rng.uniform(0.02, 0.06) / np.linalg.norm(off)
                p = true_pos[t, m] + off
            elif kind == "static":
                p = np.repeat(spots[int(rng.integers(len(spots)))][None], len(t), axis=0)
            else:
                p = np.array([[rng.uniform(0, lx), rng.uniform(0, ly), rng.uniform(0, 2.0)]])
            frames.append(t)
            points.append(p + rng.normal(0.0, 0.0005, p.shape))
    if not frames:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    return np.concatenate(frames), np.concatenate(points)


def _manual_start(visible: np.ndarray, rate: float) -> int:
    """The frame a person would pick: the first one followed by 0.5 s of good visibility."""
    share = visible.mean(axis=1)
    window = max(1, int(0.5 * rate))
    if len(share) <= window:
        return 0
    rolling = np.lib.stride_tricks.sliding_window_view(share, window).min(axis=1)
    good = np.flatnonzero(rolling >= MANUAL_VISIBLE_SHARE)
    return int(good[0]) if len(good) else int(np.argmax(rolling))


def simulate_recording(
    dataset: str | Dataset,
    index: int = 0,
    profile: str = "default",
    seed: int = 0,
    artifacts: Artifacts = ARTIFACTS,
    duration: float | None = None,
    markerset=None,
    rate: float | None = None,
) -> Recording:
    """Recording ``index`` of ``dataset`` at ``profile`` size, deterministic for ``seed``.

    ``markerset`` (a built-in name such as ``dense`` or ``lowerbody``, a file, or a
    :class:`~tracker.body.markerset.MarkerSet`) puts that set's markers on the subject
    instead of the template's counts; the motion is the same for every set. ``rate``
    (Hz) replaces the dataset's frame rate (100 Hz)."""
    ds = DATASETS[dataset] if isinstance(dataset, str) else dataset
    if rate is not None and rate != ds.rate:
        if not 10.0 <= rate <= 1000.0:
            raise ValueError(f"rate {rate!r} Hz: expected 10 to 1000")
        ds = dataclasses.replace(ds, rate=float(rate))
    mset = _markerset(markerset, ds)
    prof = PROFILES[profile]
    rng = _rng(seed, ds.name, profile, index)
    if duration is None:
        base = TINY_DURATION if ds.motion == "tiny" else prof.duration
        duration = base * rng.uniform(1.0, 1.1)
    n_t = int(round(duration * ds.rate))
    skeleton = subject_skeleton(ds, seed)
    corner = rng.uniform(*prof.corner) if ds.motion == "quadruped" else 0.0
    motion = simulate_motion(skeleton, ds.motion, n_t, ds.rate, ds.volume, rng, corner)
    layout = place_markers(skeleton.template, rng, mset)
    true_pos, normal, bones = marker_trajectories(skeleton, motion, layout, artifacts, ds.rate, rng)

    n_m = len(layout.names)
    if artifacts.occlusion:
        aim = 1.0 if ds.motion != "quadruped" else 0.5
        seen = visibility(
            camera_rig(ds.volume, aim_z=aim),
            true_pos,
            normal,
            layout.segment,
            bones,
            skeleton.widths,
        )
    else:
        seen = np.ones((n_t, n_m), dtype=bool)
    observed = seen & ~dropout_mask(rng, n_t, n_m, artifacts.dropouts)

    t_idx, m_idx = np.nonzero(observed)
    g_t, g_pos = _ghosts(rng, n_t, true_pos, ds.volume, artifacts.ghosts)
    frame = np.concatenate([t_idx, g_t])
    label = np.concatenate([m_idx, np.full(len(g_t), -1)])
    pts = np.concatenate([true_pos[t_idx, m_idx], g_pos])
    pts = pts + rng.normal(0.0, artifacts.noise, pts.shape) if artifacts.noise > 0 else pts
    order = np.lexsort((rng.random(len(frame)), frame))  # by frame, shuffled within it
    offsets = np.searchsorted(frame[order], np.arange(n_t + 1)).astype(np.int64)

    name = f"{ds.name}_{index:02d}"
    truth = GroundTruth(
        labels=label[order].astype(np.int64),
        marker_names=layout.names,
        template=ds.template,
        lengths=skeleton.lengths,
        widths=skeleton.widths,
        root=motion.root,
        quaternions=motion.quaternions,
        marker_segment=layout.segment.astype(np.int64),
        manual_start_frame=_manual_start(seen, ds.rate),
    )
    meta = {
        "source": "bonebench simulate",
        "simulator_version": SIMULATOR_VERSION,
        "dataset": ds.name,
        "index": index,
        "profile": profile,
        "seed": seed,
        "duration_s": n_t / ds.rate,
        "artifacts": dataclasses.asdict(artifacts),
        "volume_m": list(ds.volume),
        "behaviour": [list(b) for b in motion.behaviour],
        "visible_share": float(seen.mean()),
    }
    if mset is not None:
        meta["markerset"] = mset.name
    if ds.rate != DATASETS.get(ds.name, ds).rate:
        meta["rate_hz"] = ds.rate
    return Recording(np.ascontiguousarray(pts[order]), offsets, ds.rate, name, meta, truth)


def _markerset(markerset, ds: Dataset):
    """The set to simulate, None for the template's own counts (``standard``)."""
    if markerset is None or markerset == "standard":
        return None
    from tracker.body.markerset import MarkerSet, load_markerset

    template = load_template(ds.template)
    if isinstance(markerset, MarkerSet):
        markerset.counts(template)
        return markerset
    return load_markerset(markerset, template)


def _same_settings(path: Path, meta: dict) -> bool:
    """Whether the file at ``path`` was made with these settings; reads only its metadata."""
    try:
        with np.load(path, allow_pickle=False) as z:
            old = json.loads(str(z["meta"]))
    except Exception:  # unreadable or partial: make it again
        return False
    keys = ("simulator_version", "dataset", "index", "profile", "seed", "artifacts", "markerset",
            "rate_hz")  # fmt: skip
    return all(old.get(k) == meta.get(k) for k in keys)


def simulate_dataset(
    dataset: str,
    out: str | Path,
    profile: str = "default",
    seed: int = 0,
    artifacts: Artifacts | dict = ARTIFACTS,
    progress: bool = False,
    markerset: str | None = None,
    rate: float | None = None,
) -> list[Path]:
    """Write every recording of ``dataset`` to ``out/<dataset>/``; existing files made with
    the same settings are kept (a rerun resumes). ``markerset``: as for
    :func:`simulate_recording` (a name or file); ``rate``: frames per second."""
    if dataset not in DATASETS:
        raise ValueError(f"unknown dataset {dataset!r}; known: {', '.join(DATASETS)}")
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}; known: {', '.join(PROFILES)}")
    if isinstance(artifacts, dict):
        artifacts = dataclasses.replace(ARTIFACTS, **artifacts)
    n = PROFILES[profile].recordings[dataset]
    folder = Path(out) / dataset
    paths = []
    items = range(n)
    if progress:
        from tqdm import tqdm

        items = tqdm(items, desc=f"simulate {dataset}", unit="rec")
    for i in items:
        path = folder / f"{dataset}_{i:02d}.npz"
        want = {
            "simulator_version": SIMULATOR_VERSION,
            "dataset": dataset,
            "index": i,
            "profile": profile,
            "seed": seed,
            "artifacts": dataclasses.asdict(artifacts),
        }
        mset = _markerset(markerset, DATASETS[dataset])
        if mset is not None:
            want["markerset"] = mset.name
        if rate is not None and rate != DATASETS[dataset].rate:
            want["rate_hz"] = float(rate)
        if not (path.exists() and _same_settings(path, want)):
            rec = simulate_recording(dataset, i, profile, seed, artifacts, markerset=mset,
                                     rate=rate)  # fmt: skip
            save_recording(rec, path)
        paths.append(path)
    return paths
