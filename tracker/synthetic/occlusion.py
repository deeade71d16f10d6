"""Which markers the cameras see: a ten-camera rig around the capture volume.

Cameras hang at the walls (four in the corners, three along each long wall), 2.6 m high,
aimed at the middle of the volume, with a 36 degree half field of view. A marker is
observed when at least two cameras see it (needed to triangulate). A subject in a corner
is below or beside the nearby cameras' view and shows only one side to the far ones, so
many of its markers are hidden there: the reason the paper's first frame is a bad start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracker.kernels.visibility import count_seeing_cameras

__all__ = ["CameraRig", "camera_rig", "dropout_mask", "visibility"]

MIN_CAMERAS = 2


@dataclass(frozen=True)
class CameraRig:
    positions: np.ndarray  # (C, 3)
    axes: np.ndarray  # (C, 3) unit optical axes
    half_fov_deg: float = 36.0
    max_range: float = 12.0
    min_facing: float = -0.15  # markers are balls: visible a little past grazing


def camera_rig(volume: tuple[float, float], height: float = 2.6, aim_z: float = 0.5) -> CameraRig:
    """Ten cameras: four corners and three along each long (x) wall, aimed at the centre."""
    lx, ly = volume
    xs = [lx * f for f in (0.25, 0.5, 0.75)]
    pos = [(0.0, 0.0), (lx, 0.0), (0.0, ly), (lx, ly)]
    pos += [(x, 0.0) for x in xs] + [(x, ly) for x in xs]
    positions = np.array([(x, y, height) for x, y in pos])
    target = np.array([lx / 2, ly / 2, aim_z])
    axes = target - positions
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return CameraRig(positions, axes)


def visibility(rig: CameraRig, pos, normal, segment, bones, widths) -> np.ndarray:
    """(T, M) bool: seen by at least two cameras (geometry only)."""
    counts = np.zeros(pos.shape[:2], dtype=np.int64)
    count_seeing_cameras(
        np.ascontiguousarray(pos),
        np.ascontiguousarray(normal),
        np.ascontiguousarray(segment, dtype=np.int64),
        np.ascontiguousarray(bones.start),
        np.ascontiguousarray(bones.end),
        np.ascontiguousarray(widths, dtype=np.float64),
        rig.positions,
        rig.axes,
        np.cos(np.radians(rig.half_fov_deg)),
        rig.max_range,
        rig.min_facing,
        counts,
    )
    return counts >= MIN_CAMERAS


def dropout_mask(rng, n_frames: int, n_markers: int, rate: float, mean_len: float = 8.0):
    """(T, M) bool, True where a short random dropout hides the marker."""
    hidden = np.zeros((n_frames, n_markers), dtype=bool)
    if rate <= 0:
        return hidden
    starts = np.argwhere(rng.random((n_frames, n_markers)) < rate)
    lengths = rng.geometric(1.0 / mean_len, len(starts))
    for (t, m), n in zip(starts, lengths, strict=True):
        hidden[t : t + n, m] = True
    return hidden
