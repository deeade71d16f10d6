"""Look at a result: a skeleton against the ground truth, and one frame tracked with it.

Numbers (Table II, the loss) say how far a skeleton is off; these pictures say where.
:func:`draw_skeletons` (from :mod:`tracker.io.draw_skeletons`, which ``fit`` uses too)
overlays two skeletons in Table II's reference pose. :func:`draw_tracked_frame` shows what
the tracker made of one frame: the tracked bones over the observations it labelled and the
ones it left unlabelled, in the style of :mod:`tracker.io.draw`. :func:`draw_frame_view`
draws the same from a stored :class:`~tracker.io.frame_view.FrameView` (the runner tracks
and stores it, the analysis draws it); :func:`viewer_still` shows it in the viewer's page
(:mod:`tracker.io.view`) and photographs that with headless Chromium. Reads the body
model; tracks nothing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tracker.body.template import Skeleton
from tracker.io.draw import _BONE, _GHOST, _MARKER, _bounds, draw_muscles, style_views
from tracker.io.draw_skeletons import draw_skeletons, save_png
from tracker.io.frame_view import FrameView, frame_view

__all__ = ["draw_frame_view", "draw_skeletons", "draw_tracked_frame", "viewer_still"]

_TRUE_BONE = {"color": "tab:green", "linestyle": "--", "linewidth": 1.5}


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
    return draw_frame_view(frame_view(recording, result, frame, skeleton), out, dpi=dpi)


def draw_frame_view(view: FrameView, out: Path, *, dpi: int = 100) -> Path:
    """:func:`draw_tracked_frame` from a stored :class:`~tracker.io.frame_view.FrameView`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    pts, free, bones, truth, t = view.points, view.free, view.bones, view.truth, view.frame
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
    state = "tracked" if view.tracked else f"not tracked yet (start frame {view.start_frame})"
    fig.suptitle(
        f"{view.name}: frame {t} of {view.n_frames}, t = {t / view.rate:.3f} s, {state}; "
        f"{np.sum(~free)} of {len(pts)} observations labelled"
    )
    return save_png(fig, out, dpi)


def viewer_still(view: FrameView, out: Path, name: str, who: str = "") -> tuple[list[Path], str]:
    """The frame of ``view`` as ``bonebench view`` shows it: the page ``viewer_<name>.html``
    and, when headless Chromium is installed, its still ``viewer_<name>.png`` (files, the
    still first) and a caption, which says how to get the still when there is none."""
    from tracker.io.view import ViewError, screenshot, write_frame_view

    state = "tracked" if view.tracked else "not tracked yet"
    about = f"{view.name}, frame {view.frame} ({state}{', ' + who if who else ''})"
    page = write_frame_view(view, Path(out) / f"viewer_{name}.html", note=who)
    try:
        still = screenshot(page, Path(out) / f"viewer_{name}.png")
    except ViewError as exc:
        why = str(exc).removeprefix(f"{page}: ")
        return [page], (
            f"No still of the viewer page `{page.name}` ({about}): {why}. To get it, "
            "install Chromium and redo this item "
            '(`analysis.analyze.redo(root, "pictures")`).'
        )
    return [still, page], (
        f"The viewer (`bonebench view`) on {about}, drawn by headless Chromium: markers "
        "coloured by tracked identity, unlabelled ones grey, the bones with their muscle "
        f"cylinders. The page itself, one frame to turn with the mouse: `{page.name}`; "
        "for a whole recording, `bonebench track --save result.npz` and "
        "`bonebench view result.npz`."
    )
