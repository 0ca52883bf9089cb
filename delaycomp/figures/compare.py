"""The overlay of two runs (``delaycomp compare A.h5 B.h5``): one signal of every compared case
from both files, A solid and B dashed in the case's colour, and B − A below it.

Like Simulink's Data Inspector comparison: the table of metric differences is
:func:`delaycomp.traces.compare.comparison_text`; this draws the signal.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from ..atomic_files import atomic_path
from ..errors import TraceError
from ..traces import TraceFile
from ..traces.compare import Comparison, compare_traces, signal_difference
from .common import case_colors, line, signal_label
from .plots import FORMATS, render_figure
from .rules import finish_legends, limits
from .style import DPI, SAVE_METADATA, project_style

__all__ = ["compare_figure_data", "plot_compare"]

# Largest |y| an axis shows: matplotlib's tick locator overflows (``arange: cannot compute
# length``) on an axis spanning ~1e308; values beyond are drawn cut at the axis edge.
_MAX_SHOWN = 1e300


def _shown_limits(values: list) -> tuple[float, float] | None:
    """None (matplotlib's own limits) for an axis drawing ``values``, unless some finite value
    is beyond ±:data:`_MAX_SHOWN`: then :func:`~.rules.limits` within ±:data:`_MAX_SHOWN`."""
    lim = limits(values)
    if lim is None or max(abs(lim[0]), abs(lim[1])) <= _MAX_SHOWN:
        return None
    lo, hi = (min(max(v, -_MAX_SHOWN), _MAX_SHOWN) for v in lim)
    if hi <= lo:  # all beyond one edge: a band at that edge
        return (lo - 0.05 * abs(lo), lo) if lo > 0 else (lo, lo + 0.05 * abs(lo))
    return (lo, hi)


def compare_figure_data(a: str | os.PathLike | TraceFile | Comparison,
                        b: str | os.PathLike | TraceFile | None = None, *, signal: str = "y",
                        cases: list[str] | tuple[str, ...] | None = None) -> dict[str, Any]:
    """Figure data (as :func:`~delaycomp.figures.figure_data`) of the overlay: axis ``signal``
    with each compared case's A (solid) and B (dashed) line, axis ``diff`` with B − A on A's
    time grid.

    Parameters
    ----------
    a, b : path-like or TraceFile, or a Comparison as ``a`` (``b`` None)
    signal : str
    cases : list of str, optional

    Raises
    ------
    TraceError
        As :func:`~delaycomp.traces.compare.compare_traces`, or no compared case records
        ``signal`` in both files.
    """
    if isinstance(a, Comparison):
        comp = a
    elif b is None:
        raise TypeError("compare_figure_data(a, b): b (the second trace file) is missing")
    else:
        comp = compare_traces(a, b, signal=signal, cases=cases)
    fa, fb, signal = comp.a, comp.b, comp.signal
    colors = case_colors(fa, comp.cases)
    lines: list[dict[str, Any]] = []
    drawn = []
    for name in comp.cases:
        ca, cb = fa.cases[name], fb.cases[name]
        if signal not in ca.signals or signal not in cb.signals:
            continue
        drawn.append(name)
        color = colors[name]
        lines.append(line("signal", name, "trace", f"{name} (A)", ca.t, ca.signals[signal],
                          color))
        lines.append(line("signal", name, "trace", f"{name} (B)", cb.t, cb.signals[signal],
                          color, "--"))
        d = signal_difference(ca, cb, signal)
        if d is not None:
            lines.append(line("diff", name, "trace", None, d[0], d[1], color))
    if not drawn:
        have = sorted({s for c in comp.cases for s in fa.cases[c].signals})
        raise TraceError(f"signal {signal!r} is not recorded in both {fa.path} and {fb.path} "
                         f"for any compared case (A records: {', '.join(have) or 'none'})")
    unit = next((fa.cases[c].units.get(signal, "") for c in drawn), "")
    shown_unit = f" [{unit}]" if unit and "units" not in unit else ""  # as signal_label
    axes: list[dict[str, Any]] = [
        {"id": "signal", "xlabel": "t [s]", "ylabel": signal_label(signal, unit),
         "legend": True},
        {"id": "diff", "xlabel": "t [s]", "ylabel": f"B − A: {signal}{shown_unit}"}]
    for ax in axes:
        ax["ylim"] = _shown_limits([ln["y"] for ln in lines if ln["axis"] == ax["id"]])
    title = (f"A: {fa.scenario} ({fa.path.name}) vs B: {fb.scenario} ({fb.path.name})"
             if fa.scenario != fb.scenario or fa.path.name != fb.path.name else
             f"{fa.scenario}: A vs B")
    data = {"scenario": fa.scenario, "kind": "time", "title": title, "axes": axes,
            "lines": lines, "texts": [], "cases": drawn, "layout": {"height_ratios": [2, 1]}}
    finish_legends(data)  # many cases: the legend goes beside the axes
    return data


def _stem(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text) or "x"


def plot_compare(a: str | os.PathLike | TraceFile, b: str | os.PathLike | TraceFile,
                 out_dir: str | os.PathLike, *, signal: str = "y",
                 cases: list[str] | tuple[str, ...] | None = None,
                 formats: tuple[str, ...] = ("png",)) -> tuple[Comparison, list[Path]]:
    """Compare two trace files and draw the overlay into ``out_dir``.

    The figure is ``<out_dir>/compare_<A scenario>[_vs_<B scenario>]_<signal>.<format>``,
    written atomically (with the umask's mode).

    Returns
    -------
    (Comparison, list of Path)
        The comparison (print it with :func:`~delaycomp.traces.compare.comparison_text`) and
        the files written.
    """
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise ValueError(f"unsupported figure format(s) {', '.join(map(repr, bad))} "
                         f"(supported: {', '.join(FORMATS)})")
    comp = compare_traces(a, b, signal=signal, cases=cases)
    data = compare_figure_data(comp)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = comp.a.scenario if comp.a.scenario == comp.b.scenario else \
        f"{comp.a.scenario}_vs_{comp.b.scenario}"
    stem = f"compare_{_stem(names)}_{_stem(signal)}"
    written = []
    with project_style():
        fig = render_figure(data)
        for fmt in formats:
            target = out / f"{stem}.{fmt}"
            with atomic_path(target) as tmp:
                fig.savefig(tmp, format=fmt, dpi=DPI, metadata=dict(SAVE_METADATA[fmt]))
            written.append(target)
    return comp, written
