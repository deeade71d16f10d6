"""What a run records about where it ran: host, Python, package versions, commit."""

from __future__ import annotations

import os
import platform
import socket
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

__all__ = ["environment", "package_versions"]

PACKAGES = ("bonebench", "numpy", "scipy", "ConfigSpace", "smac", "hyperopt",
            "scikit-optimize", "scikit-learn", "numba", "dask", "distributed", "ezc3d")  # fmt: skip


def _commit() -> dict:
    root = Path(__file__).resolve().parents[1]
    try:
        git = {"cwd": root, "capture_output": True, "text": True, "timeout": 10}
        head = subprocess.run(["git", "rev-parse", "HEAD"], check=True, **git).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "-uno"], **git).stdout
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": head, "dirty": bool(dirty.strip())}


def package_versions(names) -> dict[str, str | None]:
    """The installed version of each distribution in ``names`` (None if absent)."""
    versions = {}
    for p in names:
        try:
            versions[p] = version(p)
        except PackageNotFoundError:
            versions[p] = None
    return versions


def environment(extra=()) -> dict:
    """Where and with what this process runs; ``extra``: packages recorded beside
    :data:`PACKAGES` (a plugin optimizer's library, say)."""
    return {
        "host": socket.gethostname(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "packages": package_versions(dict.fromkeys([*PACKAGES, *extra])),
        **_commit(),
    }
