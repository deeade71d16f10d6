"""Find optimizers by name: built-ins, entry points (group ``bonebench.optimizers``), or a
``module:Class`` path, so a plugin can live in another package."""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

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
        _BUILTIN[name] = cls
        return cls

    return wrap


def _load_builtins() -> None:
    from optimizers import random_search, skopt_gp, smac, tpe  # noqa: F401  (they register)


def available() -> list[str]:
    _load_builtins()
    names = set(_BUILTIN) | {ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)}
    return sorted(names)


def get_optimizer(name: str) -> type[Optimizer]:
    """The optimizer class for ``name``: a built-in, an entry point, or ``module:Class``."""
    _load_builtins()
    if name in _BUILTIN:
        return _BUILTIN[name]
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return _checked(ep.load(), name)
    if ":" in name:
        module, _, attr = name.partition(":")
        try:
            cls = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise OptimizerError(f"cannot load optimizer {name!r}: {exc}") from None
        return _checked(cls, name)
    raise OptimizerError(f"unknown optimizer {name!r}; known: {', '.join(available())}")


def _checked(cls, name):
    if not (isinstance(cls, type) and issubclass(cls, Optimizer)):
        raise OptimizerError(f"{name!r} is not a bonebench Optimizer subclass")
    return cls
