"""Registries: configs name blocks and figure kinds by registered name, never by import path.

>>> @register("step", kind="signal")
... class Step(Source): ...

A leaf: it knows no block and no figure. Blocks register themselves when ``delaycomp.blocks`` is
imported, figure kinds (with the model of their own options) when ``delaycomp.figures`` is; the
built-in ones are also declared in the entry-point groups ``delaycomp.blocks`` and
``delaycomp.figures``, which third-party packages use too, loaded on the first lookup.
Duplicate names are refused; an unknown name gets "did you mean …" from :mod:`difflib`.
"""

from __future__ import annotations

import difflib
import importlib.metadata
from collections.abc import Callable
from typing import TypeVar

from .errors import RegistryError

__all__ = [
    "BROKEN_PLUGINS",
    "ENTRY_POINT_GROUP",
    "FIGURE_ENTRY_POINT_GROUP",
    "KINDS",
    "figure_kind",
    "figure_kind_summary",
    "figure_kinds",
    "load_plugins",
    "lookup",
    "names",
    "register",
    "register_figure_kind",
    "suggest",
    "unregister",
]

#: The block families, i.e. the loop slots a block can fill.
KINDS = (
    "signal",        # open-loop signals: reference r(t), disturbances d(t)
    "lti",           # plant, controller, filters
    "delay",         # tau(t)
    "noise",         # measurement noise sigma(t)
    "nonlinearity",  # saturation, ...
    "compensator",   # DOB, Smith predictors, CDOB
)

#: Entry-point group of third-party blocks: each entry point names a module (importing it
#: registers its blocks) or a callable (called once, with no arguments).
ENTRY_POINT_GROUP = "delaycomp.blocks"
#: Entry-point group of figure kinds (same rules).
FIGURE_ENTRY_POINT_GROUP = "delaycomp.figures"

_REGISTRY: dict[str, dict[str, type]] = {k: {} for k in KINDS}
#: figure kind → (model of its options, draws a sweep file, one-line summary)
_FIGURES: dict[str, tuple[type, bool, str]] = {}
_loaded: set[str] = set()
#: Entry points that failed to load: (group, name, value, error text). They do not stop the
#: others; a lookup that fails names them.
BROKEN_PLUGINS: list[tuple[str, str, str, str]] = []

T = TypeVar("T", bound=type)


def register(name: str, *, kind: str) -> Callable[[T], T]:
    """Class decorator that registers a block class under ``name`` in family ``kind``.

    Parameters
    ----------
    name : str
        The name scenarios use (``type: name``).
    kind : str
        One of :data:`KINDS`.

    Raises
    ------
    RegistryError
        Unknown family, or ``name`` already taken by another class.
    """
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


def unregister(name: str, *, kind: str) -> None:
    """Remove block ``name`` from family ``kind`` (a test's temporary block; no error if absent)."""
    _REGISTRY[kind].pop(name, None)


def suggest(word: str, choices) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest choice, or an empty string."""
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def load_plugins(group: str = ENTRY_POINT_GROUP) -> None:
    """Load the entry points of ``group`` (``delaycomp.blocks`` or ``delaycomp.figures``), once
    per process.

    An entry point that fails to load is recorded in :data:`BROKEN_PLUGINS` (and named by a
    lookup that fails) instead of stopping the others.
    """
    if group in _loaded:
        return
    _loaded.add(group)
    for ep in importlib.metadata.entry_points(group=group):
        try:
            obj = ep.load()
            if callable(obj) and not isinstance(obj, type):
                obj()
        except Exception as err:  # a broken plug-in is named, not a traceback
            BROKEN_PLUGINS.append((group, ep.name, ep.value, f"{type(err).__name__}: {err}"))


def _broken(group: str) -> str:
    bad = [f"{n!r} ({v}): {e}" for g, n, v, e in BROKEN_PLUGINS if g == group]
    return f"; entry points of {group!r} that failed to load: {'; '.join(bad)}" if bad else ""


def lookup(kind: str, name: str) -> type:
    """Return the block class registered as ``name`` in family ``kind``.

    Raises
    ------
    RegistryError
        No such block (with "did you mean" and the known names).
    """
    load_plugins(ENTRY_POINT_GROUP)
    table = _REGISTRY[kind]
    try:
        return table[name]
    except KeyError:
        known = ", ".join(sorted(table)) or "(none registered: import delaycomp.blocks)"
        raise RegistryError(f"unknown {kind} block {name!r}{suggest(name, table)} "
                            f"(known: {known}){_broken(ENTRY_POINT_GROUP)}") from None


def names(kind: str | None = None) -> dict[str, dict[str, type]] | dict[str, type]:
    """All registered blocks, by family (or one family's table)."""
    load_plugins(ENTRY_POINT_GROUP)
    if kind is None:
        return {k: dict(v) for k, v in _REGISTRY.items()}
    return dict(_REGISTRY[kind])


def register_figure_kind(kind: str, *, options: type, sweep: bool = False,
                         summary: str = "") -> None:
    """Declare figure kind ``kind`` and the pydantic model of its own options.

    Parameters
    ----------
    kind : str
        The name a scenario's ``figure.kind`` (or ``sweep.figure``) uses.
    options : type
        Model of the keys this kind reads beside the common ones (``title``, ``colors``, …).
    sweep : bool
        The kind draws a sweep file (``sweep.figure``) rather than a run's trace file.
    summary : str
        One line for the docs.

    Raises
    ------
    RegistryError
        ``kind`` is already declared with other options.
    """
    if kind in _FIGURES and _FIGURES[kind][:2] != (options, sweep):
        raise RegistryError(f"duplicate figure kind {kind!r}")
    _FIGURES[kind] = (options, sweep, summary)


def figure_kinds(*, sweep: bool | None = None) -> dict[str, type]:
    """Declared figure kinds → their options model (only sweep or only run kinds if asked)."""
    load_plugins(FIGURE_ENTRY_POINT_GROUP)
    return {k: opts for k, (opts, sw, _) in _FIGURES.items() if sweep is None or sw == sweep}


def figure_kind_summary(kind: str) -> str:
    """The one-line summary figure kind ``kind`` was declared with ("" if none)."""
    load_plugins(FIGURE_ENTRY_POINT_GROUP)
    return _FIGURES[kind][2] if kind in _FIGURES else ""


def figure_kind(kind: str, *, sweep: bool | None = None) -> type:
    """The options model of figure kind ``kind``.

    Raises
    ------
    RegistryError
        No such kind (of the asked sort), with "did you mean" and the known kinds.
    """
    table = figure_kinds(sweep=sweep)
    if kind in table:
        return table[kind]
    what = {None: "figure kind", True: "sweep figure kind", False: "figure kind"}[sweep]
    if kind in _FIGURES:
        other = "a sweep file (use it as sweep.figure)" if _FIGURES[kind][1] else \
            "a run's trace file (use it as figure.kind)"
        raise RegistryError(f"figure kind {kind!r} draws {other}")
    known = ", ".join(sorted(table)) or "(none registered: import delaycomp.figures)"
    raise RegistryError(f"unknown {what}: expected one of {known}, found {kind!r}"
                        f"{suggest(kind, table)}{_broken(FIGURE_ENTRY_POINT_GROUP)}")
