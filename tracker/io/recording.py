"""Recordings: frames of unlabeled 3-D marker observations, and their hidden ground truth.

In memory a recording is a :class:`Recording`. Marker-array layout, checked where data
comes in (:func:`Recording.__post_init__`):

* ``points``: (N, 3) float64, metres, the observations of all frames concatenated;
  every row is finite (missing markers are simply absent, not NaN).
* ``offsets``: (T + 1,) int64, non-decreasing, ``offsets[0] == 0`` and
  ``offsets[-1] == N``; frame t is ``points[offsets[t]:offsets[t + 1]]``, an unordered
  set of variable size.

On disk (``.npz``, :func:`save_recording` / :func:`load_recording`) the same arrays are
stored under the same names, plus ``rate`` (Hz), ``name``, ``meta`` (a JSON string of
provenance: source, dataset, seed, simulator settings), ``format`` (version) and, when the
ground truth is known, ``truth_*`` arrays mirroring the fields of :class:`GroundTruth`.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from bonebench.errors import RecordingError

FORMAT_VERSION = 1

__all__ = [
    "FORMAT_VERSION",
    "GroundTruth",
    "Recording",
    "load_recording",
    "read_recording",
    "save_recording",
]


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """What the tracker must not see, kept beside a recording for scoring.

    ``labels`` (N,) gives the true marker of every observation (an index into
    ``marker_names``), -1 for ghosts and other non-body points. The remaining fields are
    known only for synthetic recordings: the true skeleton (template name, per-segment
    ``lengths`` and ``widths``), the true poses (``root`` (T, 3), ``quaternions``
    (T, n_bodies, 4)), the segment each marker sits on, and the "manually chosen" start
    frame.
    """

    labels: np.ndarray
    marker_names: tuple[str, ...]
    template: str | None = None
    lengths: np.ndarray | None = None
    widths: np.ndarray | None = None
    root: np.ndarray | None = None
    quaternions: np.ndarray | None = None
    marker_segment: np.ndarray | None = None
    manual_start_frame: int | None = None

    def skeleton(self):
        """The true :class:`tracker.body.template.Skeleton`, or None when it is unknown."""
        if self.template is None or self.lengths is None:
            return None
        from tracker.body.template import Skeleton, load_template

        return Skeleton(load_template(self.template), self.lengths.copy(), self.widths.copy())


@dataclass(frozen=True, eq=False)
class Recording:
    """Unlabeled marker observations of one take (layout in the module docstring)."""

    points: np.ndarray
    offsets: np.ndarray
    rate: float
    name: str = ""
    meta: dict = field(default_factory=dict)
    truth: GroundTruth | None = None

    def __post_init__(self):
        pts, off = self.points, self.offsets
        where = self.name or "recording"
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.dtype != np.float64:
            raise RecordingError(
                f"{where}: points must be (N, 3) float64, got {pts.shape} {pts.dtype}"
            )
        if off.ndim != 1 or off.size < 1 or off[0] != 0 or off[-1] != len(pts):
            raise RecordingError(
                f"{where}: offsets must run from 0 to the number of points ({len(pts)})"
            )
        if np.any(np.diff(off) < 0):
            raise RecordingError(f"{where}: offsets must not decrease")
        if not np.all(np.isfinite(pts)):
            raise RecordingError(f"{where}: points contain NaN or infinity; drop missing markers")
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise RecordingError(f"{where}: frame rate must be positive, got {self.rate}")
        if self.truth is not None and len(self.truth.labels) != len(pts):
            raise RecordingError(f"{where}: {len(self.truth.labels)} labels for {len(pts)} points")

    @property
    def n_frames(self) -> int:
        return len(self.offsets) - 1

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def duration(self) -> float:
        return self.n_frames / self.rate

    def frame(self, t: int) -> np.ndarray:
        """Observations of frame ``t``, (n_t, 3)."""
        return self.points[self.offsets[t] : self.offsets[t + 1]]

    def frame_labels(self, t: int) -> np.ndarray:
        """True marker index of every observation in frame ``t`` (needs ground truth)."""
        if self.truth is None:
            raise RecordingError(f"{self.name}: no ground truth")
        return self.truth.labels[self.offsets[t] : self.offsets[t + 1]]

    def counts(self) -> np.ndarray:
        """Number of observations in each frame."""
        return np.diff(self.offsets)

    def __getstate__(self) -> dict:
        """Pickled without the cached :attr:`repeated_points`: an unpickled array comes back
        writeable, which numba types apart from a read-only one, so a recording sent to
        another process (a runner's worker, ``bench tracker --baseline``) would compile
        the frame loop a second time; recomputed there, it is read-only again."""
        state = dict(self.__dict__)
        state.pop("repeated_points", None)
        return state

    @cached_property
    def repeated_points(self) -> np.ndarray:
        """(N,) bool, read-only: True for a row that repeats an earlier row of its frame
        exactly. Some systems write one marker twice (HDM05's ``*0``-``*2`` are copies of
        real markers); one physical point must not become two markers. Computed once per
        recording: the tracker asks for it on every evaluation."""
        frame = np.repeat(np.arange(self.n_frames), self.counts())
        order = np.lexsort((self.points[:, 2], self.points[:, 1], self.points[:, 0], frame))
        same = np.all(self.points[order[1:]] == self.points[order[:-1]], axis=1)
        same &= frame[order[1:]] == frame[order[:-1]]
        out = np.zeros(self.n_points, dtype=bool)
        out[order[1:][same]] = True
        out.setflags(write=False)
        return out

    def head(self, n_frames: int) -> Recording:
        """The first ``n_frames`` frames (and their ground truth): what a tracker that
        stops there sees."""
        if not 1 <= n_frames <= self.n_frames:
            raise RecordingError(f"{self.name}: head of {n_frames} frames outside "
                                 f"1..{self.n_frames}")  # fmt: skip
        end = int(self.offsets[n_frames])
        truth = self.truth
        if truth is not None:
            per_frame = {k: getattr(truth, k)[:n_frames] for k in ("root", "quaternions")
                         if getattr(truth, k) is not None}  # fmt: skip
            truth = replace(truth, labels=truth.labels[:end], **per_frame)
        return Recording(self.points[:end], self.offsets[: n_frames + 1], self.rate,
                         self.name, self.meta, truth)  # fmt: skip

    @classmethod
    def from_frames(cls, frames, rate: float, **kwargs) -> Recording:
        """Build from a list of (n_t, 3) arrays."""
        counts = np.array([len(f) for f in frames], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        pts = np.concatenate([np.asarray(f, dtype=np.float64).reshape(-1, 3) for f in frames])
        return cls(np.ascontiguousarray(pts), offsets, float(rate), **kwargs)


_TRUTH_ARRAYS = ("lengths", "widths", "root", "quaternions", "marker_segment")


def save_recording(rec: Recording, path: str | Path) -> Path:
    """Write ``rec`` as a compressed ``.npz`` (format in the module docstring)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {
        "format": np.int64(FORMAT_VERSION),
        "points": rec.points,
        "offsets": rec.offsets,
        "rate": np.float64(rec.rate),
        "name": np.str_(rec.name),
        "meta": np.str_(json.dumps(rec.meta, sort_keys=True)),
    }
    t = rec.truth
    if t is not None:
        arrays["truth_labels"] = t.labels.astype(np.int32)
        arrays["truth_marker_names"] = np.array(t.marker_names, dtype=np.str_)
        arrays["truth_template"] = np.str_(t.template or "")
        arrays["truth_manual_start_frame"] = np.int64(
            -1 if t.manual_start_frame is None else t.manual_start_frame
        )
        for key in _TRUTH_ARRAYS:
            value = getattr(t, key)
            if value is not None:
                arrays[f"truth_{key}"] = value
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "wb") as fh:  # write then rename: an interrupted save leaves no half file
        np.savez_compressed(fh, **arrays)
    tmp.replace(path)
    return path


def load_recording(path: str | Path) -> Recording:
    """Read a recording written by :func:`save_recording`; errors name the file."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such recording file")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise RecordingError(f"{path}: not a readable bonebench recording (.npz): {exc}") from None
    missing = [k for k in ("format", "points", "offsets", "rate") if k not in data]
    if missing:
        raise RecordingError(f"{path}: not a bonebench recording, missing {', '.join(missing)}")
    if int(data["format"]) > FORMAT_VERSION:
        raise RecordingError(
            f"{path}: recording format {int(data['format'])} is newer than this bonebench "
            f"reads ({FORMAT_VERSION}); upgrade bonebench"
        )
    truth = None
    if "truth_labels" in data:
        manual = int(data.get("truth_manual_start_frame", -1))
        truth = GroundTruth(
            labels=data["truth_labels"].astype(np.int64),
            marker_names=tuple(str(s) for s in data["truth_marker_names"]),
            template=str(data.get("truth_template", "")) or None,
            manual_start_frame=None if manual < 0 else manual,
            **{k: data.get(f"truth_{k}") for k in _TRUTH_ARRAYS},
        )
    try:
        return Recording(
            points=data["points"].astype(np.float64),
            offsets=data["offsets"].astype(np.int64),
            rate=float(data["rate"]),
            name=str(data.get("name", path.stem)),
            meta=json.loads(str(data.get("meta", "{}"))),
            truth=truth,
        )
    except RecordingError as exc:
        raise RecordingError(f"{path}: {exc}") from None


def read_recording(path: str | Path, **kwargs) -> Recording:
    """Read a recording by its suffix: ``.npz`` (ours) or ``.c3d`` (see :mod:`tracker.io.c3d`)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return load_recording(path)
    if suffix == ".c3d":
        from tracker.io.c3d import read_c3d

        return read_c3d(path, **kwargs)
    raise RecordingError(f"{path}: unknown recording type {suffix!r} (expected .npz or .c3d)")
