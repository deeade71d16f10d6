"""Read labeled C3D motion-capture files as unlabeled recordings.

The tracker must not see marker identities, so :func:`read_c3d` drops the labels into the
hidden :class:`~tracker.io.recording.GroundTruth` and shuffles the points of every frame.

ezc3d does not reject a truncated file: it silently returns the frames it could read (and
rewrites the frame count to match). So the raw header is checked against the file size
before ezc3d sees the file; ezc3d's own errors become one :class:`RecordingError`.
(A file corrupted inside its parameter section, not merely cut short, can still make
ezc3d 1.7 hang or crash; that is beyond what a header check can catch.)
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from bonebench.errors import RecordingError
from tracker.io.recording import GroundTruth, Recording

__all__ = ["UNIT_SCALE", "read_c3d"]

UNIT_SCALE = {"mm": 1000.0, "cm": 100.0, "m": 1.0}  # divide by this to get metres
_BLOCK = 512
_PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel, DEC (little-endian ints), MIPS
_SCALE_SIGN_BYTE = {84: 15, 85: 13, 86: 12}  # byte holding the sign bit of the header scale


def read_c3d(path: str | Path, seed: int = 0) -> Recording:
    """Read a C3D file into a :class:`Recording` in metres, points shuffled per frame.

    Missing points (NaN, exactly (0, 0, 0), or negative residual) are dropped. Labels go
    into ``truth``; points labeled ``*N`` (ghosts) get label -1. Every error is a
    :class:`RecordingError` naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such C3D file")
    header_frames = _check_header(path)
    c = _open(path)
    params = c["parameters"]["POINT"]
    data = c["data"]["points"]  # (4, n_points, n_frames)
    n_points, n_frames = data.shape[1], data.shape[2]
    if n_points == 0:
        raise RecordingError(f"{path}: C3D file has no 3-D points")
    if n_frames == 0 or header_frames <= 0:
        raise RecordingError(f"{path}: C3D file has no frames")
    unit = _unit(path, params)

    xyz = np.ascontiguousarray(data[:3].transpose(2, 1, 0))  # (n_frames, n_points, 3)
    valid = np.all(np.isfinite(xyz), axis=2) & np.any(xyz != 0.0, axis=2)
    residuals = c["data"].get("meta_points", {}).get("residuals")  # ezc3d NaNs these already
    if residuals is not None and residuals.shape[1:] == (n_points, n_frames):
        valid &= residuals[0].T >= 0
    names = _labels(params, n_points)
    ghost = np.array([n.startswith("*") for n in names], dtype=bool)
    marker_names = tuple(n for n, g in zip(names, ghost, strict=True) if not g)
    point_label = np.full(n_points, -1, dtype=np.int64)
    point_label[~ghost] = np.arange(len(marker_names))

    points = xyz[valid] / UNIT_SCALE[unit]  # frame-major, so frames stay contiguous
    labels = np.broadcast_to(point_label, valid.shape)[valid]
    frame_of = np.nonzero(valid)[0]
    order = np.lexsort((np.random.default_rng(seed).random(len(points)), frame_of))
    offsets = np.concatenate([[0], np.cumsum(valid.sum(axis=1))]).astype(np.int64)

    meta = {
        "source": str(path.resolve()),
        "format": "c3d",
        "units": unit,
        "n_labels": n_points,
        "ghost_labels": [n for n, g in zip(names, ghost, strict=True) if g],
        "seed": seed,
    }
    try:
        return Recording(
            points=np.ascontiguousarray(points[order]),
            offsets=offsets,
            rate=float(np.asarray(params["RATE"]["value"]).reshape(-1)[0]),
            name=path.stem,
            meta=meta,
            truth=GroundTruth(labels=labels[order], marker_names=marker_names),
        )
    except (RecordingError, KeyError, IndexError) as exc:
        raise RecordingError(f"{path}: {exc}") from None


def _check_header(path: Path) -> int:
    """Frame count from the raw header, after checking the file is a complete C3D.

    Layout (C3D manual): byte 1 is 0x50, byte 0 the parameter block; the parameter
    section's byte 2 is its block count and byte 3 the processor type (84 + n).
    """
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(_BLOCK)
        if len(head) < 2 or head[1] != 0x50:
            raise RecordingError(f"{path}: not a C3D file (no C3D header signature)")
        if len(head) < _BLOCK:
            raise RecordingError(f"{path}: truncated C3D file ({size} bytes, header incomplete)")
        if head[0] < 2:
            raise RecordingError(f"{path}: not a C3D file (bad parameter block {head[0]})")
        fh.seek((head[0] - 1) * _BLOCK)
        param_head = fh.read(4)
    if len(param_head) < 4:
        raise RecordingError(f"{path}: truncated C3D file (parameter section missing)")
    processor = param_head[3]
    if processor not in _PROCESSORS:
        raise RecordingError(f"{path}: not a C3D file (unknown processor type {processor})")
    end = _PROCESSORS[processor]
    n_points, n_analog, first, last = struct.unpack(end + "4H", head[2:10])
    (data_start,) = struct.unpack(end + "H", head[16:18])
    value_bytes = 4 if head[_SCALE_SIGN_BYTE[processor]] & 0x80 else 2  # negative scale: floats
    n_frames = last - first + 1
    param_end = (head[0] - 1 + param_head[2]) * _BLOCK
    data_end = (data_start - 1) * _BLOCK + max(n_frames, 0) * (
        4 * n_points + n_analog
    ) * value_bytes
    if size < max(param_end, data_end):
        raise RecordingError(
            f"{path}: truncated C3D file ({size} bytes, the header promises "
            f"{max(param_end, data_end)} for {n_frames} frames)"
        )
    return n_frames


def _open(path: Path):
    """ezc3d's reader, its exceptions (OSError, RuntimeError, ...) turned into ours."""
    import ezc3d

    try:
        return ezc3d.c3d(str(path))
    except Exception as exc:  # noqa: BLE001 - any failure inside ezc3d means unreadable
        raise RecordingError(f"{path}: not a readable C3D file: {exc}") from None


def _unit(path: Path, params: dict) -> str:
    raw = list(params.get("UNITS", {}).get("value", []))
    unit = str(raw[0]).strip() if raw else ""
    if unit.lower() not in UNIT_SCALE:
        raise RecordingError(
            f"{path}: unknown POINT:UNITS {unit!r} (expected one of {', '.join(UNIT_SCALE)})"
        )
    return unit.lower()


def _labels(params: dict, n_points: int) -> list[str]:
    """Point labels without subject prefixes ('Male:LFHD' -> 'LFHD').

    Files with more than 255 points continue the list in LABELS2, LABELS3, ...; points
    without a label are named by index. If stripping would merge two subjects' markers,
    the full labels are kept.
    """
    raw: list[str] = []
    for key in ["LABELS", *(f"LABELS{i}" for i in range(2, 2 + n_points // 255 + 1))]:
        raw += [str(s).strip() for s in params.get(key, {}).get("value", [])]
    raw = (raw + [f"point{i}" for i in range(len(raw), n_points)])[:n_points]
    stripped = [s.rsplit(":", 1)[-1] for s in raw]
    return stripped if len(set(stripped)) == len(set(raw)) else raw
