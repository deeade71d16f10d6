"""A benchmark's signature (bayesmark's idea): its loss at a few fixed configurations on
every instance. Two benchmarks with the same signature compute, as far as it can tell, the
same function; a changed tracker, recording or library shows up as a changed loss even
when nobody bumped the hand-kept ``version``.

The configurations are drawn from the benchmark's space with a fixed seed, independent of
any study's seeds: uniform points of the space's unit cube (numpy's PCG64, whose stream
numpy keeps stable), mapped through ConfigSpace onto the parameters; they are stored with
the losses, so a space that maps them elsewhere shows as changed configurations. Each is
evaluated once per instance.
"""

from __future__ import annotations

import math

import numpy as np
from ConfigSpace import (
    CategoricalHyperparameter,
    Configuration,
    Constant,
    OrdinalHyperparameter,
)

__all__ = ["CONFIGURATIONS", "SEED", "signature", "signature_changes", "signature_configurations"]

CONFIGURATIONS = 5
SEED = 20160516  # fixed: the signature must not depend on a study's seeds


def signature_configurations(bench, n: int = CONFIGURATIONS) -> list[dict]:
    """``n`` configurations of ``bench``'s space, the same on every call: points of the unit
    cube (a choice's coordinate picks its index), or, for a space with conditions or
    forbidden clauses, ConfigSpace's own sampler seeded with :data:`SEED`."""
    space = bench.configuration_space()
    if space.conditions or space.forbidden_clauses:
        space.seed(SEED)
        return [_plain(c) for c in space.sample_configuration(n)]
    cube = np.random.Generator(np.random.PCG64(SEED)).random((n, len(space)))
    for j, hp in enumerate(space.values()):
        if isinstance(hp, CategoricalHyperparameter | OrdinalHyperparameter | Constant):
            cube[:, j] = np.floor(cube[:, j] * hp.size)
    return [_plain(Configuration(space, vector=u)) for u in cube]


def _plain(config) -> dict:
    """A configuration as JSON keeps it: Python numbers and strings, not numpy's."""
    return {k: v.item() if isinstance(v, np.generic) else v for k, v in dict(config).items()}


def signature(bench) -> dict:
    """``{"seed", "configurations", "losses": {instance: [loss per configuration]}}``;
    an evaluation that raises or is not finite has the loss None."""
    configs = signature_configurations(bench)
    losses = {}
    for inst in bench.instances:
        losses[inst] = []
        for config in configs:
            try:
                loss = bench.evaluate(config, instance=inst, seed=SEED).loss
            except Exception:  # a crash is part of what the function is
                loss = None
            losses[inst].append(loss if loss is not None and math.isfinite(loss) else None)
    return {"seed": SEED, "configurations": configs, "losses": losses}


def signature_changes(old: dict, new: dict) -> list[str]:
    """What differs from ``old`` to ``new``, one line per value: a configuration, an
    instance, or a loss (configuration k on an instance); empty when they agree."""
    out = []
    if old.get("seed") != new.get("seed"):
        out.append(f"seed {old.get('seed')} -> {new.get('seed')}")
    if len(old["configurations"]) != len(new["configurations"]):
        out.append(f"{len(old['configurations'])} configurations -> {len(new['configurations'])}")
    for k, (a, b) in enumerate(zip(old["configurations"], new["configurations"], strict=False)):
        if a != b:
            out.append(f"configuration {k}: {a} -> {b}")
    if out:  # other points: their losses are not comparable
        return out
    gone = sorted(set(old["losses"]) - set(new["losses"]))
    added = sorted(set(new["losses"]) - set(old["losses"]))
    if gone or added:
        return [f"instances {sorted(old['losses'])} -> {sorted(new['losses'])}"]
    for inst, before in old["losses"].items():
        for k, (a, b) in enumerate(zip(before, new["losses"][inst], strict=True)):
            if a != b:
                out.append(f"configuration {k} on {inst}: loss {a!r} -> {b!r}")
    return out
