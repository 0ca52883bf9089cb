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
    "CASE_LINESTYLES",
    "DPI",
    "OKABE_ITO",
    "PALETTES",
    "REFERENCE_COLOR",
    "SAVE_METADATA",
    "STYLE",
    "THESIS_COLORS",
    "figure_size",
    "palette_color",
    "project_style",
]

#: The Okabe–Ito palette (Okabe & Ito 2008, "Color Universal Design"): eight colours told apart
#: with every common colour-vision deficiency.
OKABE_ITO: MappingProxyType[str, str] = MappingProxyType({
    "black": "#000000", "orange": "#E69F00", "sky_blue": "#56B4E9", "bluish_green": "#009E73",
    "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7"})

#: Default colour cycle of the default palette (``okabe_ito``), by case position; black is kept
#: for what the cases are compared against (:data:`REFERENCE_COLOR`), yellow comes last (it is
#: faint on white).
CASE_COLORS = tuple(OKABE_ITO[k] for k in ("blue", "vermillion", "bluish_green", "orange",
                                           "reddish_purple", "sky_blue", "yellow"))

#: Line styles of the default palette, cycling with the case position beside the colours (a
#: curve is told by its dashes too, in grey print and for any colour vision).
CASE_LINESTYLES = ("-", "--", "-.", ":")

#: Colour cycle of the ``thesis`` palette (matplotlib's tab10), all lines solid.
THESIS_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                 "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")

#: ``figure.palette`` values: ``okabe_ito`` (default) or ``thesis`` (the colours as written).
PALETTES = ("okabe_ito", "thesis")

#: Colour of the lines cases are compared against (the reference r, the true delay τ(t)).
REFERENCE_COLOR = OKABE_ITO["black"]

# The thesis's colour words (and matplotlib's tab10 spellings of them) → their Okabe–Ito
# counterparts: a config says "red" as its caption does, the default palette draws vermillion.
_TO_OKABE_ITO = {
    **dict.fromkeys(("red", "r", "tab:red", "#d62728", "c3", "crimson", "darkred"),
                    OKABE_ITO["vermillion"]),
    **dict.fromkeys(("blue", "b", "tab:blue", "#1f77b4", "c0", "navy", "darkblue"),
                    OKABE_ITO["blue"]),
    **dict.fromkeys(("green", "g", "tab:green", "#2ca02c", "c2", "darkgreen"),
                    OKABE_ITO["bluish_green"]),
    **dict.fromkeys(("orange", "tab:orange", "#ff7f0e", "c1", "darkorange"),
                    OKABE_ITO["orange"]),
    **dict.fromkeys(("purple", "tab:purple", "#9467bd", "c4", "magenta", "m", "pink",
                     "tab:pink", "#e377c2", "c6", "violet"), OKABE_ITO["reddish_purple"]),
    **dict.fromkeys(("cyan", "c", "tab:cyan", "#17becf", "c9", "skyblue", "lightblue"),
                    OKABE_ITO["sky_blue"]),
    **dict.fromkeys(("yellow", "y", "gold", "tab:olive", "#bcbd22", "c8", "olive"),
                    OKABE_ITO["yellow"]),
    **dict.fromkeys(("black", "k"), OKABE_ITO["black"]),
}


def palette_color(color: str, palette: str = "okabe_ito") -> str:
    """``color`` as drawn in ``palette``: a thesis colour word becomes its Okabe–Ito
    counterpart in the default palette (greys, Okabe–Ito hex and other colours are kept)."""
    if palette == "thesis":
        return color
    return _TO_OKABE_ITO.get(color.strip().lower(), color)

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
