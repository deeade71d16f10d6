"""Validated losses, read only: what the traces and ``<results>/validation.jsonl`` know of a
(configuration, recording). The analysis asks here; :mod:`runner.validate` adds the
tracking of what is missing.

A loss is filed under its benchmark key: the run settings that define the objective and
the objective's identity (:mod:`runner.objective`: benchmark and simulator versions, a hash
of the recordings). After a version change or with other recordings the key differs, so
older entries of ``validation.jsonl`` are ignored (not deleted) and tracked again, and a
trace's losses count only when its ``run.json`` records the identity of today.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from runner.objective import objective_identity
from runner.study import RunSpec
from runner.trace import read_trace

__all__ = ["ValidatedLosses", "benchmark_key", "config_key", "record_losses"]


def benchmark_key(spec: RunSpec, identity: dict | None = None) -> str:
    """What makes two runs' objectives the same function (the optimizer and seed do not):
    the spec's fields of the objective and, given, the objective's identity."""
    fields = ("benchmark", "dataset", "profile", "data_seed", "objective", "start_frame",
              "recording", "benchmark_options")  # fmt: skip
    key = {f: getattr(spec, f) for f in fields}
    if identity is not None:
        key["identity"] = identity
    return json.dumps(key, sort_keys=True)


def config_key(config: dict) -> str:
    return json.dumps(config, sort_keys=True)


def record_losses(records: list[dict], instances) -> list[tuple[str, str, float, float]]:
    """(configuration key, recording, loss, cost) of every full-fidelity evaluation of one
    recording that a trace's ``records`` hold: a trial on one recording, each recording of
    a trial on all (``info["instances"]``), or a trial on the only one."""
    out = []
    for r in records:
        if r["status"] != "ok" or r.get("reduced"):  # a lower fidelity's loss: not Eq. 12's
            continue
        ck = config_key(r["config"])
        if r["instance"] is not None:
            out.append((ck, r["instance"], r["loss"], r["cost"]))
        elif "instances" in r["info"]:
            for name, per in r["info"]["instances"].items():
                out.append((ck, name, per["loss"], per["cost"]))
        elif len(instances) == 1:
            out.append((ck, instances[0], r["loss"], r["cost"]))
    return out


class ValidatedLosses:
    """``learn(spec, instances, records)`` from every trace, then ``loss(spec, config)``
    (mean over the set's recordings, Eq. 12) and ``losses(spec, config)`` (per recording)."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.cache_path = self.root / "validation.jsonl"
        self.known: dict[tuple[str, str, str], float] = {}  # (benchmark, config, instance)
        self.instances: dict[str, tuple[str, ...]] = {}
        self.specs: dict[str, RunSpec] = {}
        self._identities: dict[str, dict] = {}  # benchmark_key(spec) -> identity of today
        for r in read_trace(self.cache_path):
            self.known[(r["benchmark"], r["config_key"], r["instance"])] = r["loss"]

    def identity(self, spec: RunSpec) -> dict:
        """The objective's identity as the files and code are now (computed once)."""
        plain = benchmark_key(spec)
        if plain not in self._identities:
            self._identities[plain] = objective_identity(spec, self.root)
        return self._identities[plain]

    def key(self, spec: RunSpec) -> str:
        """The versioned benchmark key losses of ``spec`` are filed under."""
        return benchmark_key(spec, self.identity(spec))

    def learn(self, spec: RunSpec, instances, records: list[dict], made_with=None) -> None:
        """Per-recording losses that a run's trace holds already. ``made_with``: the
        identity in the run's ``run.json``; a trace made with another one (or none, before
        identities were recorded) teaches nothing. None: the records are of today's."""
        key = self.key(spec)
        self.instances[key] = tuple(instances)
        self.specs.setdefault(key, spec)
        for ck, instance, loss, _ in self.todays(spec, instances, records, made_with):
            self.known[(key, ck, instance)] = loss

    def todays(self, spec: RunSpec, instances, records: list[dict], made_with=None) -> list:
        """:func:`record_losses` of a run's ``records`` if they were made with today's
        objective (``made_with``, as in :meth:`learn`), else none."""
        if made_with is not None and made_with != self.identity(spec):
            return []
        return record_losses(records, instances)

    def losses(self, spec: RunSpec, config: dict) -> dict[str, float]:
        key, ck = self.key(spec), config_key(config)
        missing = [i for i in self.instances[key] if (key, ck, i) not in self.known]
        if missing:
            raise KeyError(f"{spec.set_name}: not validated on {missing}; validate first "
                           "(runner.validate.validate_results, or bonebench analyze)")  # fmt: skip
        return {i: self.known[(key, ck, i)] for i in self.instances[key]}

    def loss(self, spec: RunSpec, config: dict) -> float:
        return float(np.mean(list(self.losses(spec, config).values())))
