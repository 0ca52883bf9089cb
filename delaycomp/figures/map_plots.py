"""The delay × plant-uncertainty map of a time sweep (``sweep.figure: delay_map``).

``"delay_map"``
    One small map per compensator scheme, stacked: delay τ (s) across, relative plant
    uncertainty u (%) up; each cell is one (τ, u) grid point and its colour says how the
    samples there ended: all diverged, some diverged, or all bounded with how well they track —
    the IAE of e = r − y beyond the dead time, (IAE − τ)/IAE₀, IAE₀ the smallest nominal IAE of a
    τ = 0 case (the delay-free loop; the ideal Smith predictor gives 1). Each map's legend says
    up to which delay every sample stayed bounded, per uncertainty level.

The sweep is laid out as in ``configs/maps.yaml``: one case per scheme and delay, named
``<scheme>_t<τ>`` (τ itself is read from the case's frozen ``delay.tau``), and a grid over
``uncertainty`` (``sweep/params/uncertainty.relative``; without it every sample is u = 0). The
scheme's title is the figure label of its first case (else the scheme name).

Figure data holds lines only, so a cell is drawn as one dense zig-zag line filling its rectangle
(the renderer draws nothing else). :func:`map_cells` returns the numbers each cell is coloured
from; ``figure_data`` carries them as ``"cells"`` (tests compare them with the file's statuses).
"""

from __future__ import annotations

import itertools
import json
import math
import re
from typing import Any

import numpy as np

from ..errors import TraceError
from ..traces import TraceFile
from .plots import register_kind

__all__ = ["CATEGORIES", "map_cells", "scheme_of"]

#: Cell categories, in legend order: (key, colour, legend text).
CATEGORIES = (
    ("good", "#1a9850", "bounded, (IAE − τ)/IAE₀ ≤ 1.5"),
    ("fair", "#a6d96a", "bounded, ≤ 3"),
    ("poor", "#fee08b", "bounded, ≤ 10"),
    ("bad", "#c2a5cf", "bounded, > 10 (not tracking)"),
    ("partly", "#fc8d59", "some samples diverged"),
    ("unstable", "#b2182b", "all samples diverged"),
    ("error", "#7f7f7f", "error / not run"),
)
_COLOR = {k: c for k, c, _ in CATEGORIES}
_TEXT = {k: t for k, _, t in CATEGORIES}
_NAME = re.compile(r"^(?P<scheme>.+)_t(?P<tau>[0-9p.]+)$")
_STROKES_PER_AXIS = 70  # zig-zag strokes per axis height: dense enough to look filled


def scheme_of(case: str) -> str:
    """``"dob_sp_t10"`` → ``"dob_sp"`` (a name without ``_t<τ>`` is its own scheme)."""
    m = _NAME.match(case)
    return m.group("scheme") if m else case


def _tau(attrs: dict) -> float:
    spec = json.loads(attrs.get("frozen_spec_json") or "{}")
    tau = 0.0
    for key in ("delay", "output_delay"):
        block = spec.get(key) or {}
        if isinstance(block.get("tau"), (int, float)):
            tau += float(block["tau"])
    return tau


def _iae0(tf: TraceFile, taus: dict[str, float]) -> float:
    vals = []
    for name, tau in taus.items():
        c = tf.cases.get(name)
        if tau == 0.0 and c is not None and c.metrics:
            v = c.metrics.get("iae")
            if v is not None and math.isfinite(float(v)) and float(v) > 0:
                vals.append(float(v))
    return min(vals) if vals else 1.0


def _category(n: int, n_ok: int, n_div: int, perf: float) -> str:
    if n == 0 or n_ok + n_div == 0:
        return "error"
    if n_ok == 0:
        return "unstable"
    if n_div > 0 or n_ok < n:
        return "partly"
    if not math.isfinite(perf) or perf > 10:
        return "bad"
    return "good" if perf <= 1.5 else "fair" if perf <= 3 else "poor"


def map_cells(tf: TraceFile, data=None) -> list[dict[str, Any]]:
    """One entry per (case, uncertainty level): the counts and performance a cell shows.

    Keys: ``scheme``, ``case``, ``tau`` (s), ``uncertainty`` (fraction), ``n``, ``n_ok``,
    ``n_diverged``, ``n_error``, ``stable_share`` (n_ok / n), ``perf`` (median over the ok
    samples of (IAE − τ)/IAE₀; NaN when none), ``category`` (a key of :data:`CATEGORIES`).
    """
    from ..sweeps.store import read_sweep

    data = data or read_sweep(tf.path, max_rows=0)
    if data.kind != "time":
        raise TraceError(f"{tf.path}: a delay_map figure needs a time sweep, this is a "
                         f"{data.kind} sweep")
    level = data.parameters.get("uncertainty.relative")
    level = np.zeros(data.n) if level is None else np.asarray(level, float)
    levels = sorted(set(np.round(level, 12).tolist()))
    taus = {name: _tau(c.attrs) for name, c in data.cases.items()}
    iae0 = _iae0(tf, taus)
    cells = []
    for name, c in data.cases.items():
        iae = np.asarray(c.metrics.get("iae", np.full(data.n, np.nan)), float)
        for u in levels:
            at = np.isclose(level, u, rtol=0, atol=1e-12)
            st = c.status[at]
            ok = st == "ok"
            n_ok, n_div = int(ok.sum()), int(np.sum(st == "diverged"))
            perf_v = (iae[at][ok] - taus[name]) / iae0
            perf_v = perf_v[np.isfinite(perf_v)]
            perf = float(np.median(perf_v)) if perf_v.size else math.nan
            cells.append({"scheme": scheme_of(name), "case": name, "tau": taus[name],
                          "uncertainty": float(u), "n": int(at.sum()), "n_ok": n_ok,
                          "n_diverged": n_div, "n_error": int(np.sum(st == "error")),
                          "stable_share": n_ok / int(at.sum()) if at.any() else math.nan,
                          "perf": perf, "category": _category(int(at.sum()), n_ok, n_div,
                                                              perf)})
    return cells


def _edges(values: list[float]) -> list[tuple[float, float]]:
    """Cell extents around sorted ``values``: midpoints between neighbours, half a step out."""
    v = sorted(values)
    if len(v) == 1:
        half = max(0.5, 0.5 * abs(v[0]))
        return [(v[0] - half, v[0] + half)]
    mids = [(a + b) / 2 for a, b in itertools.pairwise(v)]
    lo = [v[0] - (mids[0] - v[0]), *mids]
    hi = [*mids, v[-1] + (v[-1] - mids[-1])]
    return list(zip(lo, hi, strict=True))


def _fill(x0, x1, y0, y1, step):
    k = max(2, math.ceil((y1 - y0) / step) + 1)
    ys = np.linspace(y0, y1, k)
    even = np.arange(k) % 2 == 0  # boustrophedon: left→right, up, right→left, up, …
    x = np.column_stack([np.where(even, x0, x1), np.where(even, x1, x0)])
    y = np.column_stack([ys, ys])
    return x.ravel(), y.ravel()


def _tolerance(cells: list[dict]) -> str:
    """"bounded up to τ = 15/15/10/5 s at u = 0/5/10/20 %" (every sample, every smaller τ)."""
    by_u: dict[float, list[dict]] = {}
    for c in cells:
        by_u.setdefault(c["uncertainty"], []).append(c)
    parts, us = [], sorted(by_u)
    for u in us:
        best = None
        for c in sorted(by_u[u], key=lambda c: c["tau"]):
            if c["n"] and c["n_ok"] == c["n"]:
                best = c["tau"]
            else:
                break
        parts.append("–" if best is None else f"{best:g}")
    return (f"all bounded up to τ = {'/'.join(parts)} s at u = "
            f"{'/'.join(f'{100 * u:g}' for u in us)} %")


@register_kind("delay_map")
def _delay_map(tf: TraceFile) -> dict[str, Any]:
    from ..sweeps.store import read_sweep

    fig = tf.figure
    data = read_sweep(tf.path, max_rows=0)
    cells = map_cells(tf, data)
    labels = fig.get("labels") or {}
    schemes: dict[str, list[dict]] = {}
    first_case: dict[str, str] = {}
    for c in cells:
        schemes.setdefault(c["scheme"], []).append(c)
        first_case.setdefault(c["scheme"], c["case"])
    taus = sorted({c["tau"] for c in cells})
    us = sorted({100 * c["uncertainty"] for c in cells})
    tx, uy = dict(zip(taus, _edges(taus), strict=True)), dict(zip(us, _edges(us), strict=True))
    x_lo, x_hi = tx[taus[0]][0], tx[taus[-1]][1]
    y_lo, y_hi = uy[us[0]][0], uy[us[-1]][1]
    step = (y_hi - y_lo) / _STROKES_PER_AXIS
    axes, lines = [], []
    for scheme, sc_cells in schemes.items():
        title = str(labels.get(first_case[scheme], scheme))
        axes.append({"id": scheme, "xlabel": "delay τ [s]", "ylabel": f"{title}\nu [%]",
                     "xscale": "linear", "xlim": (x_lo, x_hi + 1.15 * (x_hi - x_lo)),
                     "ylim": (y_lo, y_hi), "aspect": None, "legend": True,
                     "legend_loc": "center right"})
        lines.append({"axis": scheme, "case": None, "role": "summary",
                      "label": _tolerance(sc_cells), "x": np.array([np.nan]),
                      "y": np.array([np.nan]), "color": "white", "linestyle": "none",
                      "marker": None})
        seen = set()
        for c in sc_cells:
            (a, b), (lo, hi) = tx[c["tau"]], uy[100 * c["uncertainty"]]
            gx, gy = 0.04 * (b - a), 0.04 * (hi - lo)
            x, y = _fill(a + gx, b - gx, lo + gy, hi - gy, step)
            cat = c["category"]
            lines.append({"axis": scheme, "case": c["case"], "role": "cell",
                          "label": None, "x": x, "y": y, "color": _COLOR[cat],
                          "linestyle": "-", "marker": None})
            seen.add(cat)
        for key, color, text in CATEGORIES:  # legend: the categories this map shows
            if key in seen:
                lines.append({"axis": scheme, "case": None, "role": "legend",
                              "label": text, "x": np.array([np.nan]), "y": np.array([np.nan]),
                              "color": color, "linestyle": "-", "marker": "s"})
    n_per = int(data.attrs.get("n_per_point", 1))
    title = str(fig.get("title") or f"{data.scenario}: delay × uncertainty")
    sub = (f"{n_per} sample(s) per cell (u: every plant coefficient ×(1 + δ), δ ~ U(−u, u)); "
           f"IAE₀ = IAE of the delay-free loop")
    return {"kind": "time", "sweep_kind": "delay_map", "axes": axes, "lines": lines,
            "texts": [], "title": f"{title}\n{sub}", "cells": cells,
            "layout": {"figsize": (8.0, 1.45 * len(axes) + 0.9), "sharex": True}}
