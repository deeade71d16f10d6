"""Shared fixtures: real-data location and small synthetic recordings (built once)."""

from functools import cache
from pathlib import Path

import pytest

REAL_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"


@pytest.fixture(scope="session")
def real_data() -> Path:
    if not REAL_DATA.is_dir():
        pytest.skip(f"real C3D recordings not found at {REAL_DATA}")
    return REAL_DATA


@cache
def _default(dataset: str, index: int):
    from tracker.simulate import simulate_recording

    return simulate_recording(dataset, index, "default", seed=0)


@pytest.fixture(scope="session")
def default_recording():
    """``default_recording(dataset, index)``: a default-profile recording of seed 0 (about
    20 s at 100 Hz), simulated once per session; tests must not modify it."""
    return _default


@pytest.fixture(scope="session")
def sheep_recording():
    return _default("sheep", 0)


@pytest.fixture(scope="session")
def human_recordings():
    return [_default(ds, 0) for ds in ("female", "male")]
