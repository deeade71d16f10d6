"""What a loss was computed with, beside the run's settings: the benchmark's version, the
simulator's (for simulated recordings) and a SHA-256 of the recordings' files. Losses are
filed under it (``validation.jsonl``, ``run.json``), so a version bump or re-simulated or
edited recordings make old losses stale instead of silently reused."""

from __future__ import annotations

import hashlib
from pathlib import Path

from runner.study import RunSpec

__all__ = ["objective_identity", "recording_files", "recordings_folder"]


def recordings_folder(root: Path, profile: str, data_seed: int) -> Path:
    """Where a study's simulated recordings of one profile and data seed live."""
    return Path(root) / "recordings" / f"{profile}-seed{data_seed}"


def recording_files(spec: RunSpec, root: Path) -> list[Path]:
    """The files a skeleton run's recordings are read from, or a surrogate run's model
    file (none for other benchmarks)."""
    if spec.benchmark == "surrogate" and "model" in spec.benchmark_options:
        return [Path(spec.benchmark_options["model"])]
    if spec.benchmark != "skeleton":
        return []
    if spec.dataset is None:  # the user's own: files, or a folder of them
        given = spec.benchmark_options.get("recordings", [])
        if isinstance(given, str):
            folder = Path(given)
            if folder.is_dir():
                return sorted([*folder.glob("*.npz"), *folder.glob("*.c3d")])
            given = [given]
        return [Path(p) for p in given]
    from tracker.synthetic.datasets import PROFILES

    folder = recordings_folder(root, spec.profile, spec.data_seed) / spec.dataset
    n = PROFILES[spec.profile].recordings[spec.dataset]
    names = [f"{spec.dataset}_{i:02d}" for i in range(n)]
    return [folder / f"{name}.npz" for name in names if spec.recording in (None, name)]


def _digest(files: list[Path]) -> str:
    h = hashlib.sha256()
    for path in files:
        h.update(path.name.encode() + b"\0")
        try:
            with open(path, "rb") as f:
                while chunk := f.read(1 << 20):
                    h.update(chunk)
        except FileNotFoundError:
            h.update(b"missing")
        h.update(b"\0")
    return h.hexdigest()


def objective_identity(spec: RunSpec, root: str | Path) -> dict:
    """``benchmark`` (its class's ``version``), ``simulator`` (``SIMULATOR_VERSION``, for a
    simulated dataset) and ``recordings`` (SHA-256 of the files, for a skeleton run; of
    the model file, for a surrogate run)."""
    from benchmarks.registry import get_benchmark

    files = recording_files(spec, Path(root))
    simulator = None
    if spec.benchmark == "skeleton" and spec.dataset is not None:
        from tracker.synthetic.simulate import SIMULATOR_VERSION

        simulator = SIMULATOR_VERSION
    return {
        "benchmark": str(get_benchmark(spec.benchmark).version),
        "simulator": simulator,
        "recordings": _digest(files) if files else None,
    }
