"""The one project figure style, applied per figure with :func:`matplotlib.rc_context`.

Global ``rcParams`` are never touched, so importing delaycomp does not restyle a user's own
plots. Everything here is chosen for byte-reproducible output: a font that ships with matplotlib
(DejaVu Sans, so the machine's fonts do not matter), fixed sizes and resolution, and save
metadata without timestamps or version strings (:data:`SAVE_METADATA`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from types import MappingProxyType
from typing import Any

from cycler import cycler

__all__ = [
    "CASE_COLORS",
    "DPI",
    "SAVE_METADATA",
    "STYLE",
    "figure_size",
    "project_style",
]

#: Default colour cycle for cases without a colour in the figure section (tab10, in order).
CASE_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
               "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")

#: PNG resolution, dots per inch.
DPI = 150

#: The rcParams of every delaycomp figure.
STYLE: MappingProxyType[str, Any] = MappingProxyType({
    # Bundled with matplotlib: identical glyphs (and bytes) on every machine.
    "font.family": "DejaVu Sans",
    "mathtext.fontset": "dejavusans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "figure.titlesize": 11.0,
    "axes.prop_cycle": cycler(color=list(CASE_COLORS)),
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.4,
    "lines.markersize": 6.0,
    "legend.frameon": True,
    "legend.framealpha": 0.9,
    "figure.dpi": 100,
    "figure.facecolor": "white",
    "savefig.dpi": DPI,
    "savefig.facecolor": "white",
    "savefig.bbox": "standard",  # "tight" re-measures text: sizes would depend on the renderer
    "figure.constrained_layout.use": True,
    # TrueType (type 42) fonts in PDF: selectable text, and no Type-3 glyph procedures whose
    # naming varies between matplotlib releases.
    "pdf.fonttype": 42,
    "pdf.compression": 6,
    "svg.hashsalt": "delaycomp",
    "path.simplify": True,
})

#: ``metadata=`` for ``savefig`` per format: no creation dates, no software/version strings.
SAVE_METADATA: MappingProxyType[str, dict[str, Any]] = MappingProxyType({
    "png": {"Software": None},
    "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
    "svg": {"Creator": None, "Date": None},
})


def figure_size(n_axes: int = 1, *, kind: str = "time") -> tuple[float, float]:
    """Figure size in inches for a figure of ``n_axes`` stacked axes.

    Parameters
    ----------
    n_axes : int
        Number of stacked axes (time plots: one per signal; Bode: 2).
    kind : str
        ``"time"``, ``"bode"`` or ``"nyquist"`` (square).

    Returns
    -------
    (float, float)
        Width and height, inches.
    """
    if kind == "nyquist":
        return (6.0, 5.6)
    return (7.0, 1.0 + 2.3 * max(1, n_axes))


@contextlib.contextmanager
def project_style() -> Iterator[None]:
    """Context in which figures are created *and saved* with :data:`STYLE`.

    Saving must happen inside too: ``savefig.*`` and ``pdf.*`` are read at save time.
    """
    import matplotlib as mpl

    with mpl.rc_context(dict(STYLE)):
        yield
