"""Block registry: configs name blocks by registry name, never by import path.

>>> @register("step", kind="signal")
... class Step(Block): ...

Duplicate names are refused; an unknown name gets "did you mean …" from :mod:`difflib`.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from typing import TypeVar

from .errors import RegistryError

__all__ = ["KINDS", "lookup", "names", "register", "suggest"]

#: The block families, i.e. the loop slots a block can fill.
KINDS = (
    "signal",        # open-loop signals: reference r(t), disturbances d(t)
    "lti",           # plant, controller, filters
    "delay",         # tau(t)
    "noise",         # measurement noise sigma(t)
    "nonlinearity",  # saturation, ...
    "compensator",   # DOB, Smith predictors, CDOB (later issues)
)

_REGISTRY: dict[str, dict[str, type]] = {k: {} for k in KINDS}

T = TypeVar("T", bound=type)


def register(name: str, *, kind: str) -> Callable[[T], T]:
    """Class decorator that registers a block class under ``name`` in family ``kind``."""
    if kind not in _REGISTRY:
        raise RegistryError(f"unknown block family {kind!r}; expected one of {', '.join(KINDS)}")

    def deco(cls: T) -> T:
        table = _REGISTRY[kind]
        if name in table and table[name] is not cls:
            raise RegistryError(f"duplicate {kind} block name {name!r} "
                                f"({table[name].__module__}.{table[name].__qualname__})")
        table[name] = cls
        cls.registry_name = name  # type: ignore[attr-defined]
        cls.registry_kind = kind  # type: ignore[attr-defined]
        return cls

    return deco


def suggest(word: str, choices) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest choice, or an empty string."""
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def lookup(kind: str, name: str) -> type:
    """Return the block class registered as ``name`` in family ``kind``."""
    _load_builtin_blocks()
    table = _REGISTRY[kind]
    try:
        return table[name]
    except KeyError:
        known = ", ".join(sorted(table)) or "(none)"
        raise RegistryError(f"unknown {kind} block {name!r}{suggest(name, table)} "
                            f"(known: {known})") from None


def names(kind: str | None = None) -> dict[str, dict[str, type]] | dict[str, type]:
    """All registered blocks, by family (or one family's table)."""
    _load_builtin_blocks()
    if kind is None:
        return {k: dict(v) for k, v in _REGISTRY.items()}
    return dict(_REGISTRY[kind])


def _load_builtin_blocks() -> None:
    # Importing the package registers the built-in blocks (decorators run at import time).
    from . import blocks  # noqa: F401
