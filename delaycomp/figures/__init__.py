"""Figures rendered from trace files alone (never from a SimResult).

``delaycomp plot FILE`` calls :func:`plot_traces`; :func:`figure_data` returns the exact arrays
each line is drawn from, for tests and for checking a figure against its trace file.
"""

from __future__ import annotations

from . import (
    map_plots,  # noqa: F401 - registers the delay × uncertainty map
    sweep_plots,  # noqa: F401 - registers the sweep figure kinds
)
from .plots import (
    FIGURE_KINDS,
    FORMATS,
    figure_data,
    format_margins,
    plot_traces,
    register_kind,
    render_figure,
)
from .style import STYLE, project_style

__all__ = [
    "FIGURE_KINDS",
    "FORMATS",
    "STYLE",
    "figure_data",
    "format_margins",
    "plot_traces",
    "project_style",
    "register_kind",
    "render_figure",
]
