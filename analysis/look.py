"""Look at a result: a skeleton against the ground truth, and one frame tracked with it.

Numbers (Table II, the loss) say how far a skeleton is off; these pictures say where.
:func:`draw_skeletons` overlays two skeletons of one template in the root-aligned reference
pose of Table II (every rotation identity, root at the origin) in a side and a front view,
so only bone parameters differ. :func:`draw_tracked_frame` shows what the tracker made of
one frame: the tracked bones over the observations it labelled and the ones it left
unlabelled, in the style of :mod:`tracker.io.draw`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from analysis.table2 import joint_difference, reference_pose_joints
from tracker.body.kinematics import forward_kinematics, identity_quaternions
from tracker.body.template import Skeleton
from tracker.io.draw import (
    _BONE,
    _GHOST,
    _MARKER,
    _bounds,
    _cylinder_outline,
    draw_muscles,
    style_views,
)
from tracker.io.draw import _bones as _true_bones

__all__ = ["draw_skeletons", "draw_tracked_frame"]

# Skeleton styles of draw_skeletons: the first one drawn solid, the reference dashed.
_SKELETON_STYLES = (
    {"color": "tab:blue", "linestyle": "-", "linewidth": 2.5},
    {"color": "black", "linestyle": "--", "linewidth": 1.8},
)
_TRUE_BONE = {"color": "tab:green", "linestyle": "--", "linewidth": 1.5}
# (dims, title, x label, y label) of the 2-D views of draw_skeletons.
_VIEWS = (
    ([0, 2], "side view (x-z)", "x (m)", "z (m)"),
    ([1, 2], "front view (y-z)", "y (m)", "z (m)"),
)


def draw_skeletons(
    skeleton: Skeleton,
    reference: Skeleton,
    out: Path,
    labels: Sequence[str] = ("optimized", "ground truth"),
    *,
    dpi: int = 120,
) -> Path:
    """Overlay ``skeleton`` and ``reference`` (same template) in the reference pose, side
    and front view; bones as lines, joints as dots, muscle widths as translucent bands. The
    title gives the Table II joint difference. Writes the PNG ``out`` and returns it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    diff = joint_difference(skeleton, reference)  # also refuses different templates
    tpl = skeleton.template
    fig = Figure(figsize=(11, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, 2, k + 1) for k in range(len(_VIEWS))]
    for sk, label, style in zip((skeleton, reference), labels, _SKELETON_STYLES, strict=True):
        bones = forward_kinematics(sk, np.zeros(3), identity_quaternions(tpl.n_bodies))
        joints = reference_pose_joints(sk)
        for ax, (dims, *_) in zip(axes, _VIEWS, strict=True):
            for k, (a, b, r) in enumerate(zip(bones.start, bones.end, sk.widths, strict=True)):
                ax.plot(*np.array([a, b])[:, dims].T, **style, label=None if k else label)
                band = _cylinder_outline(a[dims], b[dims], r)
                ax.fill(*band.T, color=style["color"], alpha=0.08, linewidth=0)
            ax.scatter(*joints[:, dims].T, color=style["color"], s=12, zorder=3)
    for ax, (_, title, xlabel, ylabel) in zip(axes, _VIEWS, strict=True):
        ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle(
        f"{tpl.name}: {labels[0]} vs. {labels[1]}, reference pose (root aligned); joint "
        f"difference {diff['mean']:.1f} +- {diff['std']:.1f} cm (max {diff['max']:.1f} cm)"
    )
    return _save(fig, out, dpi)


def draw_tracked_frame(
    recording,
    result,
    frame: int,
    out: Path,
    *,
    skeleton: Skeleton,
    dpi: int = 100,
) -> Path:
    """Frame ``frame`` as tracked: the bones of ``skeleton`` (the one ``result`` was tracked
    with) in the tracked pose, with muscle cylinders, over the frame's observations,
    labelled ones as dots and unlabelled ones (identity -1) as crosses; the true bones,
    when the recording knows them, as a dashed line for comparison. A 3-D view and a top
    view. Before the start frame only the observations are drawn. Writes the PNG ``out``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = recording.n_frames
    name = recording.name or "recording"
    t = int(frame)
    if not 0 <= t < n:
        raise ValueError(f"{name}: frame {frame} is out of range (valid frames: 0..{n - 1})")
    if len(result.identities) != recording.n_points or len(result.root) != n:
        raise ValueError(f"{name}: the result is not a tracking of this recording")
    pts = recording.frame(t)
    ids = np.asarray(result.identities[recording.offsets[t] : recording.offsets[t + 1]])
    free = ids < 0
    tracked = bool(np.all(np.isfinite(result.root[t])))
    bones = None
    if tracked:
        b = forward_kinematics(skeleton, result.root[t], result.quaternions[t])
        bones = (b.start, b.end, skeleton.widths)
    truth = _true_bones(recording.truth, t)

    fig = Figure(figsize=(12, 6), layout="constrained")
    FigureCanvasAgg(fig)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    top = fig.add_subplot(1, 2, 2)
    for ax, dims in ((ax3, [0, 1, 2]), (top, [0, 1])):
        if (~free).any():
            ax.scatter(*pts[~free][:, dims].T, label=f"labelled ({np.sum(~free)})", **_MARKER)
        if free.any():
            ax.scatter(*pts[free][:, dims].T, label=f"unlabelled ({np.sum(free)})", **_GHOST)
        for k, (a, b) in enumerate(zip(*bones[:2], strict=True) if bones else []):
            ax.plot(*np.array([a, b])[:, dims].T, **_BONE, label=None if k else "bones (tracked)")
        for k, (a, b) in enumerate(zip(*truth[:2], strict=True) if truth else []):
            ax.plot(*np.array([a, b])[:, dims].T, **_TRUE_BONE, label=None if k else "bones (true)")
    handles = ax3.get_legend_handles_labels()[0]
    if bones is not None:
        handles.append(draw_muscles(ax3, top, bones, "muscle cylinders (tracked)"))

    lo, hi = _bounds(pts, bones if bones is not None else truth)
    centre, half = (lo + hi) / 2, max(np.max(hi - lo) / 2, 0.1)
    for axis, c in zip("xyz", centre, strict=True):  # a cube: equal scale on every axis
        getattr(ax3, f"set_{axis}lim")(c - half, c + half)
    style_views(ax3, top, handles)
    state = "tracked" if tracked else f"not tracked yet (start frame {result.start_frame})"
    fig.suptitle(
        f"{name}: frame {t} of {n}, t = {t / recording.rate:.3f} s, {state}; "
        f"{np.sum(~free)} of {len(pts)} observations labelled"
    )
    return _save(fig, out, dpi)


def _save(fig, out, dpi: int) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out
