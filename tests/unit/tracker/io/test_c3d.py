"""tracker.io.c3d: real C3D files become unlabeled recordings in metres; bad files fail clearly."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from bonebench.errors import RecordingError
from tests.conftest import REAL_DATA
from tracker.io.c3d import read_c3d
from tracker.io.recording import read_recording

ezc3d = pytest.importorskip("ezc3d")

REAL_DIR = REAL_DATA
REAL_FRAMES = {  # from the table in REAL_DIR / README.md
    "01_01.c3d": 2751,
    "85_02.c3d": 810,
    "85_12.c3d": 4499,
    "HDM_mm_01-02_03_120.c3d": 3990,
    "cmu_02_05.c3d": 1854,
    "cmu_dribble_shoot_basketball.c3d": 494,
}
SMALL = "cmu_dribble_shoot_basketball.c3d"


def _real_path(name: str) -> Path:
    if not REAL_DIR.is_dir():
        pytest.skip(f"real C3D folder {REAL_DIR} is absent")
    path = REAL_DIR / name
    if not path.is_file():
        pytest.skip(f"real C3D file {path} is absent")
    return path


@pytest.fixture(scope="module")
def real():
    """Each real file read once per module (the reads take ~0.1 s each)."""
    cache = {}

    def get(name: str, seed: int = 0):
        if (name, seed) not in cache:
            cache[name, seed] = read_c3d(_real_path(name), seed=seed)
        return cache[name, seed]

    return get


def _write_c3d(path: Path, xyz, labels, units="m", rate=100.0, residuals=None) -> Path:
    """Write points ``xyz`` (n_points, n_frames, 3) with ezc3d (stored as float32)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    data = np.ones((4, xyz.shape[0], xyz.shape[1]))
    data[:3] = xyz.transpose(2, 0, 1)
    c["data"]["points"] = data
    if residuals is not None:
        c["data"]["meta_points"] = {
            "residuals": np.asarray(residuals, dtype=np.float64)[None],
            "camera_masks": np.zeros((7, *xyz.shape[:2]), dtype=bool),
        }
    c.write(str(path))
    return path


def _by_frame_and_label(rec):
    """Points and labels sorted within each frame, so shuffles can be compared."""
    frame = np.repeat(np.arange(rec.n_frames), rec.counts())
    p, lab = rec.points, rec.truth.labels
    order = np.lexsort((p[:, 2], p[:, 1], p[:, 0], lab, frame))
    return p[order], lab[order]


# ----- real files ----------------------------------------------------------------------
@pytest.mark.parametrize("name", list(REAL_FRAMES))
def test_real_file_frame_count_and_rate_match_readme(real, name):
    rec = real(name)
    assert rec.n_frames == REAL_FRAMES[name]
    assert rec.rate == 120.0


@pytest.mark.parametrize("name", list(REAL_FRAMES))
def test_real_file_is_in_metres(real, name):
    rec = real(name)
    assert rec.meta["units"] == "mm"
    assert np.all(np.abs(rec.points[:, :2]) < 5.0)
    z = rec.points[:, 2]
    assert np.mean((z > -0.1) & (z < 2.2)) > 0.99
    assert np.ptp(z) > 1.0  # a human's markers span more than a metre in height


@pytest.mark.parametrize("name", list(REAL_FRAMES))
def test_real_file_has_no_nan(real, name):
    assert np.all(np.isfinite(real(name).points))


@pytest.mark.parametrize("name", list(REAL_FRAMES))
def test_real_file_has_one_label_per_point(real, name):
    rec = real(name)
    assert rec.truth.labels.shape == (rec.n_points,)
    assert rec.truth.labels.max() < len(rec.truth.marker_names)


def test_real_file_with_gaps_drops_missing_points(real):
    counts = real("01_01.c3d").counts()  # the only file that is not gap-filled
    assert counts.max() == 42 and counts.min() < 42


def test_subject_prefix_is_stripped_from_labels(real):
    rec = real("85_02.c3d")  # labels like 'Male:LFWT'
    assert "LFWT" in rec.truth.marker_names
    assert not any(":" in n for n in rec.truth.marker_names)


def test_hdm05_ghosts_are_label_minus_one(real):
    rec = real("HDM_mm_01-02_03_120.c3d")
    assert rec.meta["ghost_labels"] == ["*0", "*1", "*2"]
    assert len(rec.truth.marker_names) == 41
    assert not any(n.startswith("*") for n in rec.truth.marker_names)
    assert np.sum(rec.truth.labels == -1) == 3 * rec.n_frames


def test_labels_follow_their_points(real):
    rec = real("85_02.c3d")
    raw = ezc3d.c3d(str(_real_path("85_02.c3d")))["data"]["points"][:3] / 1000.0
    frame = np.repeat(np.arange(rec.n_frames), rec.counts())
    np.testing.assert_array_equal(rec.points, raw[:, rec.truth.labels, frame].T)


def test_shuffle_differs_between_seeds_but_keeps_each_frame(real):
    a, b = real(SMALL, seed=0), real(SMALL, seed=1)
    assert not np.array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.offsets, b.offsets)
    for x, y in zip(_by_frame_and_label(a), _by_frame_and_label(b), strict=True):
        np.testing.assert_array_equal(x, y)


def test_same_seed_gives_same_order(real):
    again = read_c3d(_real_path(SMALL), seed=0)
    np.testing.assert_array_equal(real(SMALL, seed=0).points, again.points)


def test_meta_names_source_and_format(real):
    rec = real(SMALL)
    assert rec.name == "cmu_dribble_shoot_basketball"
    assert rec.meta["source"] == str(_real_path(SMALL).resolve())
    assert rec.meta["format"] == "c3d"
    assert rec.meta["n_labels"] == 41


def test_read_recording_dispatches_c3d_to_read_c3d():
    rec = read_recording(_real_path(SMALL), seed=3)
    assert rec.meta["format"] == "c3d" and rec.meta["seed"] == 3


# ----- bad files -----------------------------------------------------------------------
def test_missing_file_raises_recording_error_naming_it(tmp_path):
    with pytest.raises(RecordingError, match="nowhere.c3d"):
        read_c3d(tmp_path / "nowhere.c3d")


@pytest.mark.parametrize("keep", ["1000", "half", "all_but_one"])
def test_truncated_file_raises_recording_error_naming_it(tmp_path, keep):
    src = _real_path("85_02.c3d").read_bytes()
    n = {"1000": 1000, "half": len(src) // 2, "all_but_one": len(src) - 1}[keep]
    bad = tmp_path / f"cut_{keep}.c3d"
    bad.write_bytes(src[:n])  # ezc3d alone would return the frames it could read
    with pytest.raises(RecordingError, match=f"cut_{keep}.c3d.*truncated"):
        read_c3d(bad)


@pytest.mark.parametrize("content", [b"", b"frame,x,y,z\n0,1,2,3\n" * 40], ids=["empty", "text"])
def test_non_c3d_file_raises_recording_error_naming_it(tmp_path, content):
    bad = tmp_path / "notes.c3d"
    bad.write_bytes(content)
    with pytest.raises(RecordingError, match="notes.c3d.*not a C3D"):
        read_c3d(bad)


def test_unknown_unit_raises_recording_error_naming_file_and_unit(tmp_path):
    path = _write_c3d(tmp_path / "odd.c3d", np.ones((1, 2, 3)), ["a"], units="furlong")
    with pytest.raises(RecordingError, match="odd.c3d.*furlong"):
        read_c3d(path)


def test_zero_point_file_raises_recording_error(tmp_path):
    path = _write_c3d(tmp_path / "nothing.c3d", np.ones((0, 5, 3)), [])
    with pytest.raises(RecordingError, match="nothing.c3d.*no 3-D points"):
        read_c3d(path)


def test_zero_frame_header_raises_recording_error(tmp_path):
    path = _write_c3d(tmp_path / "still.c3d", np.ones((2, 3, 3)), ["a", "b"])
    raw = bytearray(path.read_bytes())
    first = int.from_bytes(raw[6:8], "little")
    raw[8:10] = (first - 1).to_bytes(2, "little")  # header: no frames (ezc3d cannot write that)
    path.write_bytes(bytes(raw))
    with pytest.raises(RecordingError, match="still.c3d.*no frames"):
        read_c3d(path)


# ----- synthetic files: exact round trip -------------------------------------------------
def _synthetic(tmp_path, units="m", name="synth"):
    """Four points (one ghost) over five frames, with every kind of missing point."""
    xyz = (np.arange(4 * 5 * 3, dtype=np.float64).reshape(4, 5, 3) - 20.0) * 0.125
    xyz[1, 1] = np.nan  # NaN: missing
    xyz[:, 3] = np.nan  # a frame with nothing in it
    xyz[0, 4] = 0.0  # exactly (0, 0, 0): missing
    residuals = np.zeros((4, 5))
    residuals[3, 2] = -1.0  # negative residual: missing
    labels = ["Sub:A", "Sub:B", "*0", "Sub:C"]
    return _write_c3d(tmp_path / f"{name}.c3d", xyz, labels, units, 100.0, residuals), xyz


def test_synthetic_round_trip_is_exact(tmp_path):
    path, xyz = _synthetic(tmp_path)
    rec = read_c3d(path, seed=5)
    assert rec.name == "synth" and rec.rate == 100.0 and rec.n_frames == 5
    assert rec.truth.marker_names == ("A", "B", "C")
    assert rec.meta["ghost_labels"] == ["*0"] and rec.meta["n_labels"] == 4
    present = {0: [0, 1, 2, 3], 1: [0, 2, 3], 2: [0, 1, 2], 3: [], 4: [1, 2, 3]}
    point_label = np.array([0, 1, -1, 2])
    for t, pts in present.items():
        order = np.argsort(rec.frame_labels(t))
        expect = np.array(pts, dtype=np.int64)[np.argsort(point_label[pts])]
        np.testing.assert_array_equal(rec.frame_labels(t)[order], point_label[expect])
        np.testing.assert_array_equal(rec.frame(t)[order], xyz[expect, t].reshape(-1, 3))


@pytest.mark.parametrize(("units", "scale"), [("mm", 1000.0), ("cm", 100.0), ("m", 1.0)])
def test_units_are_converted_to_metres(tmp_path, units, scale):
    rec = read_c3d(_synthetic(tmp_path, units, name="scaled")[0])
    ref = read_c3d(_synthetic(tmp_path, "m", name="metres")[0])
    assert rec.meta["units"] == units
    np.testing.assert_array_equal(_by_frame_and_label(rec)[0], _by_frame_and_label(ref)[0] / scale)


def test_all_frames_empty_is_a_valid_recording(tmp_path):
    path = _write_c3d(tmp_path / "gone.c3d", np.full((3, 4, 3), np.nan), ["a", "b", "c"])
    rec = read_c3d(path)
    assert rec.n_frames == 4 and rec.n_points == 0
    assert rec.truth.marker_names == ("a", "b", "c")


def test_copy_of_a_real_file_reads_the_same(tmp_path, real):
    copy = tmp_path / "copy.c3d"
    shutil.copyfile(_real_path(SMALL), copy)
    np.testing.assert_array_equal(read_c3d(copy).points, real(SMALL).points)
