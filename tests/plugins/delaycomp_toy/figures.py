"""A third-party figure kind, as docs/extending.md builds it: the tracking error e = r − y of
every case with a ±band, declared once with its own option through ``delaycomp.figures``."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from delaycomp.figures import figure_kind
from delaycomp.figures.common import case_colors, line
from delaycomp.scenario.sections import FigureOptions

__all__ = ["ErrorBandOptions"]


class ErrorBandOptions(FigureOptions):
    """Options of the ``error_band`` figure."""

    band: float = Field(0.02, gt=0, description="half-width of the band drawn around e = 0")


@figure_kind("error_band", options=ErrorBandOptions,
             summary="tracking error e = r − y of every case, with a ±band")
def error_band(tf):
    band = float(tf.figure.get("band", 0.02))
    colors = case_colors(tf)
    axes = [{"id": "e", "xlabel": "t [s]", "ylabel": "e = r − y", "xscale": "linear",
             "xlim": None, "ylim": None, "aspect": None, "legend": True, "legend_loc": None}]
    lines = []
    for c in tf.cases.values():
        lines.append(line("e", c.name, "trace", c.name, c.t, c.signals["r"] - c.signals["y"],
                          colors[c.name]))
    t_end = max(float(c.t[-1]) for c in tf.cases.values())
    for sign in (1.0, -1.0):
        lines.append(line("e", None, "reference", f"±{band:g}" if sign > 0 else None,
                          np.array([0.0, t_end]), np.array([sign * band] * 2), "black", ":"))
    return {"axes": axes, "lines": lines, "texts": []}
