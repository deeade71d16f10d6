"""The viewer: a tracked recording as one self-contained HTML page that plays it in 3-D
(``bonebench view RESULT --out view.html``).

The page shows, frame by frame, the observations coloured by the marker identity the
tracker gave them (unlabelled ones grey) and the skeleton's bones in the tracked pose with
their muscle cylinders (radius = the segment's width); a frame slider, play/pause, the
frame number and time. Its data are embedded as JSON in millimetres rounded to integers;
a recording longer than ``max_frames`` is shown every k-th frame, and the page says so.
The page loads nothing (no network, no library): the drawing is its own few lines of
JavaScript on a ``<canvas>`` (:mod:`tracker.io.view_page`).

RESULT is what ``bonebench track --save`` writes (``save_result``): root, quaternions and
identities per frame and a JSON summary naming the recording, the template (and its file,
when it came from one) and the skeleton's bone parameters B. :func:`write_frame_view` makes
the same page for one stored :class:`~tracker.io.frame_view.FrameView` (the report's
still), and :func:`screenshot` photographs a page with headless Chromium when it is
installed.
"""

from __future__ import annotations

import colorsys
import html
import json
import math
import os
import re
import shutil
import signal
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bonebench.errors import BonebenchError
from tracker.body.kinematics import forward_kinematics
from tracker.body.template import load_template
from tracker.io.recording import read_recording
from tracker.io.view_page import PAGE

__all__ = [
    "CHROMIUM_HINT",
    "MAX_FRAMES",
    "SavedResult",
    "ViewError",
    "check_page",
    "find_chromium",
    "identity_colours",
    "read_result",
    "render",
    "result_skeleton",
    "screenshot",
    "write_frame_view",
    "write_view",
]

MAX_FRAMES = 2000  # frames embedded at most; longer recordings are subsampled
MM = 1000.0
# Colours the page draws with (markers' colours: identity_colours).
STYLE = {
    "background": "#ffffff",
    "floor": "#e6e6e6",
    "bone": "#303030",
    "muscle_fill": "rgba(224, 128, 32, 0.10)",
    "muscle_line": "rgba(200, 100, 20, 0.55)",
    "unlabeled": "#a0a0a0",
    "outline": "rgba(0, 0, 0, 0.45)",
}
CHROMIUM_HINT = "Chromium is not installed (Debian: apt-get install chromium)"
_CHROMIUMS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
_RESULT_KEYS = ("root", "quaternions", "identities", "summary")


class ViewError(BonebenchError, ValueError):
    """A result the viewer cannot show (a missing or foreign file, a recording that does
    not match it), or a page a browser could not draw; the message names the file."""


@dataclass(frozen=True, eq=False)
class SavedResult:
    """A result file as ``bonebench track --save`` wrote it."""

    path: Path
    summary: dict
    root: np.ndarray  # (T, 3)
    quaternions: np.ndarray  # (T, n_bodies, 4)
    identities: np.ndarray  # (N,) marker id per observation, -1 unlabelled

    @property
    def start_frame(self) -> int:
        return int(self.summary.get("start_frame") or 0)


def read_result(path) -> SavedResult:
    """Read a result ``.npz`` (``tracker.tracking.track.save_result``); errors name it."""
    path = Path(path)
    if not path.is_file():
        raise ViewError(f"{path}: no such result file (bonebench track --save writes one)")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files if k in _RESULT_KEYS}
        summary = json.loads(str(data["summary"])) if "summary" in data else None
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise ViewError(f"{path}: not a readable bonebench result (.npz): {exc}") from None
    missing = [k for k in _RESULT_KEYS if k not in data]
    if missing or not isinstance(summary, dict):
        raise ViewError(f"{path}: not a bonebench result (bonebench track --save), missing "
                        f"{', '.join(missing) or 'its summary'}")  # fmt: skip
    root, quats = data["root"], data["quaternions"]
    if root.ndim != 2 or root.shape[1] != 3 or quats.ndim != 3 or len(quats) != len(root):
        raise ViewError(f"{path}: root {root.shape} and quaternions {quats.shape} do not "
                        "make per-frame configurations")  # fmt: skip
    return SavedResult(path, summary, root, quats, data["identities"].astype(np.int64))


def result_skeleton(saved: SavedResult):
    """The skeleton a result was tracked with: its template (the file it came from, else
    the built-in name) with the bone parameters its summary holds."""
    s, where = saved.summary, saved.path
    template = load_template(s.get("template_path") or s.get("template") or "")
    params = s.get("parameters")
    if not isinstance(params, dict):
        raise ViewError(f"{where}: the result holds no bone parameters (saved by an older "
                        "bonebench track); track again with --save")  # fmt: skip
    missing = [n for n in template.parameter_names if n not in params]
    if missing:
        raise ViewError(f"{where}: bone parameters do not match template {template.name!r}: "
                        f"missing {', '.join(missing)}")  # fmt: skip
    if saved.quaternions.shape[1] != template.n_bodies:
        raise ViewError(f"{where}: tracked with {saved.quaternions.shape[1]} rotating bodies; "
                        f"template {template.name!r} has {template.n_bodies}")  # fmt: skip
    return template.skeleton([params[n] for n in template.parameter_names])


def write_view(result, out=None, *, recording=None, max_frames: int = MAX_FRAMES) -> Path:
    """Write the viewer page of result file ``result`` (default ``<result>.html`` beside
    it). ``recording`` overrides the recording path the result names (a moved file).
    Returns the page's path."""
    saved = read_result(result)
    if max_frames < 1:
        raise ViewError(f"--max-frames {max_frames}: at least 1")
    rec_path = recording or saved.summary.get("recording")
    if not rec_path:
        raise ViewError(f"{saved.path}: names no recording; give it with --recording")
    if not Path(rec_path).is_file():
        hint = "" if recording else " (moved? give its new path with --recording)"
        raise ViewError(f"{rec_path}: no such recording file, tracked in {saved.path}{hint}")
    rec = read_recording(rec_path)
    if rec.n_frames != len(saved.root) or rec.n_points != len(saved.identities):
        raise ViewError(
            f"{rec_path}: {rec.n_frames} frames and {rec.n_points} observations, but "
            f"{saved.path} tracked {len(saved.root)} frames and {len(saved.identities)} "
            "observations: not the recording this result was tracked on"
        )
    if rec.n_frames == 0:
        raise ViewError(f"{rec_path}: the recording has no frames")
    skeleton = result_skeleton(saved)
    stride = max(1, math.ceil(rec.n_frames / max_frames))
    frames = np.arange(0, rec.n_frames, stride)
    rows = np.concatenate([np.arange(rec.offsets[t], rec.offsets[t + 1]) for t in frames]
                          or [np.zeros(0, dtype=np.int64)])  # fmt: skip
    root, quats = saved.root[frames], saved.quaternions[frames]
    tracked = np.all(np.isfinite(root), axis=1) & np.all(np.isfinite(quats), axis=(1, 2))
    bones = forward_kinematics(skeleton, root[tracked], quats[tracked])
    data = _payload(
        rate=rec.rate, n_frames=rec.n_frames, frames=frames, stride=stride,
        start_frame=saved.start_frame, points=rec.points[rows], counts=rec.counts()[frames],
        ids=saved.identities[rows], tracked=tracked, starts=bones.start, ends=bones.end,
        widths=skeleton.widths,
    )  # fmt: skip
    s = saved.summary
    name = rec.name or Path(rec_path).stem
    about = (f"{rec.n_frames} frames at {rec.rate:g} Hz ({rec.duration:.2f} s), tracked with "
             f"template {skeleton.template.name} from frame {saved.start_frame}")  # fmt: skip
    if isinstance(s.get("loss"), (int, float)):
        about += f"; loss {s['loss']:.5g} ({s.get('objective', '')})"
    n_ids = len(np.unique(saved.identities[saved.identities >= 0]))
    notes = [f"<b>{html.escape(name)}</b>: {html.escape(about)}; {n_ids} marker identities."]
    if stride > 1:
        notes.append(f"Subsampled: every {_ordinal(stride)} frame is shown, {len(frames)} of "
                     f"{rec.n_frames} frames (--max-frames {max_frames}).")  # fmt: skip
    out = Path(out) if out is not None else saved.path.with_suffix(".html")
    return _write(out, f"bonebench view: {name}", notes, data)


def write_frame_view(view, out, note: str = "") -> Path:
    """The viewer page of one stored :class:`~tracker.io.frame_view.FrameView` (its frame
    only), e.g. for a still in a report. Without stored identities, every labelled
    observation gets the first colour."""
    ids = view.identities if view.identities is not None else np.where(view.free, -1, 0)
    tracked = bool(view.tracked and view.bones is not None)
    starts = ends = np.zeros((0, 0, 3))
    widths = np.zeros(0)
    if tracked:
        starts, ends = np.asarray(view.bones[0])[None], np.asarray(view.bones[1])[None]
        widths = np.asarray(view.bones[2])
    data = _payload(
        rate=view.rate, n_frames=view.n_frames, frames=np.array([view.frame]), stride=1,
        start_frame=view.start_frame, points=np.asarray(view.points),
        counts=np.array([len(view.points)]), ids=np.asarray(ids), tracked=np.array([tracked]),
        starts=starts, ends=ends, widths=widths,
    )  # fmt: skip
    about = f"frame {view.frame} of {view.n_frames}, t = {view.frame / view.rate:.3f} s"
    about += f"; {note}" if note else ""
    notes = [f"<b>{html.escape(view.name)}</b>: {html.escape(about)}."]
    return _write(Path(out), f"bonebench view: {view.name}, frame {view.frame}", notes, data)


def identity_colours(n: int) -> list[str]:
    """``n`` distinct saturated colours (``#rrggbb``), one per marker identity: hues a
    golden angle apart, lightness in three steps; none is grey like the unlabelled."""
    out = []
    for i in range(n):
        r, g, b = colorsys.hls_to_rgb((i * 0.381966) % 1.0, (0.38, 0.5, 0.62)[i % 3], 0.85)
        out.append("#" + "".join(f"{round(255 * c):02x}" for c in (r, g, b)))
    return out


def _mm(a) -> list[int]:
    return np.rint(np.asarray(a, dtype=np.float64) * MM).astype(np.int64).ravel().tolist()


def _payload(*, rate, n_frames, frames, stride, start_frame, points, counts, ids, tracked,
             starts, ends, widths) -> dict:  # fmt: skip
    """The page's JSON: shown frames' observations (mm) with counts and identities, the
    tracked frames' bones (start, end per segment, mm), widths, and the camera's scene:
    the whole recording's centre and radius (for a fixed camera) and the body's reach
    from its centre in a typical frame (for the camera that follows it, the default)."""
    tracked = np.asarray(tracked, dtype=bool)
    joints = np.concatenate([starts.reshape(-1, 3), ends.reshape(-1, 3)])
    wmax = float(np.max(widths)) if len(widths) else 0.0
    parts = [joints] if len(joints) else []
    if len(points):
        parts += [np.percentile(points, [1, 99], axis=0)]
    every = np.concatenate(parts) if parts else np.zeros((1, 3))
    lo, hi = every.min(axis=0) - wmax, every.max(axis=0) + wmax
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.1)
    if len(starts):  # how far the body reaches from its centre, over the tracked frames
        both = np.concatenate([starts, ends], axis=1)
        spread = np.linalg.norm(both - both.mean(axis=1, keepdims=True), axis=2)
        body = float(np.median(spread.max(axis=1))) + wmax
    else:  # most of the observations around their mean, per frame
        split = np.split(points, np.cumsum(counts)[:-1])
        reach = [np.percentile(np.linalg.norm(p - p.mean(axis=0), axis=1), 90)
                 for p in split if len(p)]  # fmt: skip
        body = float(np.median(reach)) if reach else radius
    body = min(max(body, 0.1), radius)
    shown = [int(f) for f in frames]
    first = np.flatnonzero(tracked & (np.asarray(frames) >= start_frame))
    n_ids = int(np.max(ids)) + 1 if len(ids) and np.max(ids) >= 0 else 0
    bones = np.stack([starts, ends], axis=2) if len(starts) else np.zeros(0)
    return {
        "rate": float(rate),
        "n_frames": int(n_frames),
        "frames": shown,
        "stride": int(stride),
        "start_frame": int(start_frame),
        "initial": int(first[0]) if len(first) else 0,
        "counts": [int(c) for c in counts],
        "points": _mm(points),
        "ids": [int(i) for i in ids],
        "tracked": [int(t) for t in tracked],
        "bones": _mm(bones),
        "widths": _mm(widths),
        "colours": identity_colours(n_ids),
        "style": STYLE,
        "scene": {
            "centre": _mm((lo + hi) / 2),
            "radius": radius * MM,
            "body_radius": body * MM,
            "floor": bool(every.min(axis=0)[2] > -0.1),  # the data stand on (or above) z = 0
            "follow": True,
        },
    }


def _ordinal(k: int) -> str:
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _write(out: Path, title: str, notes: list[str], data: dict) -> Path:
    legend = (
        "Markers coloured by tracked identity, unlabelled observations "
        f"<span class='key' style='background:{STYLE['unlabeled']}'></span> grey; bones dark, "
        "their muscle cylinders (radius = the segment's width) orange. Drag to rotate, wheel "
        "to zoom, double-click to reset; space plays, the arrow keys step; #frame=N in the "
        "address opens frame N."
    )
    info = "".join(f"<p>{n}</p>" for n in [*notes, legend])
    text = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    page = PAGE.replace("__TITLE__", html.escape(title)).replace("__INFO__", info)
    page = page.replace("__DATA__", text)  # last: the data may hold the other placeholders
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out


# ----- a headless browser ---------------------------------------------------------------
def find_chromium() -> str | None:
    """The path of a Chromium (or Chrome) executable on PATH, or None."""
    return next((p for p in map(shutil.which, _CHROMIUMS) if p), None)


def _chromium(page, args: list[str], timeout: float) -> str:
    """Run headless Chromium on ``page`` with ``args``; its stdout. Its own process group,
    killed whole on a timeout; a throw-away profile, so runs may overlap."""
    exe = find_chromium()
    if exe is None:
        raise ViewError(f"{page}: cannot render the page: {CHROMIUM_HINT}")
    with tempfile.TemporaryDirectory(prefix="bonebench-chromium-") as profile:
        cmd = [exe, "--headless", "--disable-gpu", "--no-sandbox", "--hide-scrollbars",
               "--mute-audio", "--no-first-run", f"--user-data-dir={profile}", *args,
               Path(page).resolve().as_uri()]  # fmt: skip
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)  # fmt: skip
        try:
            stdout, stderr = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            raise ViewError(f"{page}: Chromium did not finish in {timeout:g} s") from None
    if proc.returncode != 0:
        tail = stderr.strip().splitlines()[-1:] or ["no message"]
        raise ViewError(f"{page}: Chromium failed ({proc.returncode}): {tail[0]}")
    return stdout


def _drawn(page, dom: str) -> dict[str, str]:
    """What the page reported on ``<html>`` in Chromium's DOM; a :class:`ViewError` if it
    raised a JavaScript error or drew nothing."""
    start = dom.find("<html")
    tag = dom[start : dom.find(">", start) + 1] if start >= 0 else ""
    attrs = {k: html.unescape(v) for k, v in re.findall(r'data-([a-z]+)="([^"]*)"', tag)}
    if "error" in attrs:
        raise ViewError(f"{page}: the page failed in Chromium: {attrs['error']}")
    if "drawn" not in attrs:
        raise ViewError(f"{page}: the page drew nothing in Chromium")
    return attrs


def render(page, out=None, size: tuple[int, int] = (1000, 700), timeout: float = 60.0):
    """Load ``page`` in headless Chromium (one start, a second or two) at ``size`` (width,
    height), with a screenshot into the PNG ``out`` if given, and return what the page
    reported on ``<html>``: ``drawn`` (the frame), ``markers``, ``bones`` (how many it
    drew). A :class:`ViewError` when Chromium is missing (:data:`CHROMIUM_HINT`) or fails,
    or the page raised a JavaScript error or drew nothing."""
    args = ["--dump-dom", f"--window-size={size[0]},{size[1]}"]
    if out is not None:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.unlink(missing_ok=True)
        args.append(f"--screenshot={out.resolve()}")
    attrs = _drawn(page, _chromium(page, args, timeout))
    if out is not None and (not out.is_file() or out.stat().st_size == 0):
        raise ViewError(f"{page}: Chromium wrote no screenshot {out}")
    return attrs


def check_page(page, timeout: float = 60.0) -> dict[str, str]:
    """:func:`render` without a screenshot: what ``page`` drew, or a :class:`ViewError`."""
    return render(page, timeout=timeout)


def screenshot(page, out, size: tuple[int, int] = (1000, 700), timeout: float = 60.0) -> Path:
    """:func:`render` into the PNG ``out``; returns its path."""
    render(page, out, size, timeout)
    return Path(out)
