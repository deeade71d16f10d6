"""Two skeletons of one template overlaid in the root-aligned reference pose of Table II
(every rotation identity, root at the origin), side and front view, so only bone
parameters differ: the report's skeleton picture and ``bonebench fit``'s."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tracker.body.compare import joint_difference, reference_pose_joints
from tracker.body.kinematics import forward_kinematics, identity_quaternions
from tracker.body.template import Skeleton
from tracker.io.draw import _cylinder_outline

__all__ = ["draw_skeletons", "save_png"]

# Skeleton styles of draw_skeletons: the first one drawn solid, the reference dashed.
_SKELETON_STYLES = (
    {"color": "tab:blue", "linestyle": "-", "linewidth": 2.5},
    {"color": "black", "linestyle": "--", "linewidth": 1.8},
)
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
    return save_png(fig, out, dpi)


def save_png(fig, out, dpi: int) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out
