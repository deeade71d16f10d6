"""Fig. 3 and Fig. 4: smoothness of the root segment's velocity (paper, Section VI).

The loss never rewards smooth motion, so a smooth root trajectory is independent evidence
that a skeleton fits: Fig. 3 compares the root speed tracked with the optimized skeleton,
the ground-truth skeleton and the first manual guess; Fig. 4 does the same for the start
frame (optimized start vs. the ground-truth skeleton started at the first frame and at
the manually chosen one). The captions pool |speed - reference| over every recording's
scored frames (``TrackResult.frame_range``).
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.files import save_figure

__all__ = [
    "SpeedDifference",
    "fig3_caption",
    "fig4_caption",
    "plot_root_speed",
    "root_speed",
    "speed_differences",
]


def root_speed(root, rate: float) -> np.ndarray:
    """Speed (m/s) of the root in every frame from positions (T, 3), by central differences
    (one-sided at the ends).

    NaN where the root is NaN (before the tracker's start frame) or next to a NaN: a
    difference across a gap would otherwise silently become a one-sided or undefined one.
    """
    root = np.asarray(root, dtype=np.float64)
    if root.ndim != 2 or root.shape[1] != 3:
        raise ValueError(f"root_speed: root must be (T, 3), got {root.shape}")
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"root_speed: rate must be positive, got {rate}")
    n_t = len(root)
    if n_t < 2:
        return np.full(n_t, np.nan)
    speed = np.linalg.norm(np.gradient(root, axis=0), axis=1) * rate
    bad = ~np.all(np.isfinite(root), axis=1)
    near = bad.copy()
    near[1:] |= bad[:-1]
    near[:-1] |= bad[1:]
    speed[near] = np.nan
    return speed


@dataclass(frozen=True)
class SpeedDifference:
    """Mean and standard deviation (ddof 0) of |speed - reference| in m/s over the pooled
    frames; ``n_frames`` were pooled, ``n_left_out`` frames inside the ranges were left out
    because either value was NaN. Unpacks as ``mean, std`` like a tuple."""

    mean: float
    std: float
    n_frames: int
    n_left_out: int

    def __iter__(self) -> Iterator[float]:
        return iter((self.mean, self.std))


def speed_differences(
    speeds: Sequence[np.ndarray],
    references: Sequence[np.ndarray],
    frame_ranges: Sequence[tuple[int, int]],
) -> SpeedDifference:
    """Pool |speed - reference| over all recordings' frames in [first, end) of their frame
    range; frames where either speed is NaN are left out (and counted). NaN mean and std
    when nothing is left to pool."""
    if not len(speeds) == len(references) == len(frame_ranges):
        raise ValueError(
            f"speed_differences: {len(speeds)} speeds, {len(references)} references and "
            f"{len(frame_ranges)} frame ranges; need one of each per recording"
        )
    pooled, left_out = [], 0
    for k, (s, r, (first, end)) in enumerate(zip(speeds, references, frame_ranges, strict=True)):
        s, r = np.asarray(s, dtype=np.float64), np.asarray(r, dtype=np.float64)
        if s.shape != r.shape or s.ndim != 1:
            raise ValueError(
                f"speed_differences: recording {k}: speed {s.shape} and reference {r.shape} "
                f"must be equal-length 1-D arrays"
            )
        if not 0 <= first <= end <= len(s):
            raise ValueError(
                f"speed_differences: recording {k}: frame range {(first, end)} outside 0..{len(s)}"
            )
        d = np.abs(s[first:end] - r[first:end])
        ok = np.isfinite(d)
        left_out += int(np.sum(~ok))
        pooled.append(d[ok])
    d = np.concatenate(pooled) if pooled else np.array([])
    if d.size == 0:
        return SpeedDifference(float("nan"), float("nan"), 0, left_out)
    return SpeedDifference(float(d.mean()), float(d.std()), int(d.size), left_out)


# Fixed styles by what a series is, so Fig. 3 and Fig. 4 read alike; first matching rule
# wins, and a style already taken in the panel falls through to the spares.
_STYLE_RULES = (
    (("truth", "first frame"), {"color": "tab:red", "linestyle": "-."}),
    (("truth",), {"color": "black", "linestyle": "--"}),
    (("manual",), {"color": "dimgray", "linestyle": ":"}),
    (("guess",), {"color": "dimgray", "linestyle": ":"}),
    (("optim",), {"color": "tab:blue", "linestyle": "-"}),
)
_SPARE_STYLES = tuple(
    {"color": c, "linestyle": ls}
    for ls in ("-", "--")
    for c in ("tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive")
)


def _series_styles(labels: Sequence[str]) -> dict[str, dict]:
    """A distinct colour and line style for every label."""
    out, used = {}, set()
    spares = iter(_SPARE_STYLES * (1 + len(labels) // len(_SPARE_STYLES)))
    for label in labels:
        low = label.lower()
        style = next(
            (
                s
                for words, s in _STYLE_RULES
                if all(w in low for w in words) and (s["color"], s["linestyle"]) not in used
            ),
            None,
        )
        while style is None or (style["color"], style["linestyle"]) in used:
            style = next(spares)
        used.add((style["color"], style["linestyle"]))
        out[label] = dict(style)
    return out


def plot_root_speed(
    series: Mapping[str, tuple[np.ndarray, np.ndarray]],
    out_base: Path,
    title: str,
    caption: str | None = None,
    *,
    dpi: int = 150,
) -> list[Path]:
    """One panel of root speed over time, ``series[label] = (time_s, speed_m_s)``, drawn in
    the given order (NaN leaves a gap); the caption, if any, is set under the axes. Writes
    ``out_base.png`` and ``out_base.pdf`` and returns both paths."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not series:
        raise ValueError("plot_root_speed: no series")
    styles = _series_styles(list(series))
    fig = Figure(figsize=(8.0, 4.2 if caption is None else 4.9), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for label, (time_s, speed) in series.items():
        time_s, speed = np.asarray(time_s, float), np.asarray(speed, float)
        if time_s.shape != speed.shape:
            raise ValueError(
                f"plot_root_speed: {label!r}: time {time_s.shape} and speed {speed.shape} differ"
            )
        ax.plot(time_s, speed, linewidth=1.3, label=label, **styles[label])
    ax.set(xlabel="time (s)", ylabel="root speed (m/s)", title=title)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    if caption:
        fig.get_layout_engine().set(rect=(0, 0.14, 1, 0.86))
        fig.text(0.01, 0.01, textwrap.fill(caption, 120), fontsize="small", va="bottom")

    paths = save_figure(fig, out_base, dpi=dpi)
    return paths


def _pm(diff) -> str:
    mean, std = diff
    return f"{mean:.4f} +- {std:.4f} m/s"


def fig3_caption(diff_opt, diff_manual=None, reference: str = "ground truth") -> str:
    """Caption of Fig. 3 in the paper's form; each diff is a :class:`SpeedDifference` or a
    (mean, std) pair; ``diff_manual`` is None for a body without a first manual guess."""
    if diff_manual is None:
        return (
            "Fig. 3: Smoothness of the velocity of the root segment tracked with the optimized "
            "skeleton in comparison to the ground-truth skeleton (this body has no first "
            f"manual guess). Absolute difference to {reference} over all recordings: "
            f"{_pm(diff_opt)} (optimized skeleton)."
        )
    return (
        "Fig. 3: Smoothness of the velocity of the root segment tracked with the optimized "
        "skeleton in comparison to the ground-truth skeleton and the first manual guess. "
        f"Absolute differences to {reference} over all recordings: {_pm(diff_manual)} "
        f"(first manual guess), {_pm(diff_opt)} (optimized skeleton)."
    )


def fig4_caption(diff_opt, diff_first, reference: str = "ground truth") -> str:
    """Caption of Fig. 4 in the paper's form. ``diff_first``: the ground-truth skeleton
    started at the first frame (the paper's "First Guess" of Fig. 4); ``diff_opt``: the
    optimized skeleton from its optimized start frame."""
    return (
        "Fig. 4: Smoothness of the velocity of the root segment depending on the start "
        "frame: the optimized skeleton from its optimized start frame, and the ground-truth "
        "skeleton started at the first frame and at the manually chosen one. "
        f"Absolute differences to {reference} over all recordings: {_pm(diff_first)} "
        f"(started at the first frame), {_pm(diff_opt)} (optimized skeleton)."
    )
