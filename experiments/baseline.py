"""Another revision's tracker beside today's (``bench tracker --baseline``).

This machine's speed drifts by up to 2x within minutes, so two benchmark runs one after
the other do not give the ratio of two versions' speeds. Tracking each (recording,
skeleton) with both, one right after the other and alternating which goes first, does.
The other revision's ``tracker`` package is exported with ``git archive`` into
``results/.baseline/<commit>/`` and renamed ``tracker_<commit>`` (every ``tracker.``
module reference in its sources), so that both import side by side; its numba cache
stays there, so a second run does not compile again. Its ``track`` must accept today's
``track(recording, skeleton)`` call.

For speed, the baseline tracks in a process of its own (:class:`BaselineProcess`), not
beside today's tracker in one process. There, whichever copy's kernels are called second
are slower: numba's dispatcher finds an argument's type through a process-wide cache keyed
by a fingerprint of the value, and a namedtuple's fingerprint holds its class's name and
fields but not its module (numba's ``_typeof.c``). The two copies' records (``MarkerState``
and the others, one class in each package) share fingerprints, the cache answers with the
first copy's types, and every call of the second copy's kernels misses its compiled
versions and types its arguments again in Python (20 times the function calls of a
track). Measured with today's tracker as its own baseline (HEAD, 10 male study tracks in
one process, today's called first): the baseline took 1.19x today's CPU time, 1.77x in
the start fits; called first instead, the baseline made the 9,655 function calls per
three tracks and today's the 203,863 (cProfile). :func:`baseline_track` (one process)
still serves to compare outputs.
"""

from __future__ import annotations

import importlib
import io
import multiprocessing
import re
import subprocess
import sys
import tarfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

__all__ = ["BaselineProcess", "BaselineResult", "baseline_track", "rename_package"]

ROOT = Path(__file__).resolve().parent.parent


def rename_package(source: str, old: str, new: str) -> str:
    """``source`` with every reference to package ``old`` (``import old``, ``from old``,
    ``old.module``) made a reference to ``new``; names that merely contain ``old``
    (``old_thing``, ``my_old``) are left alone."""
    return re.sub(rf"(?<![\w.]){re.escape(old)}(?=\.|\s+import\b|\s*$)", new, source,
                  flags=re.MULTILINE)  # fmt: skip


def _commit(rev: str) -> str:
    out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", f"{rev}^{{commit}}"],
                         capture_output=True, text=True)  # fmt: skip
    if out.returncode != 0:
        raise ValueError(f"--baseline {rev!r}: not a commit of {ROOT} ({out.stderr.strip()})")
    return out.stdout.strip()


def _export(rev: str, cache: Path | None = None) -> tuple[str, Path]:
    """(commit, folder holding ``tracker_<commit>``) of revision ``rev``, exported once."""
    commit = _commit(rev)[:12]
    name = f"tracker_{commit}"
    home = Path(cache or ROOT / "results" / ".baseline") / commit
    package = home / name
    if not (package / "__init__.py").exists():
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "tracker"],
                             capture_output=True, check=True).stdout  # fmt: skip
        staging = home / "staging"
        with tarfile.open(fileobj=io.BytesIO(tar)) as archive:
            archive.extractall(staging, filter="data")
        for path in (staging / "tracker").rglob("*.py"):
            path.write_text(rename_package(path.read_text(), "tracker", name))
        (staging / "tracker").rename(package)
        staging.rmdir()
    return commit, home


def _import_track(commit: str, home: Path):
    if str(home) not in sys.path:
        sys.path.insert(0, str(home))
    return importlib.import_module(f"tracker_{commit}.tracking.track").track


def baseline_track(rev: str, cache: Path | None = None):
    """(commit, ``track``) of revision ``rev``'s tracker, imported as ``tracker_<commit>``
    into this process (for outputs; for speed use :class:`BaselineProcess`)."""
    commit, home = _export(rev, cache)
    return commit, _import_track(commit, home)


@dataclass
class BaselineResult:
    """What the baseline process sends back of a track: enough to time and to compare."""

    cpu_time: float
    loss: float
    frames_tracked: int


_worker_track = None
_worker_objects: dict[int, object] = {}  # recordings and templates, sent once each


def _start_worker(commit: str, home: str) -> None:
    global _worker_track
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    _worker_track = _import_track(commit, Path(home))


def _track_in_worker(recording, template, lengths, widths) -> BaselineResult:
    from tracker.body.template import Skeleton

    for key, obj in (recording, template):
        if obj is not None:
            _worker_objects[key] = obj
    skeleton = Skeleton(_worker_objects[template[0]], lengths, widths)
    res = _worker_track(_worker_objects[recording[0]], skeleton)
    return BaselineResult(float(res.cpu_time), float(res.loss), int(res.frames_tracked))


class BaselineProcess:
    """Revision ``rev``'s tracker in a spawned process of its own (one BLAS thread), called
    like ``track(recording, skeleton)``; returns a :class:`BaselineResult` whose CPU time
    was measured there. One call at a time, so that it never runs beside today's. Each
    recording and each template is sent once and kept there, as this process keeps them
    for today's tracker: what they compute once (a recording's repeated points, a
    template's arrays) is then not charged to the baseline on every call, and a skeleton
    travels as its lengths and widths. Use as a context manager (the process ends with
    it)."""

    def __init__(self, rev: str, cache: Path | None = None):
        self.commit, home = _export(rev, cache)
        spawn = multiprocessing.get_context("spawn")
        self._pool = ProcessPoolExecutor(1, mp_context=spawn, initializer=_start_worker,
                                         initargs=(self.commit, str(home)))  # fmt: skip
        self._sent: dict[int, object] = {}  # id -> object, held so that the id stays its own

    def _once(self, obj) -> tuple[int, object]:
        """(key, obj) the first time obj is sent, (key, None) after."""
        key = id(obj)
        first = key not in self._sent
        self._sent[key] = obj
        return key, (obj if first else None)

    def __call__(self, recording, skeleton) -> BaselineResult:
        job = (self._once(recording), self._once(skeleton.template), skeleton.lengths,
               skeleton.widths)  # fmt: skip
        return self._pool.submit(_track_in_worker, *job).result()

    def close(self) -> None:
        self._pool.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
