"""One tracked frame as plain arrays: the observations, which of them the tracker labelled,
the tracked bones and the true ones. What a picture of the frame needs, taken from a
recording and its tracking, so that it can be stored and drawn later without either."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracker.body.kinematics import forward_kinematics
from tracker.io.draw import _bones as _true_bones

__all__ = ["FrameView", "frame_view"]

_BONES = ("start", "end", "widths")


@dataclass(frozen=True)
class FrameView:
    """Frame ``frame`` of ``n_frames`` of recording ``name``; ``bones`` and ``truth`` are
    (start, end, widths) or None (not tracked yet, no known true pose); ``identities`` the
    marker id the tracker gave each observation (-1 unlabelled; None in data stored before
    they were kept)."""

    name: str
    n_frames: int
    frame: int
    rate: float
    start_frame: int
    points: np.ndarray  # (k, 3) the frame's observations
    free: np.ndarray  # (k,) True where the tracker left the observation unlabelled
    tracked: bool
    bones: tuple | None
    truth: tuple | None
    identities: np.ndarray | None = None  # (k,)

    def as_arrays(self) -> tuple[dict, dict[str, np.ndarray]]:
        """(meta, arrays) to store; :meth:`from_arrays` reads them back exactly."""
        meta = {"name": self.name, "n_frames": self.n_frames, "frame": self.frame,
                "rate": self.rate, "start_frame": self.start_frame, "tracked": self.tracked,
                "bones": self.bones is not None, "truth": self.truth is not None}  # fmt: skip
        arrays = {"points": self.points, "free": self.free}
        if self.identities is not None:
            arrays["identities"] = self.identities
        for key in ("bones", "truth"):
            for part, a in zip(_BONES, getattr(self, key) or (), strict=False):
                arrays[f"{key}_{part}"] = a
        return meta, arrays

    @classmethod
    def from_arrays(cls, meta: dict, arrays: dict) -> FrameView:
        parts = {k: tuple(arrays[f"{k}_{p}"] for p in _BONES) if meta[k] else None
                 for k in ("bones", "truth")}  # fmt: skip
        return cls(meta["name"], meta["n_frames"], meta["frame"], meta["rate"],
                   meta["start_frame"], arrays["points"], arrays["free"], meta["tracked"],
                   **parts, identities=arrays.get("identities"))  # fmt: skip


def frame_view(recording, result, frame: int, skeleton) -> FrameView:
    """Frame ``frame`` of ``recording`` as tracked in ``result`` with ``skeleton``."""
    n = recording.n_frames
    name = recording.name or "recording"
    t = int(frame)
    if not 0 <= t < n:
        raise ValueError(f"{name}: frame {frame} is out of range (valid frames: 0..{n - 1})")
    if len(result.identities) != recording.n_points or len(result.root) != n:
        raise ValueError(f"{name}: the result is not a tracking of this recording")
    ids = np.asarray(result.identities[recording.offsets[t] : recording.offsets[t + 1]])
    tracked = bool(np.all(np.isfinite(result.root[t])))
    bones = None
    if tracked:
        b = forward_kinematics(skeleton, result.root[t], result.quaternions[t])
        bones = (b.start, b.end, skeleton.widths)
    return FrameView(name, n, t, float(recording.rate), int(result.start_frame),
                     recording.frame(t), ids < 0, tracked, bones,
                     _true_bones(recording.truth, t), ids)  # fmt: skip
