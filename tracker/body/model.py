"""A skeleton flattened into the arrays the compiled kernels take.

Built once per skeleton; the tracker never walks Python objects inside its frame loop.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass, replace

import numpy as np

from tracker.body.template import Skeleton

__all__ = ["SkeletonArrays", "marker_limit"]


def marker_limit(counts: np.ndarray) -> np.ndarray:
    """Per segment, the most markers it holds at once for ``counts`` markers put on it: one
    more (a marker found again while its old slot still counts as seen), 0 for none."""
    counts = np.asarray(counts, dtype=np.int64)
    return np.where(counts > 0, counts + 1, 0).astype(np.int64)


_FIELDS = (
    "parent",
    "body",
    "bones",
    "widths",
    "body_seg",
    "body_parent",
    "anc",
    "limits",
    "marker_limit",
)
KernelSkeleton = namedtuple("KernelSkeleton", _FIELDS)


@dataclass(frozen=True)
class SkeletonArrays:
    """Per segment: ``parent``, ``body``, ``bones`` (rest direction x length), ``widths``.
    Per body: ``body_seg`` (its segment, -1 for the root), ``body_parent`` (-1 for the root),
    ``anc`` (the body and its ancestors up to the root, padded with -1) and ``limits``
    (3, 2) in radians. ``marker_limit`` is the most markers a segment holds at once: one more
    than the template's count (a marker re-found while its old slot still counts), 0 for a
    segment that carries none; the tracker raises it to what the data or a marker set say
    (:meth:`with_marker_limit`)."""

    parent: np.ndarray
    body: np.ndarray
    bones: np.ndarray
    widths: np.ndarray
    body_seg: np.ndarray
    body_parent: np.ndarray
    anc: np.ndarray
    limits: np.ndarray
    marker_limit: np.ndarray  # per segment: the most markers it holds at once (0: none)

    def for_kernels(self) -> KernelSkeleton:
        """The same arrays as a namedtuple, which compiled kernels take as one argument."""
        return KernelSkeleton(*(getattr(self, f) for f in _FIELDS))

    def with_marker_limit(self, limit: np.ndarray) -> SkeletonArrays:
        """The same skeleton with another per-segment marker limit."""
        return replace(self, marker_limit=np.ascontiguousarray(limit, dtype=np.int64))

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
            marker_limit=marker_limit(tpl.marker_counts),
        )
