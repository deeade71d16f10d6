"""Figure data that needs tracking, stored by :mod:`runner.retrack` under
``<results>/figure_data/`` and read by the analysis: one ``.npz`` per figure item, arrays
bit for bit, with a JSON ``meta`` entry for everything else."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["FOLDER", "read_data", "write_data"]

FOLDER = "figure_data"


def write_data(path: Path, meta: dict, arrays: dict[str, np.ndarray]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
    return path


def read_data(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(meta, arrays) of a file :func:`write_data` wrote; a clear error if it is missing."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no figure data; validate and re-track first "
                                "(runner.retrack.prepare, or bonebench analyze)")  # fmt: skip
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    return json.loads(str(arrays.pop("meta"))), arrays
