"""Thesis ch. 7: the NMP-DOB and the adaptive SP combined (Figs 7.5, 7.6), and the DOB on the
controller side for time-delayed systems (Figs 1.6/7.1, block ``dob_delayed``).

Measured at τ = 10 s, d = sin t, unit step (configs/fig7_5.yaml, fig7_6.yaml, fast mode): the
adaptive SP alone diverges ("adaptive SP design alone is not sufficient"); the NMP-DOB at the
plant with the classical SP stays bounded with a swing of ±27 (full 200 s run: ±26.8 over the last
50 s, ±32 from t = 20 s; the prototype measured ±31.8) — bounded, not tracking. The controller-side
DOB is checked against theory: with an exact model of a minimum-phase plant it removes a constant
input disturbance behind a delay at steady state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from delaycomp.api import run_scenario, simulate
from delaycomp.errors import TopologyError
from delaycomp.scenario import load_scenario
from delaycomp.traces import read_traces

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.fixture(scope="module")
def fig7_6(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig7_6")
    _, trace, figures = run_scenario(CONFIGS / "fig7_6.yaml", out_dir=out, fast=True)
    return read_traces(trace), figures


def _swing(c, window=50.0):
    m = c.t >= c.t[-1] - window
    return float(np.ptp(c.signals["y"][m]) / 2.0)


def test_fig7_5_adaptive_sp_alone_diverges(tmp_path):
    _, trace, figures = run_scenario(CONFIGS / "fig7_5.yaml", out_dir=tmp_path, fast=True)
    tr = read_traces(trace)
    assert tr.cases["adaptive_sp"].status == "diverged"
    assert tr.cases["no_sp"].status == "diverged"
    assert any(str(f).endswith(".png") for f in figures)


def test_fig7_6_cases_behave_as_measured(fig7_6):
    tr, figures = fig7_6
    c = tr.cases
    assert c["adaptive_sp"].status == "diverged"
    assert c["dob"].status == "diverged"                # the DOB does nothing for the delay
    assert c["dob_adaptive_sp_fast"].status == "diverged"   # λ = 0.995, P0 = 1e4
    for name in ("dob_classical_sp", "dob_adaptive_sp"):
        assert c[name].status == "ok"
    # DOB at the plant + classical SP: bounded, ±27 around the step (measured 27.5 over
    # 100–150 s in fast mode, 26.8 over 150–200 s; ±32 from 20 s, the prototype's ±31.8).
    # The bounds: the swing decays slowly over the run, so a window anywhere after 2τ falls in
    # 24…34; below 24 or above 34 the loop changed.
    sw = _swing(c["dob_classical_sp"])
    assert 24.0 <= sw <= 34.0
    tail = c["dob_classical_sp"].t >= 100.0
    assert abs(np.mean(c["dob_classical_sp"].signals["y"][tail]) - 1.0) < 1.0
    assert 24.0 <= _swing(c["dob_adaptive_sp"]) <= 34.0
    # the controller-side DOB is worse at 1 rad/s: the plant sees d − Q·d(t − τ)
    assert _swing(c["dob_delayed_classical_sp"]) > 3.0 * sw
    assert any(str(f).endswith(".png") for f in figures)


def test_fig7_6_report_rows(fig7_6):
    from delaycomp.report import DIFFERS, MATCH, ROW_BUILDERS

    tr, _ = fig7_6
    rows = {(r.rule, r.case): r for b in ROW_BUILDERS["fig7_6"] for r in b(tr)}
    assert rows[("fig7_6.better", "dob_adaptive_sp")].verdict == MATCH
    track = rows[("fig7_6.tracking", "dob_adaptive_sp")]
    assert track.verdict == DIFFERS
    assert "NOT tracking" in track.ours
    assert rows[("fig7_6.tau_hat", "dob_adaptive_sp")].verdict == DIFFERS
    assert "bounded, not tracking" in rows[("fig7_6.swing", "dob_classical_sp")].ours


_THEORY = """
name: dob_delayed_theory
time: {dt: 0.01, t_end: 60}
plant: {type: tf, num: [1.0], den: [1.0, 1.0]}
controller: {type: tf, num: [0.5], den: [1.0]}
reference: {type: constant, value: 0.0}
delay: {type: constant, tau: 2.0}
disturbance: {type: step, amplitude: 1.0, t0: 5.0}
cases:
  none: {}
  dob_delayed:
    compensators: [{type: dob_delayed, inverse: exact, q_tau: 0.5, q_order: 1}]
    record: {signals: [dob_delayed/d_hat]}
"""


def test_controller_side_dob_removes_a_constant_disturbance_behind_a_delay(tmp_path):
    # P = 1/(s+1), K = 0.5 (no integral action), τ = 2 s, d = 1 from t = 5 s.
    # Without the DOB: y → d·P(0)/(1 + K·P(0)) = 1/1.5. With it, exact model: d̂ = Q·d, the plant
    # sees d − (Q·d)(t − τ) → 0, so y → 0 and d̂ → d.
    path = tmp_path / "theory.yaml"
    path.write_text(_THEORY)
    res = simulate(load_scenario(path))
    none, dobd = res.cases["none"], res.cases["dob_delayed"]
    assert none.signals["y"][-1] == pytest.approx(1.0 / 1.5, abs=1e-6)
    assert abs(dobd.signals["y"][-1]) < 1e-6
    assert dobd.signals["dob_delayed/d_hat"][-1] == pytest.approx(1.0, abs=1e-6)
    # d̂ = Q·d exactly (exact model): before the step it is zero, a first-order rise after it
    t, dh = dobd.t, dobd.signals["dob_delayed/d_hat"]
    assert np.all(np.abs(dh[t < 5.0 - 1e-9]) < 1e-12)
    k = np.searchsorted(t, 5.0 + 0.5)            # one Q time constant after the step
    assert dh[k] == pytest.approx(1.0 - np.exp(-1.0), abs=0.02)


def test_controller_side_dob_needs_a_delay(tmp_path):
    path = tmp_path / "nodelay.yaml"
    path.write_text(_THEORY.replace("tau: 2.0", "tau: 0.0"))
    with pytest.raises(TopologyError, match="dob_delayed"):
        simulate(load_scenario(path))
