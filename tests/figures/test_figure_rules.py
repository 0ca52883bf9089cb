"""The figure rules of issue 10 §1, checked on every shipped figure through ``figure_data``.

Every config in ``configs/`` is run in fast mode (runs and sweeps, into a temporary folder, once
per module); each rule is then asserted on the data every line is drawn from, and the legends
once on the rendered figure (where they really are). The checks here are written apart from the
figure code's own (``delaycomp.figures.rules``), so they do not share its mistakes.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pytest
import yaml

from delaycomp.figures import figure_data, project_style, render_figure
from delaycomp.figures.map_plots import CATEGORY_COLORS, CATEGORY_HATCHES
from delaycomp.figures.style import CASE_COLORS, OKABE_ITO, THESIS_COLORS
from delaycomp.results import CaseResult, SimResult
from delaycomp.traces import read_traces, write_traces

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = sorted(p.stem for p in (ROOT / "configs").glob("*.yaml"))
_RAW = {c: yaml.safe_load((ROOT / "configs" / f"{c}.yaml").read_text(encoding="utf-8")) or {}
        for c in CONFIGS}
SWEEPS = {c for c in CONFIGS if "sweep" in _RAW[c]}
#: Sweeps drawn as maps of cells (categorical axes, no curves).
MAPS = {c for c in SWEEPS if _RAW[c]["sweep"].get("figure") in ("delay_map", "online_map")}
#: Frequency sweeps (Nyquist overlays with margin histograms); a time sweep draws its samples.
NYQUIST = {c for c in SWEEPS if _RAW[c]["sweep"].get("kind", "time") == "frequency"}
#: Configs whose own figure is a time figure (a sweep draws its sweep figure).
TIME = [c for c in CONFIGS if c not in SWEEPS
        and (_RAW[c].get("figure") or {}).get("kind", "time") == "time"]
# a line's visible samples within this share of the axis span coincide (the line width)
TOL = 0.01
# a signal path such as smith/tau_hat, where a label should have words (units in [...] aside)
SIGNAL_PATH = re.compile(r"(?<![\w.])[A-Za-z_]\w*/[A-Za-z_]\w*")


def _raw_path(text: str) -> bool:
    text = re.sub(r"\[[^\]]*\]", "", text or "")  # units in brackets
    text = re.sub(r"\b(rad|m|deg|dB)/s\b", "", text)  # and units written out
    return bool(SIGNAL_PATH.search(text))


# --------------------------------------------------------------------------------------------
# The shipped figures, in fast mode
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def shipped(tmp_path_factory, cache_dir):
    """``name -> (figure-data file, figure data)``, each config run (fast) on first use.

    With ``DELAYCOMP_FIGURE_RESULTS=results`` the rules are checked on the files of a full
    ``make figures`` there instead (``<dir>/<name>/traces.h5`` or ``sweep.h5``).
    """
    from delaycomp.api import run_scenario, run_sweep

    out = tmp_path_factory.mktemp("shipped")
    done: dict[str, tuple[Path, dict]] = {}
    given = os.environ.get("DELAYCOMP_FIGURE_RESULTS")

    def get(name: str):
        if name not in done and given:
            path = Path(given) / name / ("sweep.h5" if name in SWEEPS else "traces.h5")
            if not path.exists():
                pytest.skip(f"{path} is missing")
            done[name] = (path, figure_data(path))
        if name not in done:
            cfg = ROOT / "configs" / f"{name}.yaml"
            if name in SWEEPS:
                path = run_sweep(cfg, fast=True, out_dir=out / name, workers=1, plot=False,
                                 cache_dir=str(cache_dir)).path
            else:
                path = run_scenario(cfg, fast=True, out_dir=out / name, plot=False,
                                    cache_dir=str(cache_dir))[1]
            done[name] = (path, figure_data(path))
        return done[name]

    return get


def _axes(data):
    return {a["id"]: a for a in data["axes"]}


def _on(data, axis, roles=("trace",)):
    return [ln for ln in data["lines"] if ln["axis"] == axis and ln["role"] in roles]


def _finite(a):
    a = np.asarray(a, float)
    return a[np.isfinite(a)]


def _panels_of(tf, data):
    """The time figure's panels as the rules read them: ``[(axis ids, cases, focus)]``."""
    fig = tf.figure
    signals = list(fig.get("signals") or ["y"])
    raw = fig.get("panels")
    focus = fig.get("focus")
    if not raw:
        return [([a["id"] for a in data["axes"]], list(tf.case_order), focus, None)]
    out, ids = [], [a["id"] for a in data["axes"]]
    for title, spec in raw.items():
        spec = {"cases": spec} if isinstance(spec, list) else spec
        cases = spec.get("cases") or list(tf.case_order)
        own = spec.get("focus")
        pf = own or ([c for c in focus if c in cases] if focus else None) or None
        n = len(spec.get("signals") or signals)
        out.append((ids[:n], cases, pf, title))
        ids = ids[n:]
    return out


def _axis_focus(tf, data, axis, cases, focus):
    having = {ln["case"] for ln in _on(data, axis)}
    chosen = set(focus or ()) & having
    if not chosen:
        chosen = {c for c in having if tf.cases[c].status != "diverged"} or having
    return chosen


def _legend_label(data, axes_ids, case):
    labels = [ln["label"] for ln in data["lines"] if ln["axis"] in axes_ids
              and ln["case"] == case and ln["role"] == "trace" and ln.get("label")]
    return labels[0] if labels else ""


# --------------------------------------------------------------------------------------------
# Scale: the caption's curves set it; what goes beyond is clipped with a marker and a note
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", TIME)
def test_every_time_figure_declares_the_curves_its_caption_is_about(shipped, name):
    path, _data = shipped(name)
    fig = read_traces(path).figure
    panels = fig.get("panels") or {}
    assert fig.get("focus") or (panels and all(isinstance(p, dict) and p.get("focus")
                                               for p in panels.values())), name


@pytest.mark.parametrize("name", TIME)
def test_the_caption_curves_set_the_y_scale(shipped, name):
    path, data = shipped(name)
    tf = read_traces(path)
    for ids, cases, focus, _title in _panels_of(tf, data):
        for axis in ids:
            ax = _axes(data)[axis]
            lo, hi = ax["ylim"]
            chosen = _axis_focus(tf, data, axis, cases, focus)
            refs = _on(data, axis, ("reference",))
            shown = [ln for ln in _on(data, axis) if ln["case"] in chosen] + refs
            assert shown, (name, axis)
            for ln in shown:
                y = _finite(ln["y"])
                if not y.size:
                    continue
                a, b = float(y.min()), float(y.max())
                if b - a <= 1e-12:
                    assert lo <= a <= hi, (name, axis, ln["case"])
                    continue
                inside = (min(b, hi) - max(a, lo)) / (b - a)
                assert inside >= 0.95, (name, axis, ln["case"], inside, (a, b), (lo, hi))
            # ... and nothing else set it: the limits stay near the range of those curves
            ys = np.concatenate([_finite(ln["y"]) for ln in shown])
            span = float(ys.max() - ys.min()) or 1.0
            assert lo >= ys.min() - 0.1 * span - 1e-9, (name, axis, lo)
            assert hi <= ys.max() + 0.1 * span + 1e-9, (name, axis, hi)


@pytest.mark.parametrize("name", TIME)
def test_a_curve_beyond_the_scale_is_clipped_with_a_marker_and_a_note(shipped, name):
    path, data = shipped(name)
    tf = read_traces(path)
    for ids, _cases, _focus, _title in _panels_of(tf, data):
        for axis in ids:
            ax = _axes(data)[axis]
            lo, hi = ax["ylim"]
            for ln in _on(data, axis):
                y = _finite(ln["y"])
                if not np.any((y < lo) | (y > hi)):
                    continue
                marks = [m for m in _on(data, axis, ("divergence", "clipped"))
                         if m["case"] == ln["case"]]
                assert marks, (name, axis, ln["case"])
                assert "off scale" in _legend_label(data, ids, ln["case"]), (name, ln["case"])


@pytest.mark.parametrize("name", CONFIGS)
def test_markers_sit_inside_the_axes_where_the_case_diverged(shipped, name):
    path, data = shipped(name)
    tf = read_traces(path)
    axes = _axes(data)
    for m in data["lines"]:
        if m["role"] not in ("divergence", "clipped"):
            continue
        ax = axes[m["axis"]]
        (x,), (y,) = m["x"], m["y"]
        assert ax["xlim"][0] <= x <= ax["xlim"][1], (name, m["case"], x, ax["xlim"])
        assert ax["ylim"][0] < y < ax["ylim"][1], (name, m["case"], y, ax["ylim"])
        if m["role"] == "divergence":
            case = tf.cases[m["case"]]
            assert case.status == "diverged"
            dt = float(np.median(np.diff(case.t)))
            assert abs(x - case.diverged_at) <= 2 * dt + 1e-9, (name, m["case"], x)
    # every diverged case drawn to its end has its marker
    if name not in SWEEPS:
        for ids, _cases, _focus, _title in _panels_of(tf, data):
            for axis in ids:
                for ln in _on(data, axis):
                    case = tf.cases[ln["case"]]
                    x = _finite(ln["x"])
                    if case.status == "diverged" and x.size and x[-1] >= case.t[-1] - 1e-9:
                        assert [m for m in _on(data, axis, ("divergence",))
                                if m["case"] == case.name], (name, axis, case.name)


@pytest.mark.parametrize("name", [c for c in CONFIGS if c not in MAPS])
def test_the_x_axis_ends_where_the_data_end(shipped, name):
    _path, data = shipped(name)
    if data["kind"] == "nyquist":  # the Nyquist plane and histograms: not a time/frequency axis
        return
    shared = (data.get("layout") or {}).get("sharex", True)
    groups = [data["axes"]] if shared else [[a] for a in data["axes"]]
    for group in groups:
        ids = {a["id"] for a in group}
        xs = np.concatenate([_finite(ln["x"]) for ln in data["lines"] if ln["axis"] in ids])
        for ax in group:
            assert ax["xlim"] == pytest.approx((xs.min(), xs.max()), rel=1e-12, abs=1e-12), \
                (name, ax["id"])


# --------------------------------------------------------------------------------------------
# What a curve is compared against is drawn
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", TIME)
def test_the_reference_and_the_true_delay_are_drawn(shipped, name):
    path, data = shipped(name)
    tf = read_traces(path)
    for ax in data["axes"]:
        sig = ax["id"].split(":", 1)[-1]
        refs = _on(data, ax["id"], ("reference",))
        traces = _on(data, ax["id"])
        if sig in ("y", "y_meas") and any("r" in tf.cases[t["case"]].signals for t in traces):
            (r,) = [ln for ln in refs if ln["label"] == "reference r"]
            assert r["linestyle"] != "-"  # drawn over the curves, which show through
        if "tau_hat" in sig:
            (tau,) = [ln for ln in refs if ln["label"] == "true delay τ(t)"]
            some = next(tf.cases[t["case"]] for t in traces)
            n = min(tau["y"].size, some.signals["tau"].size)
            cut = some.t <= tau["x"][-1]
            np.testing.assert_array_equal(tau["x"][:n], some.t[cut][:n])
            # the values drawn are the recorded true delay, not the estimate
            np.testing.assert_array_equal(tau["y"][:n], some.signals["tau"][cut][:n])
        if sig == "tau":  # the true delay, once, labelled as what it is (not as an estimate)
            assert not traces
            assert {ln["label"] for ln in refs} == {"true delay τ(t)"}


@pytest.mark.parametrize("name", TIME)
def test_every_panel_draws_the_case_the_others_are_compared_with(shipped, name):
    path, data = shipped(name)
    tf = read_traces(path)
    ref = ((yaml.safe_load(tf.resolved_yaml) or {}).get("metrics") or {}).get("reference_case")
    if not ref:
        return
    for ids, cases, _focus, title in _panels_of(tf, data):
        if len(cases) == 1:  # a panel of one case at its own scale
            continue
        drawn = {ln["case"] for ln in data["lines"] if ln["axis"] == ids[0]}
        if ids[0].endswith("dob/frozen_inner_gm"):
            # the DOB's frozen inner loop: the reference case has none, the design's 6 dB is
            # what the curves are compared with
            assert any(ln["role"] == "reference" and ln["label"].startswith("6 dB")
                       for ln in data["lines"] if ln["axis"] == ids[0]), (name, title)
            continue
        assert ref in drawn, (name, title)


@pytest.mark.parametrize("name", sorted(NYQUIST))
def test_the_nominal_loop_stands_out_and_the_critical_point_is_marked(shipped, name):
    _path, data = shipped(name)
    samples = _on(data, "nyquist", ("sample",))
    nominal = _on(data, "nyquist", ("nominal",))
    assert samples
    assert nominal
    sample_rgb = {mcolors.to_rgb(ln["color"]) for ln in samples}
    assert all(mcolors.to_rgb(ln["color"]) not in sample_rgb for ln in nominal)
    (crit,) = _on(data, "nyquist", ("critical_point",))
    assert (crit["x"][0], crit["y"][0]) == (-1.0, 0.0)
    assert crit["marker"]
    for hist in ("gm_hist", "pm_hist"):
        assert _on(data, hist, ("nominal_margin",)), (name, hist)


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_annotations_never_sit_on_the_data(shipped, name):
    # histograms' and Nyquist planes' texts go above the axes, clear of the low-margin bins
    _path, data = shipped(name)
    for item in data["texts"]:
        assert item.get("x") is None, (name, item["text"])
        assert item.get("y") is None, (name, item["text"])


# --------------------------------------------------------------------------------------------
# No curve is hidden under another
# --------------------------------------------------------------------------------------------

def _order(lines):
    return sorted(range(len(lines)), key=lambda i: (float(lines[i].get("zorder", 2.0)), i))


def _near(a, b, tol):
    """Samples of ``a`` with a sample of ``b`` at (about) the same x within ``tol`` in y."""
    xa, ya = np.asarray(a["x"], float), np.asarray(a["y"], float)
    xb, yb = np.asarray(b["x"], float), np.asarray(b["y"], float)
    ok = np.isfinite(xb) & np.isfinite(yb)
    xb, yb = xb[ok], yb[ok]
    out = np.zeros(xa.size, bool)
    if xb.size < 2:
        return out
    j = np.clip(np.searchsorted(xb, xa), 1, xb.size - 1)
    j = np.where(np.abs(xb[j - 1] - xa) < np.abs(xb[j] - xa), j - 1, j)
    step = float(np.median(np.diff(xb)))
    same_x = np.abs(xb[j] - xa) <= 0.51 * step
    return same_x & (np.abs(yb[j] - ya) <= tol) & (xa >= xb[0]) & (xa <= xb[-1])


@pytest.mark.parametrize("name", [c for c in CONFIGS if c not in SWEEPS])
def test_no_curve_is_hidden_under_another(shipped, name):
    _path, data = shipped(name)
    if data["kind"] == "nyquist":
        return
    for ax in data["axes"]:
        lo, hi = ax["ylim"]
        xlo, xhi = ax["xlim"]
        tol = TOL * (hi - lo)
        lines = [ln for ln in data["lines"] if ln["axis"] == ax["id"]
                 and ln["role"] in ("trace", "reference")]
        rank = {i: r for r, i in enumerate(_order(lines))}
        ids = [a["id"] for a in data["axes"]]
        for i, a in enumerate(lines):
            if a["role"] != "trace":
                continue
            x, y = np.asarray(a["x"], float), np.asarray(a["y"], float)
            visible = np.isfinite(y) & (y >= lo) & (y <= hi) & (x >= xlo) & (x <= xhi)
            if not visible.any():
                continue
            covered = np.zeros(x.size, bool)
            for j, b in enumerate(lines):
                if j == i or rank[j] < rank[i] or b.get("case") == a.get("case"):
                    continue
                solid = b["linestyle"] == "-" and float(b.get("linewidth") or 1.4) >= float(
                    a.get("linewidth") or 1.4)
                on_b = _near(a, b, tol)
                if solid:
                    covered |= on_b
                # a curve lying on an earlier one over (almost) all of it says so
                if b["role"] == "trace" and rank[j] > rank[i]:
                    continue
                share = float(np.sum(on_b & visible)) / visible.sum()
                if share >= 0.99 and b["role"] == "trace":
                    assert a["linestyle"] != "-", (name, ax["id"], a["case"])
                    panel = [k for k in ids if k.split(":")[0] == ax["id"].split(":")[0]]
                    assert "coincides with" in _legend_label(data, panel or ids, a["case"]), \
                        (name, ax["id"], a["case"])
            uncovered = visible & ~covered
            panel = [k for k in ids if k.split(":")[0] == ax["id"].split(":")[0]]
            label = _legend_label(data, panel or ids, a["case"])
            assert uncovered.sum() >= max(2, 0.01 * visible.sum()) or "coincides" in label, \
                (name, ax["id"], a["case"], int(uncovered.sum()), int(visible.sum()))


# --------------------------------------------------------------------------------------------
# Legends
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", CONFIGS)
def test_a_legend_of_more_than_five_entries_is_outside(shipped, name):
    _path, data = shipped(name)
    for ax in data["axes"]:
        n = sum(1 for ln in data["lines"] if ln["axis"] == ax["id"] and ln.get("label"))
        if ax.get("legend") and n > 5:
            assert ax.get("legend_outside"), (name, ax["id"], n)


def _inside(points: np.ndarray, box) -> bool:
    x0, y0, x1, y1 = box.x0 + 1, box.y0 + 1, box.x1 - 1, box.y1 - 1
    return bool(np.any((points[:, 0] > x0) & (points[:, 0] < x1) & (points[:, 1] > y0)
                       & (points[:, 1] < y1)))


def _dense(xy: np.ndarray, box) -> np.ndarray:
    """Points along a polyline every ≤ 1 px, only on segments whose extent meets the box."""
    a, b = xy[:-1], xy[1:]
    ok = np.all(np.isfinite(a) & np.isfinite(b), axis=1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    ok &= (hi[:, 0] >= box.x0) & (lo[:, 0] <= box.x1) & (hi[:, 1] >= box.y0) & \
        (lo[:, 1] <= box.y1)
    pts = [xy[np.all(np.isfinite(xy), axis=1)]]
    for p, q in zip(a[ok], b[ok], strict=True):
        n = int(np.ceil(np.hypot(*(q - p)))) + 1
        pts.append(p + np.linspace(0.0, 1.0, n)[:, None] * (q - p))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


@pytest.mark.parametrize("name", CONFIGS)
def test_legends_never_cover_data(shipped, name):
    _path, data = shipped(name)
    with project_style():
        fig = render_figure(data)
        fig.draw_without_rendering()
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            leg = ax.get_legend()
            if leg is None:
                continue
            box = leg.get_window_extent(renderer)
            if box.x0 >= ax.get_window_extent(renderer).x1 - 1:
                continue  # beside the axes
            for ln in ax.get_lines():
                xy = ax.transData.transform(np.asarray(ln.get_xydata(), float))
                assert not _inside(_dense(xy, box), box), (name, ln.get_label())
            for patch in ax.patches:
                assert not box.overlaps(patch.get_window_extent(renderer)), name


# --------------------------------------------------------------------------------------------
# Words, palette, maps
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", CONFIGS)
def test_labels_are_words_not_signal_paths_or_case_keys(shipped, name):
    path, data = shipped(name)
    tf = read_traces(path)
    for ax in data["axes"]:
        for key in ("xlabel", "ylabel"):
            assert not _raw_path(ax.get(key)), (name, ax[key])
    for ln in data["lines"]:
        if ln.get("label"):
            assert not _raw_path(ln["label"]), (name, ln["label"])
            assert ln["label"] not in tf.case_order, (name, ln["label"])


def _okabe_ito_or_grey(color: str) -> bool:
    r, g, b = mcolors.to_rgb(color)
    if abs(r - g) < 1e-9 and abs(g - b) < 1e-9:
        return True
    return any(np.allclose((r, g, b), mcolors.to_rgb(c), atol=1e-6) for c in OKABE_ITO.values())


@pytest.mark.parametrize("name", CONFIGS)
def test_the_default_palette_is_colour_blind_safe(shipped, name):
    _path, data = shipped(name)
    for ln in data["lines"]:
        if ln["role"] not in ("legend", "summary"):
            assert _okabe_ito_or_grey(ln["color"]), (name, ln["role"], ln["case"], ln["color"])


def test_the_thesis_palette_keeps_the_colours_as_written(tmp_path):
    t = np.linspace(0.0, 10.0, 201)
    cases = {n: (t, {"r": np.ones_like(t), "y": k * np.sin(t)}, {})
             for n, k in (("a", 1.0), ("b", 2.0), ("c", 3.0))}
    figure = {"kind": "time", "focus": ["a", "b", "c"], "colors": {"a": "red", "b": "green"},
              "labels": {"a": "one", "b": "two", "c": "three"}}
    default = figure_data(_file(tmp_path, figure, cases))
    thesis = figure_data(_file(tmp_path / "thesis", {**figure, "palette": "thesis"}, cases))
    got = {ln["case"]: (ln["color"], ln["linestyle"]) for ln in default["lines"]
           if ln["role"] == "trace"}
    # Okabe–Ito for the thesis's colour words and for the cycle, line styles cycling
    assert got == {"a": (OKABE_ITO["vermillion"], "-"), "b": (OKABE_ITO["bluish_green"], "--"),
                   "c": (CASE_COLORS[2], "-.")}
    got = {ln["case"]: (ln["color"], ln["linestyle"]) for ln in thesis["lines"]
           if ln["role"] == "trace"}
    assert got == {"a": ("red", "-"), "b": ("green", "-"), "c": (THESIS_COLORS[2], "-")}


def _luminance(color: str) -> float:
    r, g, b = mcolors.to_rgb(color)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def test_the_map_is_sequential_with_hatched_diverged_cells_and_says_its_normalisation(shipped):
    path, data = shipped("maps")
    bounded = ["good", "fair", "poor", "bad"]
    lum = [_luminance(CATEGORY_COLORS[k]) for k in bounded]
    assert lum == sorted(lum)  # one lightness order: readable without hue
    for c in data["cells"]:
        if c["category"] in ("partly", "unstable"):
            assert CATEGORY_HATCHES[c["category"]]
    assert all(p.get("hatch") for p in data["patches"]
               if p["color"] in (CATEGORY_COLORS["partly"], CATEGORY_COLORS["unstable"]))
    # the normalisation is written on the map: IAE₀ and the run it comes from
    tf = read_traces(path)
    iae0 = min(float(tf.cases[c["case"]].metrics["iae"]) for c in data["cells"]
               if c["tau"] == 0.0)
    assert f"IAE₀ = {iae0:.4g}" in data["title"]


def test_the_online_map_is_sequential_and_says_its_normalisation(shipped):
    from delaycomp.analysis.online_maps import ONLINE_MAP_BINS
    from delaycomp.figures.map_plots import ONLINE_MAP_COLORS, ONLINE_MAP_HATCHES

    _path, data = shipped("online_maps")
    lum = [_luminance(ONLINE_MAP_COLORS[k]) for _, k, _ in ONLINE_MAP_BINS]
    assert lum == sorted(lum)  # online better = darker, in lightness alone
    assert ONLINE_MAP_HATCHES["diverged"]
    for p in data["patches"]:
        assert bool(p.get("hatch")) == (p["category"] in ("diverged", "error"))
    assert "RMS(r − y) of the online DOB ÷ RMS(r − y) of the fixed DOB" in data["title"]


def test_a_map_of_another_run_writes_its_own_normalisation(tmp_path, cache_dir):
    # `make maps_disturbance` draws the same map under a disturbance: its IAE₀ is its own run's,
    # and the map says so
    from delaycomp.api import run_sweep

    res = run_sweep(ROOT / "configs" / "maps.yaml", fast=True, out_dir=tmp_path, workers=1,
                    plot=False, cache_dir=str(cache_dir),
                    overrides=["disturbance={type: step, amplitude: 0.01, t0: 50}",
                               "sweep.grid.uncertainty=[0.0]", "sweep.cases=[none_t0, sp_t0]"])
    data = figure_data(res.path)
    tf = read_traces(res.path)
    iae0 = min(float(tf.cases[c].metrics["iae"]) for c in ("none_t0", "sp_t0"))
    assert f"IAE₀ = {iae0:.4g}, from the nominal" in data["title"]


# --------------------------------------------------------------------------------------------
# The defects of the review, one by one where the general rules do not say it all
# --------------------------------------------------------------------------------------------

def test_fig5_5_marks_the_rhp_zero_and_draws_the_mirrored_phase_on_the_same_branch(shipped):
    _path, data = shipped("fig5_5")
    axes = _axes(data)
    assert "L(jω)" not in axes["magnitude"]["ylabel"] + axes["phase"]["ylabel"]
    for axis in ("magnitude", "phase"):
        (mark,) = _on(data, axis, ("mark",))
        assert mark["x"][0] == pytest.approx(12.449088)
    phase = {ln["case"]: ln["y"] for ln in _on(data, "phase")}
    assert phase["mirrored"][0] == pytest.approx(phase["nmp"][0], abs=1.0)
    mag = {ln["case"]: ln for ln in _on(data, "magnitude")}
    assert "magnitude coincides with N_P" in mag["mirrored"]["label"]
    assert mag["mirrored"]["linestyle"] != "-"


def test_dob_classical_shows_the_internal_signal_that_diverges(shipped):
    path, data = shipped("dob_classical")
    tf = read_traces(path)
    d_hat = [ln for ln in data["lines"] if ln["role"] == "trace" and ln["case"] == "classical_dob"
             and ln["axis"].endswith("dob/d_hat")]
    assert d_hat
    spec = yaml.safe_load(tf.resolved_yaml)["cases"]["classical_dob"]
    bound = spec["divergence"]["bound"]
    assert max(np.nanmax(np.abs(ln["y"])) for ln in d_hat) >= 0.5 * bound


def test_fig7_6_shows_the_offset_of_the_combined_structure(shipped):
    # the thesis's adaptive SP with the NMP-DOB settles at A(0)/N_P(0) = 0.838, not at r = 1:
    # the averaged panel shows it beside r and the DOB with the classical SP
    _path, data = shipped("fig7_6")
    avg = [a for a in data["axes"] if "mean over" in a["ylabel"]]
    assert len(avg) == 1
    mean = {ln["case"]: ln for ln in _on(data, avg[0]["id"])}
    assert {ln["label"] for ln in _on(data, avg[0]["id"], ("reference",))} == {"reference r"}
    tail = mean["dob_adaptive_sp"]["x"] >= mean["dob_adaptive_sp"]["x"][-1] - 30.0
    assert np.mean(mean["dob_adaptive_sp"]["y"][tail]) == pytest.approx(0.838, abs=0.06)


def test_sp_baselines_is_split_into_panels_by_family(shipped):
    _path, data = shipped("sp_baselines")
    titles = [a.get("title") for a in data["axes"]]
    assert len(titles) >= 4
    assert all(titles)
    for ax in data["axes"]:
        assert sum(1 for ln in data["lines"] if ln["axis"] == ax["id"] and ln.get("label")) <= 7


# --------------------------------------------------------------------------------------------
# The rules on small synthetic files
# --------------------------------------------------------------------------------------------

def _file(tmp_path, figure, cases):
    units = {"t": "s", "r": "m", "y": "m", "tau": "s"}
    tmp_path.mkdir(parents=True, exist_ok=True)
    res = {n: CaseResult(name=n, t=t, signals=s, units=units, **kw) for n, (t, s, kw) in
           cases.items()}
    return write_traces(SimResult(scenario="rules", resolved_yaml="name: rules\n", seed=0,
                                  cases=res, figure=figure), tmp_path / "rules.h5")


def test_a_curve_equal_to_an_earlier_one_is_dashed_on_top_and_says_it_coincides(tmp_path):
    t = np.linspace(0.0, 10.0, 501)
    y = 1.0 - np.exp(-t)
    tail = np.where(t < 4.0, 1.0 - np.exp(-2 * t), y)  # equal to y from t = 4 s on
    path = _file(tmp_path, {"kind": "time", "labels": {"a": "first", "b": "same", "c": "late"}},
                 {"a": (t, {"r": np.ones_like(t), "y": y}, {}),
                  "b": (t, {"r": np.ones_like(t), "y": y.copy()}, {}),
                  "c": (t, {"r": np.ones_like(t), "y": tail}, {})})
    lines = {ln["case"]: ln for ln in figure_data(path)["lines"] if ln["role"] == "trace"}
    assert lines["a"]["linestyle"] == "-"
    assert lines["b"]["linestyle"] != "-"
    assert lines["b"]["zorder"] > lines["a"]["zorder"]
    assert lines["b"]["label"] == "same (coincides with first)"
    assert re.fullmatch(r"late \(coincides with (first|same) from t ≈ 4(\.\d+)? s\)",
                        lines["c"]["label"])


def test_a_diverged_curve_is_clipped_at_the_focus_scale_with_its_marker_inside(tmp_path):
    t = np.linspace(0.0, 10.0, 1001)
    grow = t <= 6.0
    path = _file(tmp_path, {"kind": "time", "focus": ["ok"],
                            "labels": {"ok": "bounded", "bad": "unstable"}},
                 {"ok": (t, {"r": np.ones_like(t), "y": 1.0 - np.exp(-t)}, {}),
                  "bad": (t[grow], {"r": np.ones(grow.sum()),
                                    "y": np.exp(t[grow]) * np.sin(5 * t[grow])},
                          {"status": "diverged", "diverged_at": 6.0, "diverged_signal": "y",
                           "divergence_bound": 300.0, "diverged_value": -399.0})})
    data = figure_data(path)
    (ax,) = data["axes"]
    assert ax["ylim"][1] < 1.2
    assert ax["ylim"][0] > -0.2
    (mark,) = [ln for ln in data["lines"] if ln["role"] == "divergence"]
    assert mark["x"][0] == pytest.approx(6.0)
    assert ax["ylim"][0] < mark["y"][0] < ax["ylim"][1]
    (bad,) = [ln for ln in data["lines"] if ln["case"] == "bad" and ln["role"] == "trace"]
    last = math.exp(6.0) * math.sin(30.0)
    # the crossing is stated with the bound it depends on, then where the curve went
    assert bad["label"].startswith("unstable — diverged at 6 s (|y| > 300) (off scale: y → ")
    assert f"{last:.3g}"[:3].replace("-", "−") in bad["label"]
    assert ax["xlim"] == (0.0, 10.0)


def test_a_panel_can_average_over_a_window_and_show_a_time_range(tmp_path):
    t = np.arange(0.0, 40.0, 0.05)
    y = 0.8 + 30.0 * np.sin(t)  # a sinusoid of period 2π around 0.8
    path = _file(tmp_path, {"kind": "time", "focus": ["a"], "labels": {"a": "swinging"},
                            "panels": {"all": ["a"],
                                       "mean": {"average": 2 * np.pi, "t_range": [10.0, 40.0]}}},
                 {"a": (t, {"r": np.ones_like(t), "y": y}, {})})
    data = figure_data(path)
    assert [a["id"] for a in data["axes"]] == ["1:y", "2:y"]
    assert [a.get("title") for a in data["axes"]] == ["all", "mean"]
    (mean,) = [ln for ln in data["lines"] if ln["axis"] == "2:y" and ln["role"] == "trace"]
    assert mean["x"][0] >= 10.0 + 2 * np.pi - 0.05
    np.testing.assert_allclose(mean["y"], 0.8, atol=0.02)  # the swing averages out exactly
    assert data["layout"]["sharex"] is False
