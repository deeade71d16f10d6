"""A surrogate of the skeleton benchmark, trained on real evaluations (in the manner of the
surrogate benchmarks of HPOBench and YAHPO Gym), so that an optimizer study of many seeds
runs in minutes instead of hours.

A :class:`SurrogateModel` holds, per run set of a study (a body and objective), a random
forest of (configuration, recording) -> log loss, each recording's cost in frames (a
recording without a start frame in the space always costs the same frames), the search
space and the recordings; ``bonebench surrogate build`` makes one from a results folder
(:mod:`runner.surrogate`). :class:`SurrogateBenchmark` serves one set of it behind
the :class:`~benchmarks.base.Benchmark` interface: same space, same instances (so SMAC
races on recordings as on the real benchmark), same cost unit, a loss in milliseconds.

Why a random forest (scikit-learn's; settings and the alternatives measured in
:mod:`runner.surrogate`): the loss jumps where the tracker loses or mislabels a
limb, which trees follow and a smooth GP would blur; it needs no scaling, trains on
thousands of evaluations in seconds, answers in milliseconds, and is deterministic for a
seed. Its flaws: it is piecewise constant, so the surrogate's landscape has plateaus the
real one does not, and it is the model family of SMAC's own surrogate, which may favour
SMAC (``faithfulness`` in each set measures what it keeps of the real ranking).
Features are log(value / template value), so that a factor means the same for every bone,
and one indicator per recording. A model file is a pickle: load only files you made.
"""

from __future__ import annotations

import hashlib
import io
import math
import pickle
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ConfigSpace import ConfigurationSpace, Integer

from benchmarks.base import Benchmark, ConfigurationError, Evaluation

__all__ = ["FORMAT", "SetSurrogate", "SurrogateBenchmark", "SurrogateModel", "load_surrogate"]

FORMAT = 1  # of the model file


@dataclass
class SetSurrogate:
    """The surrogate of one run set: ``regressor`` maps :meth:`features` to log loss."""

    name: str  # the run set's name in the study, e.g. "sheep"
    source: dict  # what it models: the set's benchmark, dataset, profile, objective, identity
    space_json: str  # the configuration space (ConfigSpace's JSON)
    defaults: dict[str, float]  # each parameter's template value (the features' unit)
    instances: tuple[str, ...]
    costs: dict[str, float]  # frames of one evaluation on each recording
    regressor: object  # a fitted scikit-learn regressor
    n_train: int
    faithfulness: dict = field(default_factory=dict)  # on held-out runs, if any were

    def space(self) -> ConfigurationSpace:
        return ConfigurationSpace.from_json(io.StringIO(self.space_json))

    def features(self, configs: list[dict], instances: list[str]) -> np.ndarray:
        """One row per (configuration, recording): log(value / default) of every parameter
        in the space's order, then an indicator per recording."""
        names = list(self.defaults)
        logs = np.log([[c[n] / self.defaults[n] for n in names] for c in configs])
        onehot = np.array([[float(i == k) for k in self.instances] for i in instances])
        return np.hstack([logs.reshape(len(configs), len(names)), onehot.reshape(len(configs), -1)])

    def predict(self, configs: list[dict], instances: list[str]) -> np.ndarray:
        """Predicted losses of the pairs."""
        return np.exp(self.regressor.predict(self.features(configs, instances)))


@dataclass
class SurrogateModel:
    """Every set's surrogate, and where they were learned from."""

    sets: dict[str, SetSurrogate]
    built_from: str  # the results folder
    format: int = FORMAT

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(pickle.dumps(self, protocol=5))
        return path


def load_surrogate(path: str | Path) -> SurrogateModel:
    """A model file written by :meth:`SurrogateModel.save`; a clear error naming the file
    for anything else."""
    path = Path(path)
    try:
        model = pickle.loads(path.read_bytes())
    except FileNotFoundError:
        raise ConfigurationError(
            f"{path}: no such surrogate model file; make one with "
            "bonebench surrogate build RESULTS --out FILE"
        ) from None
    except Exception as exc:
        raise ConfigurationError(f"{path}: not a surrogate model file ({exc})") from None
    if not isinstance(model, SurrogateModel) or model.format != FORMAT:
        raise ConfigurationError(f"{path}: not a surrogate model file of format {FORMAT}")
    return model


class SurrogateBenchmark(Benchmark):
    """``SurrogateBenchmark("model.pkl", set="sheep")``: the surrogate of one run set; in a
    study file ``benchmark = "surrogate"`` with ``benchmark_options = {model = "...", set =
    "sheep"}``. Deterministic: a configuration always gets the same loss."""

    name = "surrogate"
    version = "1"

    def __init__(self, model: str | Path | SurrogateModel, set: str):  # noqa: A002
        if isinstance(model, SurrogateModel):
            self.model, self.path, digest = model, None, None
        else:
            self.path = Path(model)
            self.model = load_surrogate(self.path)
            digest = hashlib.sha256(self.path.read_bytes()).hexdigest()
        if set not in self.model.sets:
            raise ConfigurationError(f"{self.path or 'surrogate'}: no set {set!r}; it has "
                                     f"{sorted(self.model.sets)}")  # fmt: skip
        self.set = self.model.sets[set]
        self.model_sha256 = digest
        self.name = f"surrogate-{set}"

    @property
    def instances(self):
        return self.set.instances

    def _space(self):
        return self.set.space()

    def _fidelity_space(self):
        """``instances``: how many of the recordings (the first ones), so that the
        multi-fidelity optimizers run on the surrogate too (``fidelity = "instances"``)."""
        n = len(self.set.instances)
        if n < 2:
            return ConfigurationSpace()
        return ConfigurationSpace(space=[Integer("instances", (1, n), default=n)])

    def _evaluate(self, values, instance, seed):
        loss = float(self.set.predict([values], [instance])[0])
        if not math.isfinite(loss):
            raise ConfigurationError(f"{self.name}: the model predicts {loss} for {values}")
        return Evaluation(loss, self.set.costs[instance], {"surrogate": True})

    def _nominal_cost(self, config, instance, fidelity):
        return self.set.costs[instance]

    @property
    def meta(self):
        return {**super().meta, "surrogate_of": self.set.source, "model_sha256": self.model_sha256,
                "trained_on": self.set.n_train}  # fmt: skip
