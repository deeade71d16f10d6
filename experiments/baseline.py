"""Another revision's tracker beside today's, in one process (``bench tracker --baseline``).

This machine's speed drifts by up to 2x within minutes, so two benchmark runs one after
the other do not give the ratio of two versions' speeds. Tracking each (recording,
skeleton) with both, one right after the other and alternating which goes first, does.
The other revision's ``tracker`` package is exported with ``git archive`` into
``results/.baseline/<commit>/`` and renamed ``tracker_<commit>`` (every ``tracker.``
module reference in its sources), so that both import side by side; its numba cache
stays there, so a second run does not compile again. Its ``track`` must accept today's
``track(recording, skeleton)`` call.
"""

from __future__ import annotations

import importlib
import io
import re
import subprocess
import sys
import tarfile
from pathlib import Path

__all__ = ["baseline_track", "rename_package"]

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


def baseline_track(rev: str, cache: Path | None = None):
    """(commit, ``track``) of revision ``rev``'s tracker, imported as ``tracker_<commit>``."""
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
    if str(home) not in sys.path:
        sys.path.insert(0, str(home))
    return commit, importlib.import_module(f"{name}.tracking.track").track
