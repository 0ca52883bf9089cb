"""What the figure kinds share: the declaring decorator and the kinds' option models, the line
and colour conventions of figure data, and small number formats.

A figure kind is declared once, with :func:`figure_kind`: its builder (trace file → figure data)
is registered here and its options model in :mod:`delaycomp.registry`, where the scenario
validates a ``figure`` section against it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from pydantic import Field

from ..errors import RegistryError
from ..registry import register_figure_kind
from ..results import Margins
from ..scenario.sections import FigureOptions, SignalName
from ..traces import TraceFile
from .style import CASE_COLORS

__all__ = [
    "DEFAULT_VIEW_RADIUS",
    "FIGURE_KINDS",
    "BodeOptions",
    "NyquistOptions",
    "TimeOptions",
    "case_colors",
    "figure_kind",
    "format_margins",
    "line",
    "margin_number",
    "padded",
    "pair",
]

#: Nyquist figures fit their view to the part of the curves within this |L| (plus −1 and the
#: unit circle): a loop with an integrator runs off to infinity.
DEFAULT_VIEW_RADIUS = 3.0

#: Figure kind → builder ``(TraceFile) -> figure data`` (see :func:`~.plots.figure_data`).
FIGURE_KINDS: dict[str, Callable[[TraceFile], dict[str, Any]]] = {}


def figure_kind(kind: str, *, options: type[FigureOptions] = FigureOptions,
                sweep: bool = False, summary: str = "") -> Callable[[Callable], Callable]:
    """Decorator declaring figure kind ``kind``: ``builder(trace_file) -> figure data``, the
    model of the options it reads beside the common keys (``sweep``: it draws a sweep file),
    and a one-line ``summary`` for the docs."""
    def deco(fn: Callable[[TraceFile], dict[str, Any]]) -> Callable[[TraceFile], dict[str, Any]]:
        if kind in FIGURE_KINDS and FIGURE_KINDS[kind] is not fn:
            raise RegistryError(f"duplicate figure kind {kind!r}")
        register_figure_kind(kind, options=options, sweep=sweep, summary=summary)
        FIGURE_KINDS[kind] = fn
        return fn
    return deco



class TimeOptions(FigureOptions):
    """Options of ``time`` figures (and of a time sweep's ``sweep_time``)."""

    signals: tuple[SignalName, ...] = Field(("y",), min_length=1,
                                            description="signals drawn, one axis each")
    xlim: tuple[float, float] | None = Field(None, description="x-axis limits")
    ylim: tuple[float, float] | None = Field(None, description="y-axis limits (first axis)")


class NyquistOptions(FigureOptions):
    """Options of ``nyquist`` figures (and of a frequency sweep's ``nyquist_overlay``)."""

    xlim: tuple[float, float] | None = Field(None, description="x-axis limits")
    ylim: tuple[float, float] | None = Field(None, description="y-axis limits")
    view_radius: float | None = Field(None, gt=0, description="fit the view to the part of the "
                                                             "curve with |L| ≤ this (default 3)")


class BodeOptions(FigureOptions):
    """Options of ``bode`` figures."""

    xlim: tuple[float, float] | None = Field(None, description="frequency-axis limits")
    ylim: tuple[float, float] | None = Field(None, description="magnitude-axis limits")


def line(axis: str, case: str | None, role: str, label: str | None, x, y, color: str,
         linestyle: str = "-", marker: str | None = None) -> dict[str, Any]:
    """One line of figure data: the exact float arrays ``Axes.plot`` gets, and how it looks."""
    return {"axis": axis, "case": case, "role": role, "label": label,
            "x": np.asarray(x, dtype=float), "y": np.asarray(y, dtype=float),
            "color": color, "linestyle": linestyle, "marker": marker}


def case_colors(tf: TraceFile, names: Iterable[str] | None = None) -> dict[str, str]:
    """Case → colour: the figure section's, else the style's cycle by case position."""
    given = tf.figure.get("colors") or {}
    names = tf.case_order if names is None else names
    return {n: str(given.get(n, CASE_COLORS[i % len(CASE_COLORS)])) for i, n in enumerate(names)}


def padded(values: np.ndarray, pad: float = 0.08) -> tuple[float, float]:
    """``(low, high)`` of ``values`` widened by ``pad`` of their span on each side."""
    lo, hi = float(np.min(values)), float(np.max(values))
    span = hi - lo or 1.0
    return (lo - pad * span, hi + pad * span)


def pair(value: Any) -> tuple[float, float] | None:
    """Axis limits from the figure section, as floats (None stays None)."""
    if value is None:
        return None
    lo, hi = value
    return (float(lo), float(hi))


def margin_number(v: Any) -> str:
    """A margin to one decimal; ``∞``/``n/a`` where it is infinite or missing."""
    if v is None:
        return "n/a"
    v = float(v)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    return f"{v:.1f}"


def format_margins(margins: Margins | None) -> str:
    """``"GM 38.5 dB, PM 76.1°"`` from stored margins (``∞`` for an infinite margin)."""
    if margins is None:
        return "no margins recorded"
    return f"GM {margin_number(margins.gm_db)} dB, PM {margin_number(margins.pm_deg)}°"
