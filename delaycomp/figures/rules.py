"""The rules every figure kind follows, on figure data (no pixels): the scale set by the curves a
caption is about, clipping with a note, no curve hidden under another, legends clear of data.

Method: docs/methods/figures.md ("What a figure must let a reader see")
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "COINCIDE_TOL",
    "INSIDE",
    "LEGEND_MAX_INSIDE",
    "MIN_SHARE",
    "clamp_inside",
    "coincide_mask",
    "finish_legends",
    "format_value",
    "legend_entries",
    "limits",
    "separate_coinciding",
    "visible_mask",
]

#: Two curves coincide where they are closer than this share of the axis span (about the width
#: of a 1.4 pt line on a 140 pt high axis).
COINCIDE_TOL = 0.01
#: A curve is drawn on top, dashed, once this share of its visible samples lies on another.
MIN_SHARE = 0.1
#: ... and its legend says it coincides from this share on.
FULL_SHARE = 0.98
#: Markers of clipped or diverged curves sit this share of the span inside the axis edge.
INSIDE = 0.04
#: Legends with more entries than this go outside the axes (right of them).
LEGEND_MAX_INSIDE = 5

_DASHES = ("--", "-.", ":")


def limits(values: Iterable[np.ndarray], pad: float = 0.06) -> tuple[float, float] | None:
    """``(low, high)`` of the finite values, widened by ``pad`` of the span on each side (a
    flat curve gets ±5 % of its level, or ±0.5); None when nothing is finite."""
    parts = [np.asarray(v, float).ravel() for v in values]
    finite = np.concatenate([p[np.isfinite(p)] for p in parts]) if parts else np.zeros(0)
    if finite.size == 0:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    span = hi - lo
    if span <= 1e-12 * max(1.0, abs(lo), abs(hi)):
        half = 0.05 * abs(lo) or 0.5
        return (lo - half, hi + half)
    return (lo - pad * span, hi + pad * span)


def clamp_inside(v: float, lim: tuple[float, float], inside: float = INSIDE) -> float:
    """``v`` if it lies within ``lim``, else the point ``inside`` of the span within the edge it
    passed (where a marker stays visible inside the axes)."""
    lo, hi = lim
    margin = inside * (hi - lo)
    if not math.isfinite(v):
        return hi - margin
    return float(min(max(v, lo + margin), hi - margin)) if not lo <= v <= hi else float(v)


def format_value(v: float) -> str:
    """A value for a note: 3 significant digits, ``−9.8e3`` style from 10⁴ on, a true minus."""
    if not math.isfinite(v):
        return "∞" if v > 0 else "−∞" if v < 0 else "NaN"
    a = abs(v)
    if a >= 1e4 or (0 < a < 1e-3):
        exp = math.floor(math.log10(a))
        text = f"{v / 10 ** exp:.2g}e{exp}"
    elif a >= 100:
        text = f"{v:.0f}"
    else:
        text = f"{v:.3g}"
    return text.replace("-", "−")


def visible_mask(x: np.ndarray, y: np.ndarray, xlim: Sequence[float] | None,
                 ylim: Sequence[float] | None) -> np.ndarray:
    """Samples of a line that are finite and inside the axis limits (None: no limit)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if xlim is not None:
        ok &= (x >= min(xlim)) & (x <= max(xlim))
    if ylim is not None:
        ok &= (y >= min(ylim)) & (y <= max(ylim))
    return ok


def coincide_mask(x: np.ndarray, y: np.ndarray, xo: np.ndarray, yo: np.ndarray,
                  tol: float) -> np.ndarray:
    """Samples of the line (x, y) that lie within ``tol`` of the line (xo, yo) (interpolated at
    x, inside its x range; x increasing)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    xo, yo = np.asarray(xo, float), np.asarray(yo, float)
    out = np.zeros(x.shape, bool)
    good = np.isfinite(xo) & np.isfinite(yo)
    if good.sum() < 2 or x.size == 0:
        return out
    xo, yo = xo[good], yo[good]
    inside = (x >= xo[0]) & (x <= xo[-1]) & np.isfinite(y)
    if not inside.any():
        return out
    # a NaN in the other line is a gap: no coincidence across it
    other = np.interp(x[inside], xo, yo)
    out[inside] = np.abs(y[inside] - other) <= tol
    return out


def _share(mask: np.ndarray, visible: np.ndarray) -> float:
    n = int(visible.sum())
    return float(np.sum(mask & visible)) / n if n else 0.0


def _tail_start(x: np.ndarray, mask: np.ndarray, visible: np.ndarray) -> float | None:
    """The x from which every visible sample coincides, when that tail holds ≥ MIN_SHARE."""
    idx = np.flatnonzero(visible)
    if idx.size == 0:
        return None
    bad = idx[~mask[idx]]
    start = idx[0] if bad.size == 0 else (idx[idx > bad[-1]][0] if np.any(idx > bad[-1])
                                          else None)
    if start is None or np.sum(idx >= start) < MIN_SHARE * idx.size:
        return None
    return float(x[start])


def separate_coinciding(lines: list[dict[str, Any]], xlim, ylim, *, who: dict[str, str],
                        x_word: str = "t", x_unit: str = "s") -> dict[int, str]:
    """Keep every curve of one axis visible where curves coincide.

    For each pair of ``lines`` (role ``trace``) that share at least :data:`MIN_SHARE` of a
    curve's visible samples (within :data:`COINCIDE_TOL` of the axis span), the more covered
    curve of the two is drawn on top (``zorder``), in a dash pattern the other does not use.
    Returns line index (in ``lines``) → note for its legend: "coincides with …" when it lies on
    the other over ≥ 98 % of its visible samples, "coincides with … from t ≈ 52 s" when a final
    stretch of it does. ``who``: case → legend text.
    """
    notes: dict[int, str] = {}
    if ylim is None:
        return notes
    tol = COINCIDE_TOL * abs(ylim[1] - ylim[0])
    idx = [i for i, ln in enumerate(lines) if ln["role"] == "trace"]
    for i in idx:
        lines[i].setdefault("zorder", 2.0 + 0.001 * i)
    vis = {i: visible_mask(lines[i]["x"], lines[i]["y"], xlim, ylim) for i in idx}
    for k, j in enumerate(idx):
        for i in idx[:k]:
            a, b = lines[i], lines[j]
            if a.get("case") == b.get("case"):
                continue
            on_a = coincide_mask(a["x"], a["y"], b["x"], b["y"], tol)
            on_b = coincide_mask(b["x"], b["y"], a["x"], a["y"], tol)
            sa, sb = _share(on_a, vis[i]), _share(on_b, vis[j])
            if max(sa, sb) < MIN_SHARE:
                continue
            # the more covered one goes on top, dashed (the later one on a tie)
            top, bottom, s_top, on_top = (i, j, sa, on_a) if sa > sb + 0.05 else (j, i, sb, on_b)
            t, bot = lines[top], lines[bottom]
            t["zorder"] = max(float(t["zorder"]), float(bot["zorder"]) + 0.01)
            if t["linestyle"] in ("-", bot["linestyle"]):
                t["linestyle"] = next(d for d in _DASHES if d != bot["linestyle"])
            other = who.get(bot.get("case"), bot.get("label") or str(bot.get("case")))
            if s_top >= FULL_SHARE:
                notes[top] = f"coincides with {other}"
            elif top not in notes:
                start = _tail_start(np.asarray(t["x"], float), on_top, vis[top])
                if start is not None:
                    notes[top] = f"coincides with {other} from {x_word} ≈ {start:.3g} {x_unit}"
    return notes


def legend_entries(data: dict[str, Any], axis: str) -> list[str]:
    """The legend texts axis ``axis`` of figure data shows (labelled lines, in order)."""
    return [ln["label"] for ln in data["lines"] if ln["axis"] == axis and ln.get("label")]


def finish_legends(data: dict[str, Any]) -> None:
    """Legends with more than :data:`LEGEND_MAX_INSIDE` entries go outside the axes (right of
    them), and then every legend of the figure does, so that the axes keep one width. Inside,
    ``render_figure`` puts a legend in a corner no line crosses (outside if none is free)."""
    shown = [a for a in data["axes"] if a.get("legend") and legend_entries(data, a["id"])]
    if any(a.get("legend_outside") or len(legend_entries(data, a["id"])) > LEGEND_MAX_INSIDE
           for a in shown):
        for a in shown:
            a["legend_outside"] = True
