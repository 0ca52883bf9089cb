"""`delaycomp compare A.h5 B.h5`: metric differences B − A, the signal overlay, the command."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_traces import synthetic_result
from typer.testing import CliRunner

from delaycomp.cli import app
from delaycomp.errors import TraceError
from delaycomp.figures.compare import compare_figure_data, plot_compare
from delaycomp.traces import write_traces
from delaycomp.traces.compare import compare_traces, comparison_text, signal_difference


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A: the synthetic run; B: no_delay with y scaled by 1.1 on a coarser grid and iae 1.5,
    tau10 unchanged, no `broken` case."""
    d = tmp_path_factory.mktemp("compare")
    r = synthetic_result()
    a = write_traces(r, d / "a" / "traces.h5")
    c = r.cases["no_delay"]
    every = 2  # B samples every other step: compared on A's grid by interpolation
    c2 = dataclasses.replace(
        c, t=c.t[::every], signals={k: v[::every] * (1.1 if k == "y" else 1.0)
                                    for k, v in c.signals.items()},
        metrics={**c.metrics, "iae": 1.5, "extra": 2.0},
        margins={**c.margins, "pm_deg": 70.08})
    b = write_traces(dataclasses.replace(r, cases={"no_delay": c2, "tau10": r.cases["tau10"]}),
                     d / "b" / "traces.h5")
    return a, b


def _rows(comp):
    return {(r.case, r.metric): r for r in comp.rows}


def test_metric_differences_are_b_minus_a(files):
    comp = compare_traces(*files)
    assert comp.cases == ("no_delay", "tau10")
    assert comp.only_a == ("broken",)
    assert comp.only_b == ()
    rows = _rows(comp)
    iae = rows[("no_delay", "iae")]
    assert (iae.a, iae.b) == (1.25, 1.5)
    assert iae.diff == pytest.approx(0.25)
    assert rows[("no_delay", "settling_time")].diff == 0.0
    extra = rows[("no_delay", "extra")]  # only in B: shown, no difference
    assert extra.a is None
    assert extra.b == 2.0
    assert extra.diff is None
    assert rows[("no_delay", "margin pm_deg")].diff == pytest.approx(-6.0)
    # inf and inf: no difference (inf − inf is no number), and the row says so
    assert rows[("tau10", "iae")].diff is None
    assert rows[("tau10", "iae")].note == "both ∞"
    assert math.isnan(rows[("no_delay", "sse")].diff)  # NaN in both
    assert rows[("tau10", "status")].a == "diverged"


def test_the_signal_difference_is_b_minus_a_on_as_grid(files):
    comp = compare_traces(*files)
    a, b = comp.a.cases["no_delay"], comp.b.cases["no_delay"]
    t, d = signal_difference(a, b, "y")
    np.testing.assert_array_equal(t, a.t)  # B spans A's whole run
    # y(t) is smooth: the linear interpolation of 1.1·y between B's samples is within 1e-5
    np.testing.assert_allclose(d, 0.1 * a.signals["y"], atol=1e-5)
    worst = _rows(comp)[("no_delay", "max|Δy|")].diff
    assert worst == pytest.approx(np.max(np.abs(0.1 * a.signals["y"])), abs=1e-5)
    assert _rows(comp)[("tau10", "max|Δy|")].diff == 0.0


def test_the_table_lists_case_metric_a_b_and_the_difference(files):
    text = comparison_text(compare_traces(*files))
    lines = text.splitlines()
    assert lines[0].startswith("A: ")
    assert str(files[0]) in lines[0]
    assert "only in A (not compared): broken" in text
    header = next(ln for ln in lines if ln.startswith("case"))
    # a note column: tau10's loop is unstable, so its margin rows say why they have no B−A
    assert header.split() == ["case", "metric", "A", "B", "B−A", "note"]
    iae = next(ln for ln in lines if ln.split()[:2] == ["no_delay", "iae"])
    assert iae.split()[2:] == ["1.25", "1.5", "0.25"]


def test_chosen_cases_and_unknown_ones(files):
    comp = compare_traces(*files, cases=["tau10"])
    assert comp.cases == ("tau10",)
    assert {r.case for r in comp.rows} == {"tau10"}
    with pytest.raises(TraceError, match=r"no case 'broken' in .*b/traces\.h5 \(cases in both "
                                         r"files: no_delay, tau10\)"):
        compare_traces(*files, cases=["broken"])


def test_the_overlay_draws_a_and_b_per_case_and_their_difference(files):
    data = compare_figure_data(*files, signal="y")
    assert [a["id"] for a in data["axes"]] == ["signal", "diff"]
    labels = [ln["label"] for ln in data["lines"] if ln["axis"] == "signal"]
    assert labels == ["no_delay (A)", "no_delay (B)", "tau10 (A)", "tau10 (B)"]
    a_line, b_line = data["lines"][0], data["lines"][1]
    assert a_line["color"] == b_line["color"]
    assert (a_line["linestyle"], b_line["linestyle"]) == ("-", "--")
    np.testing.assert_array_equal(b_line["y"], compare_traces(*files).b.cases["no_delay"]
                                  .signals["y"])
    with pytest.raises(TraceError, match="signal 'nope' is not recorded"):
        compare_figure_data(*files, signal="nope")


def test_plot_compare_writes_a_png(files, tmp_path):
    _comp, written = plot_compare(*files, tmp_path / "figs", signal="dob/d_hat")
    assert [p.name for p in written] == ["compare_synthetic_dob_d_hat.png"]
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_command_prints_the_table_and_the_figure(files, tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["compare", str(files[0]), str(files[1]), "--case", "no_delay",
                              "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "no_delay  iae" in res.output
    assert f"figure: {tmp_path / 'compare_synthetic_y.png'}" in res.output
    assert (tmp_path / "compare_synthetic_y.png").is_file()
    bad = runner.invoke(app, ["compare", str(files[0]), str(tmp_path / "missing.h5")])
    assert bad.exit_code == 2
    assert "missing.h5: no such trace file" in bad.output


@pytest.fixture(scope="module")
def diverged_files(tmp_path_factory):
    """A: the synthetic run; B: tau10 diverged later (t_valid_s 119.75 s against A's 100.43 s),
    no_delay unchanged; tau10's loop unstable (Z = 2) in both, settling time ∞ in both."""
    d = tmp_path_factory.mktemp("compare_diverged")
    r = synthetic_result()
    c = r.cases["tau10"]
    metrics = {"iae": 12296.0, "settling_time_s": math.inf, "t_valid_s": 100.43,
               "growth_rate": 0.077, "peak": 998.7}
    ca = dataclasses.replace(c, metrics=metrics)
    cb = dataclasses.replace(c, metrics={**metrics, "iae": 12017.1, "t_valid_s": 119.75,
                                         "growth_rate": 0.060, "peak": 999.3})
    a = write_traces(dataclasses.replace(r, cases={**r.cases, "tau10": ca}), d / "a" / "t.h5")
    b = write_traces(dataclasses.replace(r, cases={**r.cases, "tau10": cb}), d / "b" / "t.h5")
    return a, b


def test_an_unstable_loop_has_no_margins_to_subtract(diverged_files):
    comp = compare_traces(*diverged_files)
    rows = _rows(comp)
    for label in ("margin gm_db", "margin pm_deg", "margin dm_s"):
        row = rows[("tau10", label)]
        assert (row.a, row.b) == ("unstable (Z = 2)", "unstable (Z = 2)")
        assert row.diff is None
        assert row.note == "unstable loop: no margin"
    # the stable loop's margins are still numbers and differences
    assert rows[("no_delay", "margin gm_db")].diff == 0.0
    text = comparison_text(comp)
    gm = next(ln for ln in text.splitlines() if ln.split()[:3] == ["tau10", "margin", "gm_db"])
    assert gm.count("unstable (Z = 2)") == 2
    assert "-4.2" not in gm  # the crossing of an unstable loop is not printed as a margin
    assert "–  unstable loop: no margin" in gm


def test_only_one_unstable_loop_still_has_no_difference(files, tmp_path):
    r = synthetic_result()
    stable = dataclasses.replace(r.cases["tau10"], margins=r.cases["no_delay"].margins)
    b = write_traces(dataclasses.replace(r, cases={**r.cases, "tau10": stable}),
                     tmp_path / "b" / "t.h5")
    row = _rows(compare_traces(files[0], b))[("tau10", "margin gm_db")]
    assert (row.a, row.b, row.diff) == ("unstable (Z = 2)", 38.53, None)


def test_the_same_infinity_twice_reads_both_inf(diverged_files):
    comp = compare_traces(*diverged_files)
    row = _rows(comp)[("tau10", "settling_time_s")]
    assert (row.diff, row.note) == (None, "both ∞")
    line = next(ln for ln in comparison_text(comp).splitlines()
                if ln.split()[:2] == ["tau10", "settling_time_s"])
    assert line.split()[2:] == ["inf", "inf", "both", "∞"]


def test_metrics_over_different_horizons_are_marked(diverged_files):
    comp = compare_traces(*diverged_files)
    rows = _rows(comp)
    note = "different horizons: 100.4 s vs 119.8 s"
    for key in ("iae", "peak"):
        assert rows[("tau10", key)].note == note
    assert rows[("tau10", "iae")].diff == pytest.approx(12017.1 - 12296.0)
    # the horizon itself and the growth rate are no quantity over it
    for key in ("t_valid_s", "growth_rate"):
        assert rows[("tau10", key)].note is None
    assert rows[("tau10", "t_valid_s")].diff == pytest.approx(19.32)
    assert rows[("no_delay", "iae")].note is None  # no t_valid_s: nothing to say
    iae = next(ln for ln in comparison_text(comp).splitlines()
               if ln.split()[:2] == ["tau10", "iae"])
    assert iae.endswith(note)


def test_values_near_the_largest_float_are_drawn(files, tmp_path):
    """Review 14 finding 13: y ≡ 1e308 in A (B − A ≈ −1e308) made matplotlib's tick locator
    fail (``arange: cannot compute length``); the axes now stop at ±1e300."""
    import h5py

    a, b = files
    huge = tmp_path / "huge" / "traces.h5"
    huge.parent.mkdir()
    huge.write_bytes(a.read_bytes())
    with h5py.File(huge, "a") as f:
        f["cases/no_delay/y"][:] = 1e308
    data = compare_figure_data(huge, b)
    lims = {ax["id"]: ax["ylim"] for ax in data["axes"]}
    for lo, hi in lims.values():
        assert -1e300 <= lo < hi <= 1e300
    # ordinary values keep matplotlib's own limits
    assert all(ax["ylim"] is None for ax in compare_figure_data(a, b)["axes"])
    result = CliRunner().invoke(app, ["compare", str(huge), str(b), "--out", str(tmp_path)])
    assert result.exit_code == 0, (result.output[-1000:], result.exception)
    assert (tmp_path / "compare_synthetic_y.png").exists()
