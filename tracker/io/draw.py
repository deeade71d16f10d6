"""Draw one frame of a recording as a PNG, to see what the tracker sees (cf. Fig. 1 of the paper).

A 3-D view and a top view show the observations, ghosts (true label -1) apart from body
markers, and, when the recording knows its true pose, the skeleton: bones as thick lines
and each bone's muscle cylinder (radius = the segment's width) as a translucent surface.
matplotlib is imported inside :func:`draw_frame` so that importing ``tracker`` stays light.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["draw_frame"]

_MARKER = {"color": "tab:blue", "marker": "o", "s": 14}
_GHOST = {"color": "tab:red", "marker": "x", "s": 30}
_BONE = {"color": "0.15", "linewidth": 3.5}
_MUSCLE = "tab:orange"


def draw_frame(recording, frame: int | None = None, out=None) -> Path:
    """Write frame ``frame`` (default: the middle one) of ``recording`` to a PNG.

    ``out`` defaults to ``<name>_frame<t>.png`` in the current directory. Returns the path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = recording.n_frames
    name = recording.name or "recording"
    t = n // 2 if frame is None else int(frame)
    if not 0 <= t < n:
        valid = f"0..{n - 1}" if n else "none: the recording has no frames"
        raise ValueError(f"{name}: frame {frame} is out of range (valid frames: {valid})")
    pts = recording.frame(t)
    truth = recording.truth
    ghost = recording.frame_labels(t) == -1 if truth else np.zeros(len(pts), dtype=bool)
    bones = _bones(truth, t)

    fig = Figure(figsize=(12, 6), layout="constrained")
    FigureCanvasAgg(fig)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    top = fig.add_subplot(1, 2, 2)
    for ax, dims in ((ax3, [0, 1, 2]), (top, [0, 1])):
        ax.scatter(*pts[~ghost][:, dims].T, label=f"markers ({np.sum(~ghost)})", **_MARKER)
        if ghost.any():
            ax.scatter(*pts[ghost][:, dims].T, label=f"ghosts ({np.sum(ghost)})", **_GHOST)
        for k, (a, b, _) in enumerate(zip(*bones, strict=True) if bones else []):
            ax.plot(*np.array([a, b])[:, dims].T, **_BONE, label=None if k else "bones (true)")
    handles = ax3.get_legend_handles_labels()[0]
    if bones is not None:
        handles.append(draw_muscles(ax3, top, bones, "muscle cylinders"))

    lo, hi = _bounds(pts, bones)
    floor = lo[2] > -0.1  # the data stands on (or above) z = 0
    lo[2] = min(lo[2], 0.0) if floor else lo[2]
    centre, half = (lo + hi) / 2, max(np.max(hi - lo) / 2, 0.1)
    for axis, c in zip("xyz", centre, strict=True):  # a cube: equal scale on every axis
        getattr(ax3, f"set_{axis}lim")(c - half, c + half)
    if floor:
        fx, fy = np.meshgrid(centre[0] + [-half, half], centre[1] + [-half, half])
        ax3.plot_surface(fx, fy, np.zeros_like(fx), color="0.6", alpha=0.15, linewidth=0)
    style_views(ax3, top, handles)
    fig.suptitle(
        f"{name}: frame {t} of {n}, t = {t / recording.rate:.3f} s, {len(pts)} observations"
    )
    out = Path(out) if out is not None else Path.cwd() / f"{name}_frame{t}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    return out


def style_views(ax3, top, handles) -> None:
    """Axes, titles and legend of the 3-D view and the top view."""
    ax3.set_box_aspect((1, 1, 1))
    ax3.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title="3-D view")
    ax3.legend(handles=handles, loc="upper left", fontsize="small")
    top.set_aspect("equal", adjustable="datalim")
    top.set(xlabel="x (m)", ylabel="y (m)", title="top view")
    top.grid(alpha=0.3)


def draw_muscles(ax3, top, bones, label: str):
    """Each bone's muscle cylinder: a surface in the 3-D view, an outline from above; the
    legend patch for them."""
    from matplotlib.patches import Patch

    for a, b, r in zip(*bones, strict=True):
        ax3.plot_surface(*_cylinder(a, b, r), color=_MUSCLE, alpha=0.18, linewidth=0)
        top.fill(*_cylinder_outline(a, b, r).T, color=_MUSCLE, alpha=0.18, linewidth=0)
    return Patch(color=_MUSCLE, alpha=0.3, label=label)


def _bones(truth, t: int):
    """(start, end, radius) of every true bone at frame t, or None without a known pose."""
    if truth is None or truth.root is None or truth.quaternions is None:
        return None
    skeleton = truth.skeleton()
    if skeleton is None:
        return None
    from tracker.body.kinematics import forward_kinematics

    b = forward_kinematics(skeleton, truth.root[t], truth.quaternions[t])
    return b.start, b.end, skeleton.widths


def _frame_of(a, b):
    """Unit bone axis and two unit vectors perpendicular to it."""
    axis = b - a
    axis = axis / max(np.linalg.norm(axis), 1e-12)
    helper = np.eye(3)[np.argmin(np.abs(axis))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return axis, u, np.cross(axis, u)


def _cylinder(a, b, r, n: int = 16):
    """X, Y, Z grids (2, n) of the cylinder of radius r around bone a -> b."""
    _, u, v = _frame_of(a, b)
    theta = np.linspace(0, 2 * np.pi, n)
    ring = r * (np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v)  # (n, 3)
    grid = np.stack([a + ring, b + ring])  # (2, n, 3)
    return grid[..., 0], grid[..., 1], grid[..., 2]


def _cylinder_outline(a, b, r):
    """Outline of the cylinder seen from above: the bone's x-y segment widened by r."""
    d = b[:2] - a[:2]
    norm = np.linalg.norm(d)
    if norm <= 1e-9:  # a vertical bone is a disc from above
        theta = np.linspace(0, 2 * np.pi, 24)
        return a[:2] + r * np.column_stack([np.cos(theta), np.sin(theta)])
    side = np.array([-d[1], d[0]]) / norm * r
    return np.array([a[:2] + side, b[:2] + side, b[:2] - side, a[:2] - side])


def _bounds(pts, bones):
    """Lower and upper corner of everything drawn (a unit box around 0 if nothing is)."""
    parts = [pts]
    if bones is not None:
        r = np.max(bones[2])
        parts += [bones[0] - r, bones[0] + r, bones[1] - r, bones[1] + r]
    allpts = np.concatenate(parts)
    if len(allpts) == 0:
        return -np.ones(3), np.ones(3)
    return allpts.min(axis=0), allpts.max(axis=0)
