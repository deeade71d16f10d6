"""A skeleton flattened into the arrays the compiled kernels take.

Built once per skeleton; the tracker never walks Python objects inside its frame loop.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from tracker.body.template import Skeleton

__all__ = ["SkeletonArrays"]

_FIELDS = (
    "parent",
    "body",
    "bones",
    "widths",
    "body_seg",
    "body_parent",
    "anc",
    "limits",
    "markers",
)
KernelSkeleton = namedtuple("KernelSkeleton", _FIELDS)


@dataclass(frozen=True)
class SkeletonArrays:
    """Per segment: ``parent``, ``body``, ``bones`` (rest direction x length), ``widths``.
    Per body: ``body_seg`` (its segment, -1 for the root), ``body_parent`` (-1 for the root),
    ``anc`` (the body and its ancestors up to the root, padded with -1) and ``limits``
    (3, 2) in radians. ``markers`` is the template's marker count per segment."""

    parent: np.ndarray
    body: np.ndarray
    bones: np.ndarray
    widths: np.ndarray
    body_seg: np.ndarray
    body_parent: np.ndarray
    anc: np.ndarray
    limits: np.ndarray
    markers: np.ndarray  # per segment: how many markers the template says it carries

    def for_kernels(self) -> KernelSkeleton:
        """The same arrays as a namedtuple, which compiled kernels take as one argument."""
        return KernelSkeleton(*(getattr(self, f) for f in _FIELDS))

    @property
    def n_bodies(self) -> int:
        return len(self.body_seg)

    @property
    def n_segments(self) -> int:
        return len(self.parent)

    @property
    def dof(self) -> int:
        return 3 + 3 * self.n_bodies

    @classmethod
    def from_skeleton(cls, skeleton: Skeleton) -> SkeletonArrays:
        tpl = skeleton.template
        nb = tpl.n_bodies
        body = tpl.body_of_segment
        body_seg = np.full(nb, -1, dtype=np.int64)
        body_parent = np.full(nb, -1, dtype=np.int64)
        limits = np.zeros((nb, 3, 2))
        for s, seg in enumerate(tpl.segments):
            if seg.parent is not None:
                b = body[s]
                body_seg[b] = s
                body_parent[b] = body[tpl.parent_index[s]]
                limits[b] = seg.limits
        chains = []
        for b in range(nb):
            chain = [b]
            while body_parent[chain[-1]] >= 0:
                chain.append(int(body_parent[chain[-1]]))
            chains.append(chain)
        depth = max(len(c) for c in chains)
        anc = np.full((nb, depth), -1, dtype=np.int64)
        for b, chain in enumerate(chains):
            anc[b, : len(chain)] = chain
        return cls(
            parent=tpl.parent_index.astype(np.int64),
            body=body.astype(np.int64),
            bones=np.ascontiguousarray(tpl.directions * skeleton.lengths[:, None]),
            widths=np.ascontiguousarray(skeleton.widths, dtype=np.float64),
            body_seg=body_seg,
            body_parent=body_parent,
            anc=anc,
            limits=limits,
            markers=tpl.marker_counts.astype(np.int64),
        )
