"""A marker set from one labeled trial (``bonebench markerset --from labeled.c3d``).

Labs have one labeled trial of their marker set. The trial is tracked as if it were
unlabeled (its labels stay hidden, as always), and in every tracked frame each labeled
point votes for the segment whose cylinder side it lies on in the tracked pose
(:func:`tracker.kernels.geometry.nearest_side`); a named marker goes to the segment most of
its points voted for. The tracker's own identities play no part, so a marker the
tracker mislabels still lands on the segment it sits on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tracker.body.markerset import MarkerSet
from tracker.body.template import Skeleton
from tracker.io.export import side_votes
from tracker.io.recording import Recording

__all__ = ["DerivedMarkerSet", "derive_markerset"]

MIN_AGREEMENT = 0.6  # below this share of its votes for one segment, a marker is flagged


@dataclass
class DerivedMarkerSet:
    """The set, and per marker the share of its votes its segment got (``agreement``);
    ``unplaced`` markers were never seen in a tracked frame."""

    markerset: MarkerSet
    agreement: dict[str, float] = field(default_factory=dict)
    votes: dict[str, int] = field(default_factory=dict)
    unplaced: list[str] = field(default_factory=list)

    @property
    def doubtful(self) -> list[str]:
        return [m for m, a in self.agreement.items() if a < MIN_AGREEMENT]


def derive_markerset(
    recording: Recording, skeleton: Skeleton, name: str = "derived", result=None
) -> DerivedMarkerSet:
    """Which of ``recording``'s named markers sit on which segment of ``skeleton``'s
    template. ``result`` is a tracking result of the recording (tracked here if None)."""
    truth = recording.truth
    if truth is None or not truth.marker_names or not np.any(truth.labels >= 0):
        where = recording.meta.get("source") or recording.name
        raise ValueError(f"{where}: no labeled markers; a marker set is derived from a "
                         "labeled trial")  # fmt: skip
    if result is None:
        from tracker.tracking.track import track

        result = track(recording, skeleton)
    tpl = skeleton.template
    votes = side_votes(recording, result, skeleton, truth.labels, len(truth.marker_names))
    segments: dict[str, list[str]] = {s: [] for s in tpl.segment_names}
    out = DerivedMarkerSet(MarkerSet(name, {}, template=tpl.name))
    for m, marker in enumerate(truth.marker_names):
        total = int(votes[m].sum())
        if total == 0:
            out.unplaced.append(marker)
            continue
        s = int(votes[m].argmax())
        segments[tpl.segment_names[s]].append(marker)
        out.agreement[marker] = float(votes[m, s] / total)
        out.votes[marker] = total
    out.markerset = MarkerSet(
        name, {s: tuple(v) for s, v in segments.items() if v}, template=tpl.name,
        source=recording.meta.get("source") or recording.name,
    )  # fmt: skip
    return out
