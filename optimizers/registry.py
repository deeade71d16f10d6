"""Find optimizers by name: built-ins, entry points (group ``bonebench.optimizers``), or a
``module:Class`` path, so a plugin can live in another package."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

from bonebench.plugins import checked, load_class
from optimizers.base import Optimizer, OptimizerError

__all__ = ["available", "get_optimizer", "register"]

ENTRY_POINT_GROUP = "bonebench.optimizers"
_BUILTIN: dict[str, type[Optimizer]] = {}


def register(name: str):
    """Class decorator: make ``name`` find the class. A second class under one name is an
    error, not a silent replacement."""

    def wrap(cls):
        if name in _BUILTIN and _BUILTIN[name] is not cls:
            raise OptimizerError(f"optimizer name {name!r} is taken by {_BUILTIN[name].__name__}")
        home = BUILTIN_MODULES.get(name)
        if home is not None and cls.__module__ != home:
            raise OptimizerError(f"optimizer name {name!r} is taken by a built-in ({home})")
        _BUILTIN[name] = cls
        return cls

    return wrap


# Built-in names and the module that registers each: a run imports only its optimizer's
# library (importing all of them costs about 2.5 s per run).
BUILTIN_MODULES = {
    "random": "optimizers.random_search",
    "tpe": "optimizers.tpe",
    "skopt-gp": "optimizers.skopt_gp",
    "skopt-gp-lcb": "optimizers.skopt_gp",
    "smac": "optimizers.smac",
    "smac-ucb": "optimizers.smac",
    "spearmint": "optimizers.spearmint",
    "spearmint-ucb": "optimizers.spearmint",
    "hyperband": "optimizers.smac_hyperband",
    "smac-mf": "optimizers.smac_hyperband",
    "dehb": "optimizers.differential_hyperband",
}


def available() -> list[str]:
    names = set(_BUILTIN) | set(BUILTIN_MODULES)
    names |= {ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)}
    return sorted(names)


def get_optimizer(name: str) -> type[Optimizer]:
    """The optimizer class for ``name``: a built-in, an entry point, or ``module:Class``."""
    if name in BUILTIN_MODULES and name not in _BUILTIN:
        importlib.import_module(BUILTIN_MODULES[name])
    if name in _BUILTIN:
        return _BUILTIN[name]
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return checked(ep.load(), Optimizer, OptimizerError, name)
    if ":" in name:
        return load_class(name, Optimizer, OptimizerError)
    raise OptimizerError(f"unknown optimizer {name!r}; known: {', '.join(available())}")
