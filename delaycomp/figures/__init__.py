"""Figures rendered from trace files alone (never from a SimResult).

``delaycomp plot FILE`` calls :func:`plot_traces`; :func:`figure_data` returns the exact arrays
each line is drawn from, for tests and for checking a figure against its trace file. Each
figure kind is declared once (:func:`~.common.figure_kind`), with its own options; importing
this package declares the built-in kinds (``time``, ``nyquist``, ``bode``; for sweep files
``nyquist_overlay``, ``sweep_time``, ``delay_map``, ``online_map``). matplotlib is imported only to draw.
"""

from __future__ import annotations

from . import (
    map_plots,  # noqa: F401 - declares the delay × uncertainty map
    sweep_plots,  # noqa: F401 - declares the sweep figure kinds
)
from .common import FIGURE_KINDS, figure_kind, format_margins
from .plots import FORMATS, check_figure_options, figure_data, plot_traces, render_figure
from .style import STYLE, project_style

__all__ = [
    "FIGURE_KINDS",
    "FORMATS",
    "STYLE",
    "check_figure_options",
    "figure_data",
    "figure_kind",
    "format_margins",
    "plot_traces",
    "project_style",
    "render_figure",
]
