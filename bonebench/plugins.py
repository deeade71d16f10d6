"""Load a plugin class from a ``module:Class`` path or an entry point, checked against its
base class: the one loader both registries (benchmarks, optimizers) use. Imports nothing
of the project, so every stage may use it."""

from __future__ import annotations

import importlib

__all__ = ["checked", "load_class"]


def load_class(path: str, base: type, error: type[Exception], name: str | None = None) -> type:
    """The class at ``path`` (``module:Class``), a subclass of ``base``, or ``error``."""
    name = path if name is None else name
    module, _, attr = path.partition(":")
    try:
        cls = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise error(f"cannot load {base.__name__.lower()} {name!r}: {exc}") from None
    return checked(cls, base, error, name)


def checked(cls, base: type, error: type[Exception], name: str) -> type:
    """``cls`` if it is a subclass of ``base``, else ``error`` naming ``name``."""
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise error(f"{name!r} is not a bonebench {base.__name__} subclass")
    return cls
