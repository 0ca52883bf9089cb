"""Figures drawn from trace files alone: the ``time``, ``nyquist`` and ``bode`` kinds.

:func:`figure_data` turns a trace file into plain data (the exact line arrays, following the
rules of :mod:`.rules`); :func:`plot_traces` draws that data and nothing else, with fixed
metadata (the same file gives the same bytes).

Method: docs/methods/figures.md
"""

from __future__ import annotations

import os
import re
import textwrap
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..atomic_files import atomic_path
from ..errors import TraceError
from ..registry import FIGURE_ENTRY_POINT_GROUP, figure_kinds, load_plugins, suggest
from ..results import divergence_text
from ..traces import CaseTrace, TraceFile, read_traces
from .common import (
    DEFAULT_VIEW_RADIUS,
    FIGURE_KINDS,
    BodeOptions,
    NyquistOptions,
    TimeOptions,
    case_colors,
    case_label,
    case_linestyles,
    figure_kind,
    format_margins,
    line,
    padded,
    pair,
    signal_label,
)
from .frozen_gm import FROZEN_GM_SIGNAL, frozen_gm_axis
from .rules import (
    clamp_inside,
    finish_legends,
    format_value,
    limits,
    separate_coinciding,
)
from .style import DPI, REFERENCE_COLOR, SAVE_METADATA, figure_size, project_style

if TYPE_CHECKING:  # matplotlib is imported when a figure is drawn, not to read figure data
    from matplotlib.figure import Figure

__all__ = ["FORMATS", "check_figure_options", "figure_data", "plot_traces", "render_figure"]

#: Output formats :func:`plot_traces` can write.
FORMATS = tuple(SAVE_METADATA)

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
        "marker"}`` (optional ``linewidth``, ``zorder``: drawing order, ``hatch``: a legend
        swatch) where ``x``/``y`` are the float arrays handed to ``Axes.plot`` (roles:
        ``trace``, ``divergence`` and ``clipped`` markers, ``mirror``, ``unit_circle``,
        ``critical_point``, ``reference`` (r, τ(t), 0 dB), ``mark``, ``sample``, ``nominal``,
        ``nominal_margin``, ``histogram``);
        ``texts``: list of ``{"axis", "case", "text"}`` (margin annotations, drawn above the
        axes; with ``x``/``y``: at that point);
        optional ``patches``: list of ``{"axis", "case", "x0", "x1", "y0", "y1", "color",
        "text"}`` (optional ``role``, ``hatch``, ``edgecolor``, ``alpha``, ``text_color``,
        ``text_bg``), filled rectangles with a centred label (map cells; ``unstable`` bands
        of a frozen-GM axis);
        optional ``layout``: ``figsize``, ``height_ratios``, ``sharex``;
        axes may add ``title`` (a panel's), ``xticks``/``yticks`` ``(positions, labels)``,
        ``grid: False`` and ``legend_outside: True`` (legend right of the axis; set for more
        than five entries).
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
    try:
        data = builder(tf)
    except TraceError:
        raise  # the builder's own words (a signal no case recorded, …)
    except (TypeError, ValueError, AttributeError, KeyError, IndexError):
        check_figure_options(tf)  # an option of the wrong type: say which
        raise
    check_figure_options(tf)  # before anything is drawn from it
    finish_legends(data)
    data.setdefault("scenario", tf.scenario)
    data.setdefault("kind", kind)
    data.setdefault("title", str(tf.figure.get("title") or ""))  # the config's default is None
    data.setdefault("texts", [])
    return data


def check_figure_options(tf: TraceFile) -> None:
    """The figure section's options have the types their kinds' models declare (a crafted
    ``figure_json`` would otherwise fail deep inside a builder): the drawn kind's model first,
    then any other kind's for the keys it declares (a sweep file holds its sweep kind's too).

    ``plot`` checks before drawing; ``inspect`` and ``report`` check too, so that a file is
    refused by every reader or by none.

    Raises
    ------
    TraceError
        ``<file>: /@figure_json: <key>: <what was expected>``.
    """
    from pydantic import ValidationError

    kind = str(tf.figure.get("kind", "time"))
    models = figure_kinds()  # loads the plugins' kinds
    if kind not in models:
        raise TraceError(f"{tf.path}: unknown figure kind {kind!r} in figure_json "
                         f"(known: {', '.join(models)})")
    ordered = [models[kind]]
    ordered += [m for k, m in models.items() if k != kind]
    colors = tf.figure.get("colors") or {}
    if colors:
        from matplotlib.colors import is_color_like  # the test validate applies

        bad = [k for k, v in colors.items() if not is_color_like(v)]
        if bad:
            raise TraceError(f"{tf.path}: /@figure_json: colors.{bad[0]}: not a matplotlib "
                             f"colour: {colors[bad[0]]!r:.60}")
    seen: set[str] = set()
    for model in ordered:
        keys = [k for k in model.model_fields if k in tf.figure and k not in seen]
        if not keys:
            continue
        seen.update(keys)
        try:
            model.model_validate({k: tf.figure[k] for k in keys})
        except ValidationError as err:
            e = err.errors(include_url=False)[0]
            where = ".".join(str(p) for p in e["loc"])
            raise TraceError(f"{tf.path}: /@figure_json: {where}: {e['msg']}") from None


def _literal_unless_math(text: Any) -> Any:
    """``text`` as matplotlib will draw it: mathtext where it parses (``"$\\tau$"``), else
    the characters as typed (``"$x^$"`` with its dollars escaped) — a title is never the reason
    a figure cannot be drawn."""
    if not isinstance(text, str) or "$" not in text:
        return text
    from matplotlib.cbook import is_math_text
    from matplotlib.mathtext import MathTextParser

    if not is_math_text(text):  # an odd number of dollars: matplotlib draws it as typed
        return text

    try:
        MathTextParser("path").parse(text)
    except ValueError:
        return text.replace("\\$", "$").replace("$", "\\$")
    return text


def _drawable(data: dict[str, Any]) -> dict[str, Any]:
    """Figure data with every text matplotlib would parse as mathtext checked (a copy; the
    arrays are shared)."""
    safe = _literal_unless_math
    out = dict(data, title=safe(data.get("title")))
    out["axes"] = [dict(ax, **{k: safe(ax[k]) for k in ("title", "xlabel", "ylabel") if k in ax})
                   for ax in data["axes"]]
    for ax in out["axes"]:
        for which in ("xticks", "yticks"):
            if ax.get(which) is not None:
                ax[which] = (ax[which][0], [safe(str(t)) for t in ax[which][1]])
    out["lines"] = [dict(ln, label=safe(ln.get("label"))) for ln in data["lines"]]
    out["texts"] = [dict(t, text=safe(t.get("text"))) for t in data.get("texts", ())]
    if "patches" in data:
        out["patches"] = [dict(p, text=safe(p.get("text"))) for p in data["patches"]]
    return out


def render_figure(data: dict[str, Any]) -> Figure:
    """Draw figure data (from :func:`figure_data`) on a new Agg figure; nothing else is drawn.

    Call inside :func:`~delaycomp.figures.style.project_style` for the project look (and keep
    saving inside it). A legend without a set place goes to the first corner of its axes that
    no drawn line crosses; when an axis has none free, every legend goes right of its axes.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    data = _drawable(data)
    axes_spec = data["axes"]
    kind = data["kind"]
    layout = data.get("layout") or {}
    size = tuple(layout.get("figsize") or figure_size(len(axes_spec), kind=kind))
    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)  # Agg canvas on this figure only: no pyplot, no global backend
    grid = {"height_ratios": layout["height_ratios"]} if layout.get("height_ratios") else None
    sharex = layout.get("sharex", kind != "nyquist")
    axs = fig.subplots(len(axes_spec), 1, sharex=sharex, squeeze=False, gridspec_kw=grid)[:, 0]
    by_id = {spec["id"]: ax for spec, ax in zip(axes_spec, axs, strict=True)}
    extra_handles: dict[str, list] = {}
    for ln in data["lines"]:
        ax = by_id[ln["axis"]]
        style = dict(_ROLE_STYLE.get(ln["role"], {}))
        style.update({k: ln[k] for k in ("linewidth", "zorder", "alpha") if ln.get(k) is not None})
        swatch = ln.get("hatch") is not None  # a legend swatch of (hatched) cells
        ax.plot(ln["x"], ln["y"], color=ln["color"], linestyle=ln["linestyle"],
                marker=ln["marker"] or "",
                label="_nolegend_" if swatch or not ln["label"] else ln["label"], **style)
        if swatch and ln.get("label"):
            extra_handles.setdefault(ln["axis"], []).append(
                Patch(facecolor=ln["color"], hatch=ln["hatch"] or None, edgecolor="0.25",
                      alpha=ln.get("alpha"), label=ln["label"]))
    for patch in data.get("patches", ()):
        ax = by_id[patch["axis"]]
        ax.add_patch(Rectangle((patch["x0"], patch["y0"]), patch["x1"] - patch["x0"],
                               patch["y1"] - patch["y0"], facecolor=patch["color"],
                               edgecolor=patch.get("edgecolor") or "white", linewidth=1.5,
                               hatch=patch.get("hatch"), alpha=patch.get("alpha")))
        if patch.get("text"):
            ax.text(0.5 * (patch["x0"] + patch["x1"]), 0.5 * (patch["y0"] + patch["y1"]),
                    patch["text"], ha="center", va="center", fontsize=8,
                    color=patch.get("text_color") or "black",
                    bbox={"boxstyle": "round,pad=0.15", "facecolor": patch["text_bg"],
                          "edgecolor": "none"} if patch.get("text_bg") else None)
    titles: dict[str, list[str]] = {}
    for item in data["texts"]:
        if item.get("x") is not None and item.get("y") is not None:
            by_id[item["axis"]].text(item["x"], item["y"], item["text"], fontsize=7.5,
                                     ha=item.get("ha", "left"), va=item.get("va", "center"))
        else:  # above the axes, clear of the data
            titles.setdefault(item["axis"], []).append(item["text"])
    for spec, ax in zip(axes_spec, axs, strict=True):
        ax.set_xscale(spec.get("xscale", "linear"))
        for which in ("x", "y"):
            ticks = spec.get(f"{which}ticks")
            if ticks is not None:
                getattr(ax, f"set_{which}ticks")(list(ticks[0]), [str(t) for t in ticks[1]])
        if spec.get("grid") is False:
            ax.grid(False)
        if spec.get("xlabel") and (not sharex or ax is axs[-1]):
            ax.set_xlabel(spec["xlabel"])
        if spec.get("ylabel"):
            ax.set_ylabel(spec["ylabel"])
        if spec.get("xlim") is not None:
            ax.set_xlim(*spec["xlim"])
        if spec.get("ylim") is not None:
            ax.set_ylim(*spec["ylim"])
        if spec.get("aspect"):
            ax.set_aspect(spec["aspect"], adjustable="box")
        if spec.get("title"):
            ax.set_title(spec["title"], loc="left", fontsize=9, fontweight="bold")
        if titles.get(spec["id"]):
            ax.set_title("\n".join(titles[spec["id"]]), loc="left", fontsize=8)
    if data.get("title"):
        fig.suptitle(data["title"])
    _legends(fig, axes_spec, axs, extra_handles, sized=bool(layout.get("figsize")))
    return fig


#: Legend texts beside the axes are wrapped at this many characters.
_LEGEND_WRAP = 58

#: Where a legend may go inside its axes, in the order tried.
_LEGEND_CORNERS = ("upper right", "upper left", "lower right", "lower left", "center right",
                   "center left", "upper center", "lower center")


def _legends(fig, axes_spec, axs, extra_handles, sized: bool) -> None:
    """Place every legend: outside when the figure data says so or its place is set; else in
    the first corner no drawn line crosses, and all outside when one axis has no such corner."""
    wanted = []
    for spec, ax in zip(axes_spec, axs, strict=True):
        handles, labels = ax.get_legend_handles_labels()
        handles += extra_handles.get(spec["id"], [])
        labels += [h.get_label() for h in extra_handles.get(spec["id"], [])]
        if spec.get("legend") and handles:
            wanted.append((spec, ax, handles, [textwrap.fill(t, _LEGEND_WRAP) for t in labels]))
    outside = any(spec.get("legend_outside") for spec, *_ in wanted)
    if not outside:
        for spec, ax, handles, labels in wanted:  # a place the figure section sets
            if spec.get("legend_loc"):
                ax.legend(handles, labels, loc=spec["legend_loc"])
    if not outside and any(not spec.get("legend_loc") for spec, *_ in wanted):
        fig.draw_without_rendering()  # the constrained layout: where the axes really are
        renderer = fig.canvas.get_renderer()
        for spec, ax, handles, labels in wanted:
            if spec.get("legend_loc"):
                continue
            for loc in _LEGEND_CORNERS:
                leg = ax.legend(handles, labels, loc=loc)
                if not _covers_a_line(ax, leg.get_window_extent(renderer)):
                    break
            else:
                outside = True
                break
    if outside:
        if not sized:  # the default width is the axes': make room for the legends beside them
            widest = max((len(row) for *_, labels in wanted for t in labels
                          for row in t.split("\n")), default=0)
            w, h = fig.get_size_inches()
            fig.set_size_inches(w + min(4.8, 0.5 + 0.062 * widest), h)
        for _spec, ax, handles, labels in wanted:
            ax.legend(handles, labels, loc="center left", bbox_to_anchor=(1.01, 0.5))


def _covers_a_line(ax, box) -> bool:
    """Whether any line drawn on ``ax`` (segments and markers, in display space) enters the
    window-extent ``box`` (grown by 2 px for the line width)."""
    x0, y0, x1, y1 = box.x0 - 2.0, box.y0 - 2.0, box.x1 + 2.0, box.y1 + 2.0
    for ln in ax.get_lines():
        xy = ax.transData.transform(np.asarray(ln.get_xydata(), float))
        if xy.size == 0:
            continue
        if ln.get_linestyle() in ("None", "none", "", " "):
            ok = np.all(np.isfinite(xy), axis=1)
            p = xy[ok]
            if np.any((p[:, 0] >= x0 - 5) & (p[:, 0] <= x1 + 5) & (p[:, 1] >= y0 - 5)
                      & (p[:, 1] <= y1 + 5)):
                return True
            continue
        if _segments_enter(xy, (x0, y0, x1, y1)):
            return True
    return False


def _segments_enter(xy: np.ndarray, box: tuple[float, float, float, float]) -> bool:
    """Whether a polyline (NaN: a gap) enters an axis-aligned box (Liang–Barsky, vectorised)."""
    a, b = xy[:-1], xy[1:]
    ok = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
    if xy.shape[0] == 1:
        p = xy[0]
        return bool(np.all(np.isfinite(p)) and box[0] <= p[0] <= box[2]
                    and box[1] <= p[1] <= box[3])
    a, b = a[ok], b[ok]
    if a.size == 0:
        return False
    d = b - a
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    hit = np.ones(len(a), bool)
    for p, q in ((-d[:, 0], a[:, 0] - box[0]), (d[:, 0], box[2] - a[:, 0]),
                 (-d[:, 1], a[:, 1] - box[1]), (d[:, 1], box[3] - a[:, 1])):
        zero = p == 0
        hit &= ~(zero & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(zero, 0.0, q / np.where(zero, 1.0, p))
        t0 = np.where(~zero & (p < 0), np.maximum(t0, r), t0)
        t1 = np.where(~zero & (p > 0), np.minimum(t1, r), t1)
    return bool(np.any(hit & (t0 <= t1)))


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
             summary="time responses, one axis per signal (per panel), one line per case")
def _time_data(tf: TraceFile) -> dict[str, Any]:
    panels = _without_failed(tf, _panels(tf))
    colors, styles = case_colors(tf), case_linestyles(tf)
    ylabels = tf.figure.get("ylabels") or {}
    axes: list[dict[str, Any]] = []
    lines: list[dict[str, Any]] = []
    spans: list[tuple[float, float]] = []
    patches: list[dict[str, Any]] = []
    texts: list[dict[str, Any]] = []
    for k, panel in enumerate(panels):
        notes: dict[str, list[str]] = {}
        panel_axes: list[dict[str, Any]] = []
        panel_lines: list[dict[str, Any]] = []
        # the cases' legend goes on the first axis drawing them (not on a shared τ(t) or r)
        legend_at = next((i for i, s in enumerate(panel.signals) if s not in _SHARED), 0)
        for i, sig in enumerate(panel.signals):
            ax_id = sig if len(panels) == 1 else f"{k + 1}:{sig}"
            if sig == FROZEN_GM_SIGNAL:  # computed from the trace, not a recorded signal
                ax, ax_lines, ax_patches, ax_texts = frozen_gm_axis(
                    tf, panel.cases, panel.focus, ax_id, colors=colors, styles=styles,
                    title=None)
                patches.extend(ax_patches)
                texts.extend(ax_texts)
            else:
                ax, ax_lines = _time_axis(tf, panel, sig, ax_id, first=i == legend_at,
                                          colors=colors, styles=styles, ylabels=ylabels,
                                          notes=notes)
            if i == 0 and panel.title:
                ax["title"] = panel.title
            panel_axes.append(ax)
            panel_lines.extend(ax_lines)
        # the legend axis's lines carry the labels, with what the other axes noted
        for ln in panel_lines:
            if ln["role"] == "trace" and ln.get("label") and ln["case"] in notes:
                ln["label"] += _note_text(notes[ln["case"]])
        xs = [ln["x"][np.isfinite(ln["x"])] for ln in panel_lines if np.size(ln["x"])]
        xs = [x for x in xs if x.size]
        if xs:
            spans.append((min(float(x.min()) for x in xs), max(float(x.max()) for x in xs)))
        else:  # nothing to draw: say why on the panel instead of guessing a scale
            span, why = _empty_panel(tf, panel)
            spans.append(span)
            texts.append({"axis": panel_axes[0]["id"], "text": why})
        axes.extend(panel_axes)
        lines.extend(panel_lines)
    _same_style_per_case(lines, styles)
    given_x = pair(tf.figure.get("xlim"))
    shared = len(set(spans)) == 1
    whole = (min(s[0] for s in spans), max(s[1] for s in spans))
    n_axes = [len(p.signals) for p in panels]
    for k, span in enumerate(spans):
        for ax in axes[sum(n_axes[:k]):sum(n_axes[:k + 1])]:
            ax["xlim"] = given_x or (whole if shared else span)
    layout = {"sharex": shared}
    out = {"axes": axes, "lines": lines, "texts": texts, "layout": layout}
    if patches:
        out["patches"] = patches
    return out


def _empty_panel(tf: TraceFile, panel: _Panel) -> tuple[tuple[float, float], str]:
    """The x-range and the note of a panel none of whose cases has a sample in it (the runs
    end before its ``t_range``, or every case stopped at its first step)."""
    ends = [float(tf.cases[n].t[-1]) for n in panel.cases if tf.cases[n].t.size]
    end = max(ends) if ends else None
    if panel.t_range is not None:
        a, b = (float(v) for v in panel.t_range)
        ran = f"the runs end at {end:.4g} s" if end is not None else "no case has a sample"
        return (a, b), f"no samples in t = {a:.4g} … {b:.4g} s ({ran})"
    stopped = sorted({f"{tf.cases[n].status} at {tf.cases[n].diverged_at:.4g} s"
                      for n in panel.cases if tf.cases[n].diverged_at is not None})
    why = f" ({', '.join(stopped)})" if stopped else ""
    return ((0.0, end) if end else (0.0, 1.0)), f"no samples to draw{why}"


class _Panel:
    """One panel of a time figure, resolved against the trace file."""

    def __init__(self, title, cases, signals, focus, average, t_range, ylim):
        self.title, self.cases, self.signals, self.focus = title, cases, signals, focus
        self.average, self.t_range, self.ylim = average, t_range, ylim


def _without_failed(tf: TraceFile, panels: list[_Panel]) -> list[_Panel]:
    """The panels without the cases that failed to build (they have no samples): a signal only
    a failed case recorded, and a panel left with no case, are dropped, so the cases that ran
    are still drawn."""
    failed = {n for n, c in tf.cases.items() if c.status == "failed" and not c.n_samples}
    if not failed:
        return panels
    kept = []
    for p in panels:
        cases = [n for n in p.cases if n not in failed]
        if not cases:
            continue
        signals = [s for s in p.signals if s in _SHARED or s == FROZEN_GM_SIGNAL or
                   any(s in tf.cases[n].signals for n in cases)]
        focus = [n for n in p.focus if n not in failed] if p.focus else p.focus
        kept.append(_Panel(p.title, cases, signals or ["y"], focus or None, p.average,
                           p.t_range, p.ylim))
    if not kept:
        raise TraceError(f"{tf.path}: every case failed to build: nothing to draw")
    return kept


def _known(tf: TraceFile, names, key: str) -> list[str]:
    names = [str(n) for n in names]
    bad = [n for n in names if n not in tf.cases]
    if bad:
        raise TraceError(f"{tf.path}: figure.{key} names no case {bad[0]!r}"
                         f"{suggest(bad[0], tf.case_order)} (cases: {', '.join(tf.case_order)})")
    return names


def _panels(tf: TraceFile) -> list[_Panel]:
    fig = tf.figure
    signals = list(fig.get("signals") or ["y"])
    focus = _known(tf, fig["focus"], "focus") if fig.get("focus") else None
    ylim = pair(fig.get("ylim"))
    raw = fig.get("panels")
    if not raw:
        return [_Panel(None, list(tf.case_order), signals, focus, None, None, ylim)]
    out = []
    for title, spec in raw.items():
        spec = {"cases": spec} if isinstance(spec, list | tuple) else dict(spec)
        where = f"panels.{title}"
        cases = _known(tf, spec.get("cases") or tf.case_order, f"{where}.cases")
        own = spec.get("focus")
        pf = (_known(tf, own, f"{where}.focus") if own else
              [c for c in focus if c in cases] or None if focus else None)
        out.append(_Panel(str(title), cases, list(spec.get("signals") or signals), pf,
                          spec.get("average"), pair(spec.get("t_range")),
                          pair(spec.get("ylim")) or ylim))
    return out


#: Signals that are the same thing in every case (drawn once, not per case) and their words.
_SHARED = {"tau": "true delay τ(t)", "r": "reference r", "d": "input disturbance d",
           "noise": "measurement noise σ", "plant/rhp_zero": "the plant's RHP zero z(t)"}
#: Short symbols of signals in legend notes.
_SYMBOL = {"y": "y", "y_meas": "y_meas", "u": "u", "r": "r", "d": "d", "tau": "τ",
           "smith/tau_hat": "τ̂", "smith/tau_hat_taps": "τ̂", "dob/d_hat": "d̂",
           "dob_delayed/d_hat": "d̂", "cdob/d_hat": "d̂", "smith/y_hat": "ŷ", "dob/z_hat": "ẑ",
           "plant/rhp_zero": "z"}


def _symbol(sig: str) -> str:
    return _SYMBOL.get(sig, sig.rpartition("/")[2].replace("_hat", "̂").replace("_", " "))


def _references(sig: str) -> str | None:
    """What an axis of ``sig`` is compared against: the reference r (outputs), the true delay
    τ(t) (delay estimates), the plant's RHP zero z(t) (zero estimates)."""
    if sig in ("y", "y_meas"):
        return "r"
    if "tau_hat" in sig:
        return "tau"
    if sig.endswith("/z_hat"):
        return "plant/rhp_zero"
    return None


def _series(case: CaseTrace, sig: str, panel: _Panel) -> tuple[np.ndarray, np.ndarray]:
    """A case's signal as drawn in a panel: cut at the divergence, to the panel's t range, and
    as its trailing mean when the panel averages."""
    x, y = _time_line(case, sig)
    if panel.t_range is not None:
        keep = (x >= panel.t_range[0]) & (x <= panel.t_range[1])
        x, y = x[keep], y[keep]
    if panel.average and x.size > 1:
        x, y = _trailing_mean(x, y, float(panel.average))
    return x, y


def _trailing_mean(x: np.ndarray, y: np.ndarray, window: float):
    """The mean of the linear interpolant of (x, y) over [t − window, t], at every sample t a
    whole window after the first (exact for any window, not only whole samples: over one
    period of a sinusoid it is 0). NaN where the window holds a gap."""
    fin = np.isfinite(y)
    yz = np.where(fin, y, 0.0)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (yz[1:] + yz[:-1]) * np.diff(x))])
    keep = np.flatnonzero(x >= x[0] + window - 1e-9 * max(1.0, window))
    start = x[keep] - window
    mean = (integral[keep] - np.interp(start, x, integral)) / window
    n_bad = np.cumsum(~fin)  # non-finite samples in y[0..k]
    first = np.maximum(np.searchsorted(x, start, side="right") - 1, 0)
    mean[n_bad[keep] - np.where(first > 0, n_bad[first - 1], 0) > 0] = np.nan
    return x[keep], mean


def _distinct(tf: TraceFile, cases: list[str], sig: str, panel: _Panel):
    """The different series of ``sig`` among ``cases``: ``[(case names, x, y)]``, equal series
    (on their common samples) merged into the longest."""
    groups: list[tuple[list[str], np.ndarray, np.ndarray]] = []
    for name in cases:
        c = tf.cases[name]
        if sig not in c.signals:
            continue
        x, y = _series(c, sig, panel)
        for g in groups:
            n = min(g[1].size, x.size)
            if n and np.allclose(g[2][:n], y[:n], rtol=1e-9, atol=1e-12, equal_nan=True):
                g[0].append(name)
                if x.size > g[1].size:
                    groups[groups.index(g)] = (g[0], x, y)
                break
        else:
            groups.append(([name], x, y))
    return groups


def _time_axis(tf: TraceFile, panel: _Panel, sig: str, ax_id: str, *, first: bool, colors,
               styles, ylabels, notes: dict[str, list[str]]):
    """One axis of a time figure: its spec and lines (limits, clip markers, coincidences)."""
    having = [tf.cases[n] for n in panel.cases if sig in tf.cases[n].signals]
    if not having:
        recorded = sorted({s for c in tf.cases.values() for s in c.signals})
        where = f" in panel {panel.title!r}" if panel.title else ""
        raise TraceError(f"{tf.path}: figure signal {sig!r} is recorded by no case{where} "
                         f"(recorded: {', '.join(recorded) or 'none'})")
    unit = having[0].units.get(sig, "")
    ylabel = signal_label(sig, unit, ylabels)
    if panel.average:
        ylabel += f",\nmean over {panel.average:.3g} s"
    out: list[dict[str, Any]] = []
    who = {c.name: case_label(tf, c.name) for c in having}
    shared = sig in _SHARED
    if shared:  # the same thing in every case: drawn once per different series
        groups = _distinct(tf, panel.cases, sig, panel)
        for names, x, y in groups:
            text = _SHARED[sig] if len(groups) == 1 else \
                f"{_SHARED[sig]}: {', '.join(who.get(n, n) for n in names)}"
            out.append(line(ax_id, None, "reference", text, x, y, REFERENCE_COLOR, "--",
                            zorder=3.0))
    else:
        for case in having:
            x, y = _series(case, sig, panel)
            label = who[case.name] if first else None
            if label is not None and case.status in ("diverged", "failed") \
                    and case.diverged_at is not None:
                # the crossing time depends on the bound: the growth rate is the loop's
                rate = case.metrics.get("growth_rate")
                grows = (f"grows like e^({float(rate):.3g}·t), " if rate is not None
                         and np.isfinite(rate) else "")
                # the crossing is named by the signal's symbol (labels are words, not paths)
                crossed = divergence_text(case.diverged_at, _symbol(case.diverged_signal)
                                          if case.diverged_signal else None,
                                          case.divergence_bound, case.diverged_value,
                                          case.status)
                label += f" — {grows}{crossed}"
            out.append(line(ax_id, case.name, "trace", label, x, y, colors[case.name],
                            styles[case.name]))
    ref = _references(sig)
    if ref is not None:
        groups = _distinct(tf, panel.cases, ref, panel)
        for names, x, y in groups:
            text = _SHARED[ref] if len(groups) == 1 else \
                f"{_SHARED[ref]}: {', '.join(case_label(tf, n) for n in names)}"
            out.append(line(ax_id, None, "reference", text, x, y, REFERENCE_COLOR,
                            ":" if ref == "r" else "--", zorder=3.0))
    traces = [ln for ln in out if ln["role"] == "trace"]
    focus = set(panel.focus or ()) & {c.name for c in having}
    if not focus:  # the default: every case that did not diverge (all, if none stayed)
        focus = {c.name for c in having if c.status != "diverged"} or {c.name for c in having}
    ylim = panel.ylim if first and panel.ylim is not None else limits(
        [ln["y"] for ln in traces if ln["case"] in focus]
        + [ln["y"] for ln in out if ln["role"] == "reference"]) or (-1.0, 1.0)
    for ln in traces:
        out.extend(_clip_marks(tf.cases[ln["case"]], ln, ylim, _symbol(sig), panel, notes))
    for idx, note in separate_coinciding(out, None, ylim, who=who).items():
        notes.setdefault(out[idx]["case"], []).append(note if first else f"{_symbol(sig)} "
                                                      f"{note}")
    ax = {"id": ax_id, "xlabel": "t [s]", "ylabel": ylabel, "xscale": "linear", "xlim": None,
          "ylim": ylim, "aspect": None, "legend": any(ln.get("label") for ln in out),
          "legend_loc": tf.figure.get("legend_loc")}
    return ax, out


def _clip_marks(case: CaseTrace, ln: dict[str, Any], ylim: tuple[float, float], sym: str,
                panel: _Panel, notes: dict[str, list[str]]) -> list[dict[str, Any]]:
    """The marker of a diverged case (inside the axes, at its last sample) and, for a curve the
    y-limits cut, a marker at the edge where it left and a note of where it went."""
    x, y = ln["x"], ln["y"]
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return []
    lo, hi = ylim
    off = ok & ((y < lo) | (y > hi))
    diverged = case.status == "diverged" and case.diverged_at is not None
    ends_there = diverged and (panel.t_range is None or panel.t_range[1] >= float(x[ok][-1]))
    marks = []
    if ends_there and not panel.average:
        end = _last_finite(x, y)
        yv = clamp_inside(end[1], ylim)
        marks.append(line(ln["axis"], case.name, "divergence", None, [end[0]], [yv], ln["color"],
                          "none", marker="X", zorder=5.0))
        if yv != end[1]:
            notes.setdefault(case.name, []).append(f"off:{sym} → {format_value(end[1])}")
            off[np.flatnonzero(ok)[-1]] = False
    if off.any() and not (ends_there and not panel.average):
        # a bounded curve beyond the scale: a marker at the edge where it went furthest
        k = int(np.argmax(np.where(off, np.maximum(y - hi, lo - y), -np.inf)))
        up = y[k] > hi
        marks.append(line(ln["axis"], case.name, "clipped", None, [x[k]],
                          [clamp_inside(y[k], ylim)], ln["color"], "none",
                          marker="^" if up else "v", zorder=5.0))
        notes.setdefault(case.name, []).append(
            f"off:{sym} {format_value(float(np.min(y[ok])))} … "
            f"{format_value(float(np.max(y[ok])))}")
    return marks


def _note_text(items: list[str]) -> str:
    """A legend note: what coincides, then where the curve went off scale."""
    off = [t.removeprefix("off:") for t in items if t.startswith("off:")]
    rest = [t for t in items if not t.startswith("off:")]
    parts = rest + ([f"off scale: {', '.join(off)}"] if off else [])
    return f" ({'; '.join(parts)})" if parts else ""


def _same_style_per_case(lines: list[dict[str, Any]], styles: dict[str, str]) -> None:
    """A case keeps one line style over a panel's axes (its legend handle shows it): the dash a
    coincidence gave it on one axis is used on all."""
    chosen: dict[str, str] = {}
    for ln in lines:
        if ln["role"] == "trace" and ln["linestyle"] != styles.get(ln["case"], ln["linestyle"]):
            chosen.setdefault(ln["case"], ln["linestyle"])
    for ln in lines:
        if ln["role"] == "trace" and ln["case"] in chosen:
            ln["linestyle"] = chosen[ln["case"]]


@figure_kind("nyquist", options=NyquistOptions,
             summary="Nyquist diagram of each case's analysed loop, with its margins")
def _nyquist_data(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    colors, styles = case_colors(tf), case_linestyles(tf)
    resp = str(fig.get("response") or "L(jω)")
    lines, texts = [], []
    view: list[np.ndarray] = []
    radius = float(fig.get("view_radius") or DEFAULT_VIEW_RADIUS)
    with_margins = [c for c in tf.cases.values() if c.margins is not None]
    responding = _cases_with_response(tf)
    for case in responding:
        L = _finite_complex(case.frequency["L"])
        color = colors[case.name]
        label = case_label(tf, case.name)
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
    del styles  # ω > 0 solid, ω < 0 dashed: the line style says which half
    lines.extend(_critical_point_lines("nyquist"))
    view.extend([np.exp(1j * np.linspace(0.0, 2.0 * np.pi, 361)), np.array([-1.0 + 0j])])
    pts = np.concatenate([v[np.isfinite(v)] for v in view])
    xlim = pair(fig.get("xlim")) or padded(pts.real)
    ylim = pair(fig.get("ylim")) or padded(pts.imag)
    axes = [{"id": "nyquist", "xlabel": f"Re {resp}", "ylabel": f"Im {resp}",
             "xscale": "linear", "xlim": xlim, "ylim": ylim, "aspect": "equal", "legend": True,
             "legend_loc": fig.get("legend_loc")}]
    return {"axes": axes, "lines": lines, "texts": texts}


def _critical_point_lines(axis: str) -> list[dict[str, Any]]:
    """The unit circle (dotted) and the critical point −1 (a black cross) of a Nyquist plane."""
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    circle = np.exp(1j * theta)
    return [line(axis, None, "unit_circle", None, circle.real, circle.imag, "0.55", ":"),
            line(axis, None, "critical_point", "critical point −1", [-1.0], [0.0],
                 REFERENCE_COLOR, "none", marker="+")]


@figure_kind("bode", options=BodeOptions,
             summary="Bode magnitude and phase of each case's analysed response")
def _bode_data(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    colors, styles = case_colors(tf), case_linestyles(tf)
    resp = str(fig.get("response") or "L(jω)")
    loop = fig.get("loop", True) is not False
    lines, texts = [], []
    with_margins = [c for c in tf.cases.values() if c.margins is not None]
    anchor = None
    for case in _cases_with_response(tf):
        w = np.asarray(case.frequency["omega"], dtype=float)
        L = np.asarray(case.frequency["L"], dtype=complex)
        keep = (w > 0) & np.isfinite(w) & np.isfinite(L) & (L != 0)
        w, L = w[keep], L[keep]
        order = np.argsort(w, kind="stable")
        w, L = w[order], L[order]
        mag = 20.0 * np.log10(np.abs(L))
        phase = np.degrees(np.unwrap(np.angle(L)))
        # one 360° branch for all: each phase starts within 180° of the first case's, so two
        # responses equal at low frequency are drawn on each other, not a turn apart
        if anchor is None:
            anchor = float(phase[0]) if phase.size else 0.0
        elif phase.size:
            phase = phase - 360.0 * round((float(phase[0]) - anchor) / 360.0)
        label = case_label(tf, case.name)
        lines.append(line("magnitude", case.name, "trace", label, w, mag, colors[case.name],
                          styles[case.name]))
        lines.append(line("phase", case.name, "trace", None, w, phase, colors[case.name],
                          styles[case.name]))
        if case.margins is not None:
            prefix = f"{label}: " if len(with_margins) > 1 else ""
            texts.append({"axis": "magnitude", "case": case.name,
                          "text": prefix + format_margins(case.margins)})
    traces = [ln for ln in lines if ln["role"] == "trace"]
    ws = [ln["x"] for ln in traces if ln["x"].size]
    xlim = pair(fig.get("xlim")) or ((min(float(w.min()) for w in ws),
                                      max(float(w.max()) for w in ws)) if ws else None)
    refs = {"magnitude": [0.0], "phase": [-180.0]} if loop else {"magnitude": [], "phase": []}
    lims = {}
    for axis in ("magnitude", "phase"):
        ys = [ln["y"] for ln in traces if ln["axis"] == axis] + [np.array(refs[axis])]
        lims[axis] = limits(ys) or (-1.0, 1.0)
    if pair(fig.get("ylim")):
        lims["magnitude"] = pair(fig.get("ylim"))
    if loop and xlim is not None:
        span = np.array(xlim)
        lines.append(line("magnitude", None, "reference", None, span, np.zeros(2), "0.4", ":"))
        lines.append(line("phase", None, "reference", None, span, np.full(2, -180.0),
                          "0.4", ":"))
    for text, omega in (fig.get("marks") or {}).items():
        for axis in ("magnitude", "phase"):
            lines.append(line(axis, None, "mark", f"{text}" if axis == "magnitude" else None,
                              [float(omega)] * 2, list(lims[axis]), REFERENCE_COLOR, "-.",
                              zorder=3.0))
    who = {c: case_label(tf, c) for c in tf.case_order}
    notes: dict[str, list[str]] = {}
    for axis, word in (("magnitude", "magnitude"), ("phase", "phase")):
        on_axis = [ln for ln in lines if ln["axis"] == axis]
        for idx, note in separate_coinciding(on_axis, xlim, lims[axis], who=who, x_word="ω",
                                             x_unit="rad/s").items():
            notes.setdefault(on_axis[idx]["case"], []).append(f"{word} {note}")
    _same_style_per_case(lines, styles)
    for ln in lines:
        if ln["role"] == "trace" and ln.get("label") and ln["case"] in notes:
            ln["label"] += _note_text(notes[ln["case"]])
    axes = [{"id": "magnitude", "xlabel": "ω [rad/s]", "ylabel": f"|{resp}| [dB]",
             "xscale": "log", "xlim": xlim, "ylim": lims["magnitude"], "aspect": None,
             "legend": True, "legend_loc": fig.get("legend_loc")},
            {"id": "phase", "xlabel": "ω [rad/s]", "ylabel": f"∠{resp} [deg]", "xscale": "log",
             "xlim": xlim, "ylim": lims["phase"], "aspect": None, "legend": False}]
    return {"axes": axes, "lines": lines, "texts": texts}


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------

# Line widths and marker sizes by role (colours and styles travel in the figure data).
_ROLE_STYLE: dict[str, dict[str, Any]] = {
    "trace": {},
    "mirror": {"linewidth": 1.0},
    # drawn whole where they sit on the axis edge (the end of the data)
    "divergence": {"markersize": 8.0, "zorder": 5, "clip_on": False},
    "unit_circle": {"linewidth": 0.9},
    "critical_point": {"markersize": 11.0, "markeredgewidth": 1.8, "zorder": 6},
    "reference": {"linewidth": 0.9},
    "mark": {"linewidth": 0.9},
    "clipped": {"markersize": 7.0, "zorder": 5, "clip_on": False},
    "nominal": {"linewidth": 2.0, "zorder": 4},
    "nominal_margin": {"linewidth": 1.6, "zorder": 4},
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
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=fmt, dpi=DPI, metadata=dict(SAVE_METADATA[fmt]))
