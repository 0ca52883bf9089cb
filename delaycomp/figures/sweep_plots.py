"""Figure kinds of sweep files (``delaycomp sweep``), drawn from the file alone.

``nyquist_overlay`` (frequency sweeps, figs 5.4 and 5.8) and ``sweep_time`` (time sweeps).

Method: docs/methods/figures.md
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import TraceError
from ..traces import TraceFile
from .common import (
    DEFAULT_VIEW_RADIUS,
    NyquistOptions,
    SweepTimeOptions,
    case_colors,
    figure_kind,
    format_margins,
    line,
    padded,
    pair,
    signal_label,
)
from .rules import separate_coinciding
from .style import REFERENCE_COLOR

#: The nominal loop of an overlay, drawn over the coloured samples.
NOMINAL_COLOR = REFERENCE_COLOR
#: The critical point −1.
CRITICAL_COLOR = REFERENCE_COLOR

__all__ = ["CRITICAL_COLOR", "MAX_CURVES", "NOMINAL_COLOR", "OVERLAY_LAYOUT", "histogram_outline"]

#: Samples drawn at most per case (all are in the file; beyond this the figure only gets
#: slower, not more informative).
MAX_CURVES = 500

#: Layout the overlay asks for (``figsize`` in inches, axis ``height_ratios``): the Nyquist plane
#: larger than the two histograms. ``render_figure`` stacks equal axes today and ignores them.
OVERLAY_LAYOUT = {"figsize": (6.4, 9.0), "height_ratios": (2.4, 1.0, 1.0), "sharex": False}


def histogram_outline(values: np.ndarray, bins: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """The outline of a histogram of the finite ``values`` as a step line (x, y).

    Returns empty arrays when no value is finite; a single distinct value gets one bar of
    width 1 % of its magnitude (or 1).
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return np.zeros(0), np.zeros(0)
    lo, hi = float(v.min()), float(v.max())
    if hi - lo <= 1e-12 * max(1.0, abs(lo)):
        half = 0.005 * max(1.0, abs(lo))
        lo, hi = lo - half, hi + half
    counts, edges = np.histogram(v, bins=bins, range=(lo, hi))
    x = np.repeat(edges, 2)
    y = np.concatenate([[0.0], np.repeat(counts.astype(float), 2), [0.0]])
    return x, y


def _hist_xlim(lines: list[dict[str, Any]], axis: str) -> tuple[float, float] | None:
    """The histogram's x-range: every bin and the nominal margin, with a little room."""
    xs = [ln["x"] for ln in lines if ln["axis"] == axis and ln["x"].size]
    return padded(np.concatenate(xs), 0.03) if xs else None


def _alpha(color: str, n: int) -> str:
    """``color`` with an alpha that keeps 100 overlaid curves readable."""
    import matplotlib.colors as mcolors

    a = float(np.clip(6.0 / max(n, 1), 0.08, 0.6))
    return mcolors.to_hex(mcolors.to_rgba(color, a), keep_alpha=True)


def _read(tf: TraceFile, rows: int):
    from ..traces import read_sweep

    return read_sweep(tf.path, max_rows=rows)


def _pct(share: float) -> str:
    return "n/a" if not math.isfinite(share) else f"{100 * share:.3g} %"


@figure_kind("nyquist_overlay", options=NyquistOptions, sweep=True,
             summary="every sample's Nyquist curve over the nominal one; histograms of GM and PM")
def _nyquist_overlay(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    data = _read(tf, MAX_CURVES)
    if data.kind != "frequency":
        raise TraceError(f"{tf.path}: a nyquist_overlay figure needs a frequency sweep, this is "
                         f"a {data.kind} sweep")
    names = list(data.cases)
    colors = case_colors(tf, names)
    labels = fig.get("labels") or {}
    radius = float(fig.get("view_radius") or DEFAULT_VIEW_RADIUS)
    lines, texts, view = [], [], []
    unstable_txt = []
    for name in names:
        c = data.cases[name]
        color = colors[name]
        label = str(labels.get(name, name))
        # one case: plain legend entries; several: each names its case
        who = f"{label}: " if len(names) > 1 else ""
        L = np.where(np.isfinite(c.L), c.L, complex(np.nan, np.nan)) if c.L is not None \
            else np.zeros((0, 0), complex)
        thin = _alpha(color, L.shape[0])
        shown = (f"{data.n} perturbed loops" if L.shape[0] == data.n
                 else f"{L.shape[0]} of {data.n} perturbed loops")
        for j in range(L.shape[0]):
            lines.append(line("nyquist", name, "sample", who + shown if j == 0 else None,
                               L[j].real, L[j].imag, thin))
            lines.append(line("nyquist", name, "sample", None, L[j].real, -L[j].imag, thin))
            near = L[j][np.abs(L[j]) <= radius]
            view.extend([near, np.conj(near)])
        nominal = tf.cases.get(name)
        if nominal is not None and nominal.frequency and "L" in nominal.frequency:
            # the nominal loop in black and bold over the thin coloured samples
            Ln = np.asarray(nominal.frequency["L"], complex)
            Ln = np.where(np.isfinite(Ln), Ln, complex(np.nan, np.nan))
            lines.append(line("nyquist", name, "nominal", who + "nominal loop (ω > 0; ω < 0 "
                               "dashed)", Ln.real, Ln.imag, NOMINAL_COLOR))
            lines.append(line("nyquist", name, "nominal", None, Ln.real, -Ln.imag,
                               NOMINAL_COLOR, "--"))
            view.extend([Ln[np.abs(Ln) <= radius]])
            if nominal.margins is not None:
                texts.append({"axis": "nyquist", "case": name, "text": f"{who}nominal: "
                              + format_margins(nominal.margins)})
        stable = (np.zeros(0, bool) if c.margins is None or c.margins.stable is None
                  else np.asarray(c.margins.stable, bool))
        valid = c.status == "ok"
        n_bad = int(np.sum(~stable & valid))
        share = n_bad / int(valid.sum()) if valid.any() else math.nan
        prefix = f"{label}: " if len(names) > 1 else ""
        unstable_txt.append(f"{prefix}{n_bad}/{int(valid.sum())} unstable ({_pct(share)})")
        for key, axis, unit in (("gm_db", "gm_hist", "dB"), ("pm_deg", "pm_hist", "deg")):
            v = np.where(valid, np.full(data.n, np.nan) if c.margins is None
                         else getattr(c.margins, key), np.nan)
            x, y = histogram_outline(v)
            lines.append(line(axis, name, "histogram", label if len(names) > 1 else None, x, y,
                               color))
            nominal_v = None if nominal is None or nominal.margins is None else \
                getattr(nominal.margins, key, None)
            if nominal_v is not None and math.isfinite(float(nominal_v)) and y.size:
                # the nominal loop's margin among the samples' (black, dashed)
                lines.append(line(axis, name, "nominal_margin", f"{who}nominal loop: "
                                   f"{float(nominal_v):.1f} {unit}", [float(nominal_v)] * 2,
                                   [0.0, float(y.max())], NOMINAL_COLOR, "--"))
            fin = v[np.isfinite(v)]
            stats = (f"{prefix}{fin.size} samples, {fin.min():.1f} … {fin.max():.1f} {unit}, "
                     f"median {np.median(fin):.1f}" if fin.size else f"{prefix}no finite value")
            n_inf = int(np.sum(np.isinf(v)))
            if n_inf:
                stats += f"; {n_inf} with no crossing (∞)"
            texts.append({"axis": axis, "case": name, "text": stats})
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    circle = np.exp(1j * theta)
    lines.append(line("nyquist", None, "unit_circle", None, circle.real, circle.imag, "0.55",
                       ":"))
    lines.append(line("nyquist", None, "critical_point", "critical point −1", [-1.0], [0.0],
                       CRITICAL_COLOR, "none", marker="+"))
    view.extend([circle, np.array([-1.0 + 0j])])
    pts = np.concatenate([v[np.isfinite(v)] for v in view if v.size])
    xlim = pair(fig.get("xlim")) or padded(pts.real)
    ylim = pair(fig.get("ylim")) or padded(pts.imag)
    title = str(fig.get("title") or f"{data.scenario}: {data.n} Monte Carlo runs")
    resp = str(fig.get("response") or "L(jω)")
    axes = [{"id": "nyquist", "xlabel": f"Re {resp}", "ylabel": f"Im {resp}",
             "xscale": "linear", "xlim": xlim, "ylim": ylim, "aspect": "equal", "legend": True,
             "legend_loc": fig.get("legend_loc")},
            {"id": "gm_hist", "xlabel": "gain margin [dB]", "ylabel": "samples",
             "xscale": "linear", "xlim": _hist_xlim(lines, "gm_hist"), "ylim": None,
             "aspect": None, "legend": True},
            {"id": "pm_hist", "xlabel": "phase margin [deg]", "ylabel": "samples",
             "xscale": "linear", "xlim": _hist_xlim(lines, "pm_hist"), "ylim": None,
             "aspect": None, "legend": True}]
    # "nyquist" as the rendered kind: independent x axes (the histograms do not share the
    # Nyquist plane's) and a label under every axis
    return {"kind": "nyquist", "sweep_kind": "nyquist_overlay", "axes": axes, "lines": lines,
            "texts": texts, "title": f"{title}\n{'; '.join(unstable_txt)}",
            "layout": dict(OVERLAY_LAYOUT)}


@figure_kind("sweep_time", options=SweepTimeOptions, sweep=True,
             summary="every sample's time response over the nominal one")
def _sweep_time(tf: TraceFile) -> dict[str, Any]:
    fig = tf.figure
    data = _read(tf, MAX_CURVES)
    if data.kind != "time":
        raise TraceError(f"{tf.path}: a sweep_time figure needs a time sweep, this is a "
                         f"{data.kind} sweep")
    names = list(data.cases)
    colors = case_colors(tf, names)
    labels = fig.get("labels") or {}
    signals = [s for s in (fig.get("signals") or ["y"])
               if any(s in c.signals for c in data.cases.values())]
    if not signals:
        stored = sorted({s for c in data.cases.values() for s in c.signals})
        if not stored:
            raise TraceError(f"{tf.path}: the sweep stored no signals (sweep.record.signals is "
                             "empty), nothing to draw")
        signals = stored[:1]
    axes, lines, parts = [], [], []
    for k, sig in enumerate(signals):
        axes.append({"id": sig, "xlabel": "t [s]",
                     "ylabel": signal_label(sig, given=fig.get("ylabels") or {}),
                     "xscale": "linear",
                     "legend": k == 0, "legend_loc": fig.get("legend_loc"),
                     "xlim": pair(fig.get("xlim")), "ylim": pair(fig.get("ylim")) if k == 0
                     else None, "aspect": None})
        for name in names:
            c = data.cases[name]
            if sig not in c.signals:
                continue
            label = str(labels.get(name, name))
            rows = c.signals[sig]
            thin = _alpha(colors[name], rows.shape[0])
            for j in range(rows.shape[0]):
                lines.append(line(sig, name, "sample", f"{label}: {data.n} samples"
                                   if j == 0 and k == 0 else None, c.t, rows[j], thin))
            nominal = tf.cases.get(name)
            if nominal is not None and sig in nominal.signals:
                y = np.asarray(nominal.signals[sig], float)
                lines.append(line(sig, name, "nominal", f"{label}: nominal" if k == 0 else None,
                                   nominal.t, np.where(np.isfinite(y), y, np.nan),
                                   colors[name]))
    for name in names:
        c = data.cases[name]
        n_div = int(np.sum(c.status == "diverged"))
        n_err = int(np.sum(c.status == "error"))
        prefix = f"{labels.get(name, name)}: " if len(names) > 1 else ""
        parts.append(f"{prefix}{n_div}/{data.n} diverged ({_pct(n_div / max(1, data.n))})"
                     + (f", {n_err} errors" if n_err else ""))
    xs = [np.asarray(ln["x"], float) for ln in lines if np.size(ln["x"])]
    if xs and not fig.get("xlim"):  # the x-axis ends where the data end
        for ax in axes:
            ax["xlim"] = (min(float(np.nanmin(x)) for x in xs),
                          max(float(np.nanmax(x)) for x in xs))
    for ax in axes:  # the cases' nominal runs stay visible where they coincide
        _separate_nominal(ax, lines, {n: str(labels.get(n, n)) for n in names})
    title = str(fig.get("title") or f"{data.scenario}: {data.n} samples")
    return {"kind": "time", "sweep_kind": "sweep_time", "axes": axes, "lines": lines,
            "texts": [], "title": "\n".join([title, *_status_rows(parts)])}


def _separate_nominal(ax: dict[str, Any], lines: list[dict[str, Any]], who: dict[str, str]) -> None:
    """Nominal runs of different cases that lie on one another: the more covered one on top in
    a dash pattern, its legend saying which it coincides with (the time figures' rule)."""
    nominal = [ln for ln in lines if ln["axis"] == ax["id"] and ln["role"] == "nominal"]
    ys = [np.asarray(ln["y"], float) for ln in lines if ln["axis"] == ax["id"]]
    ys = [y[np.isfinite(y)] for y in ys]
    ys = [y for y in ys if y.size]
    if len(nominal) < 2 or not ys:
        return
    ylim = ax.get("ylim") or (min(float(y.min()) for y in ys), max(float(y.max()) for y in ys))
    view = [dict(ln, role="trace") for ln in nominal]
    notes = separate_coinciding(view, ax.get("xlim"), ylim, who=who)
    for i, (ln, v) in enumerate(zip(nominal, view, strict=True)):
        ln["zorder"], ln["linestyle"] = v["zorder"], v["linestyle"]
        if i in notes and ln.get("label"):
            ln["label"] += f" ({notes[i]})"


def _status_rows(parts: list[str], width: int = 100) -> list[str]:
    """The cases' divergence counts, ``; ``-joined into rows of at most ``width`` characters
    (a part is never split), so a long list is not clipped at the figure's edges."""
    rows: list[str] = []
    for part in parts:
        if rows and len(rows[-1]) + 2 + len(part) <= width:
            rows[-1] += f"; {part}"
        else:
            rows.append(part)
    return rows


