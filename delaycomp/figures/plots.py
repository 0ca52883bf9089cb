"""Figures drawn from trace files alone: the ``time``, ``nyquist`` and ``bode`` kinds.

:func:`figure_data` turns a trace file into plain data (the exact line arrays); :func:`plot_traces`
draws that data and nothing else, with fixed metadata (the same file gives the same bytes).

Method: docs/methods/figures.md
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import TraceError
from ..registry import FIGURE_ENTRY_POINT_GROUP, load_plugins
from ..traces import CaseTrace, TraceFile, read_traces
from .common import (
    DEFAULT_VIEW_RADIUS,
    FIGURE_KINDS,
    BodeOptions,
    NyquistOptions,
    TimeOptions,
    case_colors,
    figure_kind,
    format_margins,
    line,
    padded,
    pair,
)
from .style import DPI, SAVE_METADATA, figure_size, project_style

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not to read figure data
    from matplotlib.figure import Figure

__all__ = ["FORMATS", "figure_data", "plot_traces", "render_figure"]

#: Output formats :func:`plot_traces` can write.
FORMATS = tuple(SAVE_METADATA)

# "best" legend placement scans every drawn point; above this many it is slow enough for
# matplotlib to warn, so large figures use a fixed corner instead.
_BEST_LEGEND_MAX_POINTS = 50_000


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------

def figure_data(path: str | os.PathLike | TraceFile) -> dict[str, Any]:
    """The data a trace file's figure is drawn from: axes, lines (exact arrays) and texts.

    Parameters
    ----------
    path : str, path-like or TraceFile
        A trace file (or one already read).

    Returns
    -------
    dict
        ``scenario``, ``kind``, ``title``;
        ``axes``: list of ``{"id", "xlabel", "ylabel", "xscale", "xlim", "ylim", "aspect",
        "legend"}``;
        ``lines``: list of ``{"axis", "case", "role", "label", "x", "y", "color", "linestyle",
        "marker"}`` where ``x``/``y`` are the float arrays handed to ``Axes.plot`` (roles:
        ``trace``, ``divergence``, ``mirror``, ``unit_circle``, ``critical_point``,
        ``reference``);
        ``texts``: list of ``{"axis", "case", "text"}`` (margin annotations);
        optional ``patches``: list of ``{"axis", "case", "x0", "x1", "y0", "y1", "color",
        "text"}``, filled rectangles with a centred label (map cells);
        axes may add ``xticks``/``yticks`` ``(positions, labels)``, ``grid: False`` and
        ``legend_outside: True`` (legend right of the axis).
        Non-finite samples are NaN in ``x``/``y`` (drawn as gaps).

    Raises
    ------
    TraceError
        Unreadable file, or a figure section of unknown kind or naming unknown signals.
    """
    tf = path if isinstance(path, TraceFile) else read_traces(path)
    kind = str(tf.figure.get("kind", "time"))
    load_plugins(FIGURE_ENTRY_POINT_GROUP)  # a third-party kind registers itself
    try:
        builder = FIGURE_KINDS[kind]
    except KeyError:
        raise TraceError(f"{tf.path}: unknown figure kind {kind!r} in figure_json "
                         f"(known: {', '.join(FIGURE_KINDS)})") from None
    data = builder(tf)
    data.setdefault("scenario", tf.scenario)
    data.setdefault("kind", kind)
    data.setdefault("title", str(tf.figure.get("title") or ""))  # the config's default is None
    data.setdefault("texts", [])
    return data


def render_figure(data: dict[str, Any]) -> Figure:
    """Draw figure data (from :func:`figure_data`) on a new Agg figure; nothing else is drawn.

    Call inside :func:`~delaycomp.figures.style.project_style` for the project look (and keep
    saving inside it).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    axes_spec = data["axes"]
    kind = data["kind"]
    layout = data.get("layout") or {}
    fig = Figure(figsize=tuple(layout.get("figsize") or figure_size(len(axes_spec), kind=kind)))
    FigureCanvasAgg(fig)  # Agg canvas on this figure only: no pyplot, no global backend
    grid = {"height_ratios": layout["height_ratios"]} if layout.get("height_ratios") else None
    axs = fig.subplots(len(axes_spec), 1, sharex=layout.get("sharex", kind != "nyquist"),
                       squeeze=False, gridspec_kw=grid)[:, 0]
    by_id = {spec["id"]: ax for spec, ax in zip(axes_spec, axs, strict=True)}
    n_points = {spec["id"]: 0 for spec in axes_spec}
    for ln in data["lines"]:
        n_points[ln["axis"]] += int(np.size(ln["x"]))
    for ln in data["lines"]:
        ax = by_id[ln["axis"]]
        style = _ROLE_STYLE.get(ln["role"], {})
        ax.plot(ln["x"], ln["y"], color=ln["color"], linestyle=ln["linestyle"],
                marker=ln["marker"] or "", label=ln["label"] or "_nolegend_", **style)
    for patch in data.get("patches", ()):
        ax = by_id[patch["axis"]]
        ax.add_patch(Rectangle((patch["x0"], patch["y0"]), patch["x1"] - patch["x0"],
                               patch["y1"] - patch["y0"], facecolor=patch["color"],
                               edgecolor="white", linewidth=1.5))
        if patch.get("text"):
            ax.text(0.5 * (patch["x0"] + patch["x1"]), 0.5 * (patch["y0"] + patch["y1"]),
                    patch["text"], ha="center", va="center", fontsize=8,
                    color=patch.get("text_color") or "black")
    for spec, ax in zip(axes_spec, axs, strict=True):
        ax.set_xscale(spec.get("xscale", "linear"))
        for which in ("x", "y"):
            ticks = spec.get(f"{which}ticks")
            if ticks is not None:
                getattr(ax, f"set_{which}ticks")(list(ticks[0]), [str(t) for t in ticks[1]])
        if spec.get("grid") is False:
            ax.grid(False)
        if spec.get("xlabel") and (kind == "nyquist" or ax is axs[-1]):
            ax.set_xlabel(spec["xlabel"])
        if spec.get("ylabel"):
            ax.set_ylabel(spec["ylabel"])
        if spec.get("xlim") is not None:
            ax.set_xlim(*spec["xlim"])
        if spec.get("ylim") is not None:
            ax.set_ylim(*spec["ylim"])
        if spec.get("aspect"):
            ax.set_aspect(spec["aspect"], adjustable="box")
        if spec.get("legend") and ax.get_legend_handles_labels()[0]:
            loc = spec.get("legend_loc") or (
                "best" if n_points[spec["id"]] <= _BEST_LEGEND_MAX_POINTS else "upper right")
            if spec.get("legend_outside"):  # right of the axis, clear of the data
                ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
            else:
                ax.legend(loc=loc)
    texts: dict[str, list[str]] = {}
    for item in data["texts"]:
        texts.setdefault(item["axis"], []).append(item["text"])
    for axis, lines in texts.items():
        by_id[axis].text(0.02, 0.03, "\n".join(lines), transform=by_id[axis].transAxes,
                         ha="left", va="bottom",
                         bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.85,
                               "edgecolor": "0.7"})
    if data.get("title"):
        fig.suptitle(data["title"])
    return fig


def plot_traces(path: str | os.PathLike, out_dir: str | os.PathLike | None = None, *,
                formats: Iterable[str] = ("png", "pdf")) -> list[Path]:
    """Render a trace file's figure, from the file alone.

    Parameters
    ----------
    path : str or path-like
        Trace file (``results/<scenario>/traces.h5``).
    out_dir : str or path-like, optional
        Output folder (created when missing); default: the trace file's folder.
    formats : iterable of str
        Any of :data:`FORMATS`; one file each, ``<out_dir>/<scenario>.<format>``.

    Returns
    -------
    list of Path
        The files written, in ``formats`` order. Each is written to a temporary file and renamed
        into place, and is byte-identical when the same trace file is rendered again.

    Raises
    ------
    TraceError
        As :func:`figure_data`.
    ValueError
        An unsupported format.
    """
    formats = tuple(formats)
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise ValueError(f"unsupported figure format(s) {', '.join(map(repr, bad))} "
                         f"(supported: {', '.join(FORMATS)})")
    tf = read_traces(path)
    out = Path(out_dir) if out_dir is not None else tf.path.parent
    out.mkdir(parents=True, exist_ok=True)
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", tf.scenario) or "figure"
    data = figure_data(tf)
    written: list[Path] = []
    with project_style():
        fig = render_figure(data)
        for fmt in formats:
            target = out / f"{stem}.{fmt}"
            _save_atomic(fig, target, fmt)
            written.append(target)
    return written


# --------------------------------------------------------------------------------------------
# Figure kinds
# --------------------------------------------------------------------------------------------

@figure_kind("time", options=TimeOptions,
             summary="time responses, one axis per signal, one line per case")
def _time_data(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    signals = list(fig.get("signals") or ["y"])
    colors = case_colors(tf)
    labels = fig.get("labels") or {}
    axes, lines = [], []
    for i, sig in enumerate(signals):
        having = [c for c in tf.cases.values() if sig in c.signals]
        if not having:
            recorded = sorted({s for c in tf.cases.values() for s in c.signals})
            raise TraceError(f"{tf.path}: figure signal {sig!r} is recorded by no case "
                             f"(recorded: {', '.join(recorded) or 'none'})")
        unit = having[0].units.get(sig, "")
        axes.append({"id": sig, "xlabel": "t [s]", "ylabel": f"{sig} [{unit}]" if unit else sig,
                     "xscale": "linear", "legend": i == 0, "legend_loc": fig.get("legend_loc"),
                     "xlim": pair(fig.get("xlim")), "ylim": pair(fig.get("ylim")) if i == 0
                     else None, "aspect": None})
        for case in having:
            x, y = _time_line(case, sig)
            label = str(labels.get(case.name, case.name))
            diverged = case.status == "diverged" and case.diverged_at is not None
            if diverged:
                label += f" — diverged at {case.diverged_at:.4g} s"
            lines.append(line(sig, case.name, "trace", label, x, y, colors[case.name], "-"))
            if diverged:
                end = _last_finite(x, y)
                if end is not None:
                    lines.append(line(sig, case.name, "divergence", None, np.array([end[0]]),
                                       np.array([end[1]]), colors[case.name], "none",
                                       marker="X"))
    return {"axes": axes, "lines": lines, "texts": []}


@figure_kind("nyquist", options=NyquistOptions,
             summary="Nyquist diagram of each case's analysed loop, with its margins")
def _nyquist_data(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    colors = case_colors(tf)
    labels = fig.get("labels") or {}
    lines, texts = [], []
    view: list[np.ndarray] = []
    radius = float(fig.get("view_radius") or DEFAULT_VIEW_RADIUS)
    with_margins = [c for c in tf.cases.values() if c.margins is not None]
    responding = _cases_with_response(tf)
    for case in responding:
        L = _finite_complex(case.frequency["L"])
        color = colors[case.name]
        label = str(labels.get(case.name, case.name))
        single = len(responding) == 1
        lines.append(line("nyquist", case.name, "trace", f"{label}, ω > 0" if single else label,
                           L.real, L.imag, color, "-"))
        # The response for ω < 0 is the complex conjugate: the same curve mirrored. Labelled
        # only for a single case, or a Monte Carlo figure would list every run twice.
        mirror_label = f"{label}, ω < 0" if single else None
        lines.append(line("nyquist", case.name, "mirror", mirror_label, L.real, -L.imag, color,
                           "--"))
        near = L[np.abs(L) <= radius]
        view.extend([near, np.conj(near)])
        if case.margins is not None:
            prefix = f"{label}: " if len(with_margins) > 1 else ""
            texts.append({"axis": "nyquist", "case": case.name,
                          "text": prefix + format_margins(case.margins)})
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    circle = np.exp(1j * theta)
    lines.append(line("nyquist", None, "unit_circle", None, circle.real, circle.imag,
                       "0.55", ":"))
    lines.append(line("nyquist", None, "critical_point", "−1", np.array([-1.0]),
                       np.array([0.0]), "#d62728", "none", marker="+"))
    view.extend([circle, np.array([-1.0 + 0j])])
    pts = np.concatenate([v[np.isfinite(v)] for v in view])
    xlim = pair(fig.get("xlim")) or padded(pts.real)
    ylim = pair(fig.get("ylim")) or padded(pts.imag)
    axes = [{"id": "nyquist", "xlabel": "Re L(jω)", "ylabel": "Im L(jω)", "xscale": "linear",
             "xlim": xlim, "ylim": ylim, "aspect": "equal", "legend": True,
             "legend_loc": fig.get("legend_loc")}]
    return {"axes": axes, "lines": lines, "texts": texts}


@figure_kind("bode", options=BodeOptions,
             summary="Bode magnitude and phase of each case's analysed loop")
def _bode_data(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    colors = case_colors(tf)
    labels = fig.get("labels") or {}
    lines, texts = [], []
    with_margins = [c for c in tf.cases.values() if c.margins is not None]
    w_all: list[np.ndarray] = []
    for case in _cases_with_response(tf):
        w = np.asarray(case.frequency["omega"], dtype=float)
        L = np.asarray(case.frequency["L"], dtype=complex)
        keep = (w > 0) & np.isfinite(w) & np.isfinite(L) & (L != 0)
        w, L = w[keep], L[keep]
        order = np.argsort(w, kind="stable")
        w, L = w[order], L[order]
        mag = 20.0 * np.log10(np.abs(L))
        phase = np.degrees(np.unwrap(np.angle(L)))
        label = str(labels.get(case.name, case.name))
        lines.append(line("magnitude", case.name, "trace", label, w, mag, colors[case.name], "-"))
        lines.append(line("phase", case.name, "trace", None, w, phase, colors[case.name], "-"))
        w_all.append(w)
        if case.margins is not None:
            prefix = f"{label}: " if len(with_margins) > 1 else ""
            texts.append({"axis": "magnitude", "case": case.name,
                          "text": prefix + format_margins(case.margins)})
    if w_all and np.concatenate(w_all).size:
        span = np.array([np.concatenate(w_all).min(), np.concatenate(w_all).max()])
        lines.append(line("magnitude", None, "reference", None, span, np.zeros(2), "0.4", ":"))
        lines.append(line("phase", None, "reference", None, span, np.full(2, -180.0),
                           "0.4", ":"))
    axes = [{"id": "magnitude", "xlabel": "ω [rad/s]", "ylabel": "|L(jω)| [dB]", "xscale": "log",
             "xlim": pair(fig.get("xlim")), "ylim": pair(fig.get("ylim")), "aspect": None,
             "legend": True, "legend_loc": fig.get("legend_loc")},
            {"id": "phase", "xlabel": "ω [rad/s]", "ylabel": "∠L(jω) [deg]", "xscale": "log",
             "xlim": None, "ylim": None, "aspect": None, "legend": False}]
    return {"axes": axes, "lines": lines, "texts": texts}


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------

# Line widths and marker sizes by role (colours and styles travel in the figure data).
_ROLE_STYLE: dict[str, dict[str, Any]] = {
    "trace": {},
    "mirror": {"linewidth": 1.0},
    "divergence": {"markersize": 8.0, "zorder": 5},
    "unit_circle": {"linewidth": 0.9},
    "critical_point": {"markersize": 11.0, "markeredgewidth": 1.8, "zorder": 6},
    "reference": {"linewidth": 0.9},
}


def _time_line(case: CaseTrace, sig: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(case.t, dtype=float)
    y = np.asarray(case.signals[sig], dtype=float)
    if case.status == "diverged" and case.diverged_at is not None:
        keep = t <= case.diverged_at
        t, y = t[keep], y[keep]
    # inf would wreck autoscaling; NaN is drawn as a gap.
    return t, np.where(np.isfinite(y), y, np.nan)


def _last_finite(x: np.ndarray, y: np.ndarray) -> tuple[float, float] | None:
    ok = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    return (float(x[ok[-1]]), float(y[ok[-1]])) if ok.size else None


def _cases_with_response(tf: TraceFile) -> list[CaseTrace]:
    cases = [c for c in tf.cases.values()
             if c.frequency is not None and "omega" in c.frequency and "L" in c.frequency]
    if not cases:
        raise TraceError(f"{tf.path}: a {tf.figure.get('kind')} figure needs a stored frequency "
                         f"response (cases/<case>/frequency), and no case has one")
    return cases


def _finite_complex(L: np.ndarray) -> np.ndarray:
    L = np.asarray(L, dtype=complex)
    return np.where(np.isfinite(L), L, complex(np.nan, np.nan))


def _save_atomic(fig: Figure, target: Path, fmt: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, format=fmt, dpi=DPI, metadata=dict(SAVE_METADATA[fmt]))
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
