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

Each cell is a filled rectangle (figure data ``patches``) on categorical axes, labelled with
its median (IAE − τ)/IAE₀, or "bounded/samples" where some diverged. :func:`map_cells` returns
the numbers each cell is coloured from; ``figure_data`` carries them as ``"cells"`` (tests
compare them with the file's statuses).
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import numpy as np

from ..errors import TraceError
from ..traces import TraceFile
from .plots import register_kind

__all__ = ["CATEGORIES", "map_cells", "scheme_of", "tolerated_delays"]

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
    from ..traces import read_sweep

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


def tolerated_delays(cells: list[dict]) -> str:
    """"15/15/10/5 s at u = 0/5/10/20 %": per uncertainty level (cells of one scheme, from
    :func:`map_cells`), the largest τ up to which every sample at every smaller τ stayed
    bounded ("–": not even the smallest)."""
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
    return f"{'/'.join(parts)} s at u = {'/'.join(f'{100 * u:g}' for u in us)} %"


def _cell_text(c: dict) -> str:
    """What a cell says: its performance number, or how many samples stayed bounded."""
    cat = c["category"]
    if cat in ("partly", "unstable"):
        return f"{c['n_ok']}/{c['n']}"
    if cat == "error":
        return "error"
    perf = c["perf"]
    if not math.isfinite(perf):
        return "n/a"
    return f"{perf:.1f}" if perf < 10 else ">10" if cat == "bad" else f"{perf:.0f}"


@register_kind("delay_map")
def _delay_map(tf: TraceFile) -> dict[str, Any]:
    from ..traces import read_sweep

    fig = tf.figure
    data = read_sweep(tf.path, max_rows=0)
    cells = map_cells(tf, data)
    labels = fig.get("labels") or {}
    schemes: dict[str, list[dict]] = {}
    first_case: dict[str, str] = {}
    for c in cells:
        schemes.setdefault(c["scheme"], []).append(c)
        first_case.setdefault(c["scheme"], c["case"])
    # categorical axes: one equal cell per delay and per uncertainty level (the grid is not
    # evenly spaced; equal cells read as a table), ticks labelled with the values
    taus = sorted({c["tau"] for c in cells})
    us = sorted({c["uncertainty"] for c in cells})
    tx = {t: k for k, t in enumerate(taus)}
    uy = {u: k for k, u in enumerate(us)}
    axes, lines, patches = [], [], []
    for scheme, sc_cells in schemes.items():
        title = str(labels.get(first_case[scheme], scheme))
        axes.append({"id": scheme, "xlabel": "delay τ [s]", "ylabel": f"{title}\nu [%]",
                     "xscale": "linear", "xlim": (-0.5, len(taus) - 0.5),
                     "ylim": (-0.5, len(us) - 0.5), "aspect": None, "legend": True,
                     "legend_outside": True, "grid": False,
                     "xticks": (list(range(len(taus))), [f"{t:g}" for t in taus]),
                     "yticks": (list(range(len(us))), [f"{100 * u:g}" for u in us])})
        lines.append({"axis": scheme, "case": None, "role": "summary",
                      "label": f"all bounded up to τ = {tolerated_delays(sc_cells)}",
                      "x": np.array([np.nan]),
                      "y": np.array([np.nan]), "color": "white", "linestyle": "none",
                      "marker": None})
        seen = set()
        for c in sc_cells:
            x, y = tx[c["tau"]], uy[c["uncertainty"]]
            cat = c["category"]
            patches.append({"axis": scheme, "case": c["case"], "role": "cell",
                            "x0": x - 0.5, "x1": x + 0.5, "y0": y - 0.5, "y1": y + 0.5,
                            "color": _COLOR[cat], "text": _cell_text(c),
                            "text_color": "white" if cat in ("good", "unstable") else "black"})
            seen.add(cat)
        for key, color, text in CATEGORIES:  # legend: the categories this map shows
            if key in seen:
                lines.append({"axis": scheme, "case": None, "role": "legend",
                              "label": text, "x": np.array([np.nan]), "y": np.array([np.nan]),
                              "color": color, "linestyle": "none", "marker": "s"})
    n_per = int(data.attrs.get("n_per_point", 1))
    title = str(fig.get("title") or f"{data.scenario}: delay × uncertainty")
    sub = (f"{n_per} sample(s) per cell; u: every plant coefficient ×(1 + δ), δ ~ U(−u, u)\n"
           f"cell: median (IAE − τ)/IAE₀ (IAE₀: the smallest nominal IAE at τ = 0), or "
           f"bounded/samples")
    return {"kind": "time", "sweep_kind": "delay_map", "axes": axes, "lines": lines,
            "patches": patches, "texts": [], "title": f"{title}\n{sub}", "cells": cells,
            "layout": {"figsize": (10.0, 1.35 * len(axes) + 1.0), "sharex": True}}
