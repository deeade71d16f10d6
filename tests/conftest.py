"""Shared fixtures: real-data location and small synthetic recordings (built once)."""

from pathlib import Path

import pytest

REAL_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"


@pytest.fixture(scope="session")
def real_data() -> Path:
    if not REAL_DATA.is_dir():
        pytest.skip(f"real C3D recordings not found at {REAL_DATA}")
    return REAL_DATA


@pytest.fixture(scope="session")
def sheep_recording():
    """One default-profile sheep recording (about 20 s at 100 Hz)."""
    from tracker.simulate import simulate_recording

    return simulate_recording("sheep", 0, "default", seed=0)


@pytest.fixture(scope="session")
def human_recordings():
    from tracker.simulate import simulate_recording

    return [simulate_recording(ds, 0, "default", seed=0) for ds in ("female", "male")]
