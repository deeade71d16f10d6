"""A run's benchmark signature (:mod:`benchmarks.signature`), computed once per study
invocation and benchmark rather than once per run: the first run of a set to need it
computes it under a lock and files it in ``<results>/signatures/<digest>.json``, keyed by
the objective (``runner.losses.benchmark_key`` with the objective's identity) and the
invocation's session; the set's other runs of that session read it. A later invocation
computes it again: what it is for is telling whether the function changed since, so a
signature is never trusted across sessions (within one, code and files stay put)."""

from __future__ import annotations

import fcntl
import hashlib
import json
from pathlib import Path

from runner.jsonfile import write_json
from runner.losses import benchmark_key
from runner.study import RunSpec

__all__ = ["FOLDER", "run_signature"]

FOLDER = "signatures"


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def run_signature(spec: RunSpec, root: Path, bench, identity: dict, session: str | None) -> dict:
    """The signature of ``bench`` (the benchmark of ``spec`` with the objective
    ``identity``): this session's, if a run computed it already, else computed now. No
    session: computed now, whatever is filed."""
    from benchmarks.signature import signature

    key = benchmark_key(spec, identity)
    folder = Path(root) / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{hashlib.sha256(key.encode()).hexdigest()[:24]}.json"
    with open(path.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # the set's other runs wait, then read it
        filed = _read(path)
        if session is not None and filed and (filed["key"], filed["session"]) == (key, session):
            return filed["signature"]
        sig = signature(bench)
        write_json(path, {"key": key, "session": session, "signature": sig})
    return sig
