"""Figures: the data behind every line is the trace file's, and output is byte-reproducible."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import h5py
import matplotlib as mpl
import numpy as np
import pytest

from delaycomp.errors import TraceError
from delaycomp.figures import figure_data, plot_traces, project_style, render_figure
from delaycomp.figures.style import CASE_COLORS, OKABE_ITO, STYLE
from delaycomp.results import CaseResult, SimResult
from delaycomp.traces import write_traces

T_DIV = 7.5
UNITS = {"t": "s", "r": "m", "u": "deg", "d": "deg", "y": "m", "y_meas": "m", "noise": "m",
         "tau": "s", "dob/d_hat": "deg"}


def _case(name, t, y, tau, **kw) -> CaseResult:
    signals = {"r": np.ones_like(t), "u": 0.5 * y, "d": np.sin(t), "y": y, "y_meas": y,
               "noise": np.zeros_like(t), "tau": np.full_like(t, tau),
               "dob/d_hat": np.cos(t) * 0.2}
    return CaseResult(name=name, t=t, signals=signals, units=dict(UNITS), **kw)


def _result(scenario: str, figure: dict) -> SimResult:
    t = np.linspace(0.0, 20.0, 2001)
    w = np.logspace(-2, 2, 300)
    L = 2.0 / (1j * w * (1j * w + 1.0) * (0.1j * w + 1.0))
    keep = t <= T_DIV + 0.3  # samples past the divergence time: the figure must cut them
    td = t[keep]
    margins = {"gm_db": 38.46, "pm_deg": 76.14, "wgc": 0.9, "wpc": 3.1, "dm_s": 1.4,
               "stable": True, "phase_crossings": np.array([[3.1, 38.46]]),
               "gain_crossings": np.array([[0.9, 76.14]])}
    ok = _case("no_delay", t, 1.0 - np.exp(-t), 0.0, margins=margins,
               frequency={"omega": w, "L": L})
    bad = _case("tau1", td, np.exp(0.5 * td) * np.sin(3 * td), 1.0, status="diverged",
                diverged_at=T_DIV,
                margins={**margins, "gm_db": float("inf"), "pm_deg": -12.0, "stable": False},
                frequency={"omega": w, "L": L * np.exp(-1j * w)})
    third = _case("third", t, 1.0 - np.exp(-2 * t), 0.0)
    return SimResult(scenario=scenario, resolved_yaml=f"name: {scenario}\n", seed=1,
                     cases={"no_delay": ok, "tau1": bad, "third": third}, figure=figure)


@pytest.fixture
def time_trace(tmp_path) -> Path:
    fig = {"kind": "time", "signals": ["y", "dob/d_hat"], "title": "Time",
           "colors": {"no_delay": "green", "tau1": "red"}}
    return write_traces(_result("timefig", fig), tmp_path / "timefig" / "traces.h5")


@pytest.fixture
def nyquist_trace(tmp_path) -> Path:
    r = _result("fig5_3", {"kind": "nyquist", "title": "Nyquist"})
    r = dataclasses.replace(r, cases={k: v for k, v in r.cases.items() if k != "third"})
    return write_traces(r, tmp_path / "fig5_3" / "traces.h5")


@pytest.fixture
def bode_trace(tmp_path) -> Path:
    r = _result("bodefig", {"kind": "bode"})
    r = dataclasses.replace(r, cases={"no_delay": r.cases["no_delay"]})
    return write_traces(r, tmp_path / "bodefig" / "traces.h5")


def _lines(data, role, axis=None):
    return [ln for ln in data["lines"] if ln["role"] == role and (axis is None or ln["axis"] == axis)]


# --------------------------------------------------------------------------------------------
# The data behind the lines is the h5 content
# --------------------------------------------------------------------------------------------

def test_time_figure_lines_are_the_h5_arrays(time_trace):
    data = figure_data(time_trace)
    assert data["kind"] == "time"
    assert data["scenario"] == "timefig"
    assert data["title"] == "Time"
    assert [a["id"] for a in data["axes"]] == ["y", "dob/d_hat"]
    # axis labels are words with units, not signal paths (issue 10 §1; was "y [m]")
    assert data["axes"][0]["ylabel"] == "output y [m]"
    assert data["axes"][1]["ylabel"] == "disturbance estimate d̂ [deg]"
    with h5py.File(time_trace) as f:
        for sig in ("y", "dob/d_hat"):
            traces = {ln["case"]: ln for ln in _lines(data, "trace", sig)}
            assert list(traces) == ["no_delay", "tau1", "third"]
            for case in ("no_delay", "third"):
                np.testing.assert_array_equal(traces[case]["x"], f[f"cases/{case}/t"][()])
                np.testing.assert_array_equal(traces[case]["y"], f[f"cases/{case}/{sig}"][()])
            # the diverged case: drawn to its divergence time, not beyond
            t = f["cases/tau1/t"][()]
            cut = t <= f["cases/tau1"].attrs["diverged_at"]
            assert cut.sum() < t.size
            np.testing.assert_array_equal(traces["tau1"]["x"], t[cut])
            np.testing.assert_array_equal(traces["tau1"]["y"], f[f"cases/tau1/{sig}"][()][cut])
            if sig == "y":  # the legend axis: the label says it diverged, and where it went
                assert traces["tau1"]["label"].startswith("tau1 — diverged at 7.5 s (")
                assert "off scale: y → " in traces["tau1"]["label"]
            (marker,) = _lines(data, "divergence", sig)
            assert marker["case"] == "tau1"
            assert marker["marker"] == "X"
            assert marker["x"][0] == t[cut][-1]
            # the marker sits at the last value, or inside the axis edge it went past (issue 10
            # §1: the marker of a diverged case is inside the axes; was the value itself)
            last = f[f"cases/tau1/{sig}"][()][cut][-1]
            lo, hi = next(a for a in data["axes"] if a["id"] == sig)["ylim"]
            assert lo < marker["y"][0] < hi
            if lo <= last <= hi:
                assert marker["y"][0] == last
            # colours: the figure section's thesis colour words, drawn in their Okabe–Ito
            # counterparts (the default palette, issue 10 §1; was "green"/"red" as written),
            # the palette's cycle by case position otherwise
            assert traces["no_delay"]["color"] == OKABE_ITO["bluish_green"]
            assert traces["tau1"]["color"] == OKABE_ITO["vermillion"]
            assert traces["third"]["color"] == CASE_COLORS[2]


def test_rendered_lines_are_exactly_the_figure_data(time_trace):
    data = figure_data(time_trace)
    with project_style():
        fig = render_figure(data)
    drawn = [ln for ax in fig.axes for ln in ax.get_lines()]
    assert len(drawn) == len(data["lines"])
    for line2d, spec in zip(drawn, data["lines"], strict=True):
        np.testing.assert_array_equal(line2d.get_xdata(), spec["x"])
        np.testing.assert_array_equal(line2d.get_ydata(), spec["y"])
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert any(t.startswith("tau1 — diverged at 7.5 s") for t in labels)


def test_nyquist_lines_and_margin_text_come_from_the_h5(nyquist_trace):
    data = figure_data(nyquist_trace)
    with h5py.File(nyquist_trace) as f:
        for case in ("no_delay", "tau1"):
            re_, im = f[f"cases/{case}/frequency/L_re"][()], f[f"cases/{case}/frequency/L_im"][()]
            (trace,) = [ln for ln in _lines(data, "trace") if ln["case"] == case]
            (mirror,) = [ln for ln in _lines(data, "mirror") if ln["case"] == case]
            np.testing.assert_array_equal(trace["x"], re_)
            np.testing.assert_array_equal(trace["y"], im)
            np.testing.assert_array_equal(mirror["x"], re_)
            np.testing.assert_array_equal(mirror["y"], -im)
            assert trace["linestyle"] == "-"
            assert mirror["linestyle"] == "--"
        gm, pm = (f["cases/no_delay/margins"].attrs[k] for k in ("gm_db", "pm_deg"))
    (crit,) = _lines(data, "critical_point")
    assert (crit["x"][0], crit["y"][0]) == (-1.0, 0.0)
    (circle,) = _lines(data, "unit_circle")
    np.testing.assert_allclose(np.hypot(circle["x"], circle["y"]), 1.0, atol=1e-15)
    texts = {t["case"]: t["text"] for t in data["texts"]}
    assert texts["no_delay"] == f"no_delay: GM {gm:.1f} dB, PM {pm:.1f}°"
    assert texts["no_delay"] == "no_delay: GM 38.5 dB, PM 76.1°"
    # an unstable loop's crossings are no margins: its text says so instead (issue 10 §2)
    assert texts["tau1"] == "tau1: unstable"
    # the view keeps the −1 point and the unit circle in sight
    (ax,) = data["axes"]
    assert ax["xlim"][0] < -1.0 < ax["xlim"][1]
    assert ax["ylim"][0] < -1.0 < 1.0 < ax["ylim"][1]


def test_single_case_margin_text_has_no_case_prefix(bode_trace):
    r_fig = figure_data(bode_trace)  # bode: single case with margins
    assert [t["text"] for t in r_fig["texts"]] == ["GM 38.5 dB, PM 76.1°"]


def test_bode_lines_are_magnitude_and_phase_of_the_h5_response(bode_trace):
    data = figure_data(bode_trace)
    with h5py.File(bode_trace) as f:
        w = f["cases/no_delay/frequency/omega"][()]
        L = f["cases/no_delay/frequency/L_re"][()] + 1j * f["cases/no_delay/frequency/L_im"][()]
    (mag,) = _lines(data, "trace", "magnitude")
    (ph,) = _lines(data, "trace", "phase")
    np.testing.assert_array_equal(mag["x"], w)
    np.testing.assert_allclose(mag["y"], 20 * np.log10(np.abs(L)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ph["y"], np.degrees(np.unwrap(np.angle(L))), rtol=0, atol=1e-12)
    assert ph["y"][0] == pytest.approx(-90.0, abs=1.0)  # an integrator starts at −90°
    assert [a["xscale"] for a in data["axes"]] == ["log", "log"]


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("fixture", ["time_trace", "nyquist_trace", "bode_trace"])
def test_png_and_pdf_are_byte_identical_when_rendered_twice(request, fixture, tmp_path):
    trace = request.getfixturevalue(fixture)
    first = plot_traces(trace)
    scenario = figure_data(trace)["scenario"]
    assert first == [trace.parent / f"{scenario}.png", trace.parent / f"{scenario}.pdf"]
    a = [p.read_bytes() for p in first]
    second = plot_traces(trace, tmp_path / "again")
    assert [p.read_bytes() for p in second] == a
    assert a[0].startswith(b"\x89PNG")
    assert a[1].startswith(b"%PDF")
    assert b"CreationDate" not in a[1]
    assert b"Matplotlib" not in a[0]  # no Software text chunk with a version in it


def test_plot_needs_only_the_h5_file(time_trace, tmp_path):
    # A copy of the trace file alone, somewhere else, draws the same figure.
    lone = tmp_path / "elsewhere" / "copy.h5"
    lone.parent.mkdir()
    shutil.copy(time_trace, lone)
    original = plot_traces(time_trace, formats=("png",))
    copy = plot_traces(lone, formats=("png",))
    assert copy == [lone.parent / "timefig.png"]
    assert copy[0].read_bytes() == original[0].read_bytes()
    assert sorted(p.name for p in lone.parent.iterdir()) == ["copy.h5", "timefig.png"]


def test_global_rcparams_are_untouched(time_trace):
    before = dict(mpl.rcParams)
    plot_traces(time_trace, formats=("png",))
    after = dict(mpl.rcParams)
    assert after.keys() == before.keys()
    assert all(str(after[k]) == str(before[k]) for k in before)
    # and the style is really used inside the context
    with project_style():
        assert mpl.rcParams["font.family"] == [STYLE["font.family"]]


def test_unknown_kind_and_unknown_signal_are_trace_errors(tmp_path):
    r = _result("odd", {"kind": "sankey"})
    p = write_traces(r, tmp_path / "odd.h5")
    with pytest.raises(TraceError, match=r"odd\.h5: unknown figure kind 'sankey'"):
        figure_data(p)
    r = _result("odd2", {"kind": "time", "signals": ["nope"]})
    p = write_traces(r, tmp_path / "odd2.h5")
    with pytest.raises(TraceError, match="'nope' is recorded by no case"):
        plot_traces(p)


def test_nyquist_without_frequency_response_is_a_trace_error(tmp_path):
    r = _result("nyq", {"kind": "nyquist"})
    r = dataclasses.replace(r, cases={"third": r.cases["third"]})
    p = write_traces(r, tmp_path / "nyq.h5")
    with pytest.raises(TraceError, match="frequency response"):
        figure_data(p)


def test_unsupported_format_is_refused_before_anything_is_written(time_trace):
    with pytest.raises(ValueError, match="'jpg'"):
        plot_traces(time_trace, formats=("png", "jpg"))
    assert not (time_trace.parent / "timefig.png").exists()


def test_default_figure_section_is_y_against_time(tmp_path):
    r = _result("plain", {})
    data = figure_data(write_traces(r, tmp_path / "plain.h5"))
    assert data["kind"] == "time"
    assert [a["id"] for a in data["axes"]] == ["y"]


def test_config_style_figure_section_with_null_title(tmp_path):
    # What the scenario model dumps: every key present, unset ones None.
    r = _result("cfg", {"kind": "nyquist", "signals": ["y"], "title": None, "colors": {}})
    p = write_traces(r, tmp_path / "cfg.h5")
    assert figure_data(p)["title"] == ""
    assert [f.name for f in plot_traces(p, formats=("png",))] == ["cfg.png"]


def test_a_panel_with_no_samples_is_drawn_empty_with_the_reason(tmp_path):
    # the panel's t_range lies beyond the runs (a shortened t_end): nothing to scale on
    fig = {"kind": "time", "signals": ["y"], "title": "Late",
           "panels": {"after the end": {"cases": ["no_delay", "third"], "signals": ["y"],
                                        "t_range": [60.0, 200.0]}}}
    path = write_traces(_result("late", fig), tmp_path / "late" / "traces.h5")
    data = figure_data(path)
    assert [ax["xlim"] for ax in data["axes"]] == [(60.0, 200.0)]
    assert [t["text"] for t in data["texts"]] == ["no samples in t = 60 … 200 s (the runs end "
                                                  "at 20 s)"]
    assert all(np.size(ln["x"]) == 0 for ln in data["lines"] if ln["role"] == "trace")
    with project_style():
        render_figure(data)


def test_a_text_matplotlib_cannot_parse_as_math_is_drawn_as_typed(tmp_path):
    fig = {"kind": "time", "signals": ["y"], "title": r"$x^$ and $\undefinedmacro$",
           "labels": {"no_delay": r"$\tau$ = 0 s", "third": "cost $5"}}
    path = write_traces(_result("math", fig), tmp_path / "math" / "traces.h5")
    with project_style():
        f = render_figure(figure_data(path))
        f.canvas.draw()  # mathtext is parsed when drawn
    assert f.texts[0].get_text() == r"\$x^\$ and \$\undefinedmacro\$"
    labels = [t.get_text() for t in f.axes[0].get_legend().get_texts()]
    assert r"$\tau$ = 0 s" in labels  # valid mathtext kept
    assert any(lbl.startswith("cost $5") for lbl in labels)  # one dollar: plain text, as typed


def test_a_colour_matplotlib_does_not_know_is_refused_by_plot(tmp_path):
    fig = {"kind": "time", "signals": ["y"], "colors": {"no_delay": "notacolor"}}
    path = write_traces(_result("colour", fig), tmp_path / "colour" / "traces.h5")
    with pytest.raises(TraceError, match=r"colors\.no_delay: not a matplotlib colour"):
        plot_traces(path, tmp_path / "out")


def test_a_legend_place_the_figure_section_sets_is_used(time_trace, tmp_path):
    with h5py.File(time_trace, "a") as f:
        f.attrs["figure_json"] = ('{"kind": "time", "signals": ["y"], "title": "Time", '
                                  '"legend_loc": "lower right"}')
    with project_style():
        f = render_figure(figure_data(time_trace))
    legends = [ax.get_legend() for ax in f.axes if ax.get_legend() is not None]
    assert len(legends) == 1
    assert legends[0]._loc == 4  # matplotlib's code of "lower right"
