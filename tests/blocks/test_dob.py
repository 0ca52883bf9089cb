"""The disturbance observer against theory (thesis ch. 2.2.1, eq. 2-1…2-3) and the ch. 5 claims.

The closed forms are computed independently with python-control and simulated with its
``forced_response`` on a fine grid; our kernel simulates the discretised blocks of the loop.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest

from delaycomp.api import run_scenario, simulate
from delaycomp.errors import DesignError
from delaycomp.scenario import parse_scenario
from delaycomp.traces import read_traces

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

# A minimum-phase plant and its (20 % wrong) nominal model, relative degree 1
P_NUM, P_DEN = [1.2, 2.4], [1, 4, 3]          # 1.2 (s + 2)/((s + 1)(s + 3))
PN_NUM, PN_DEN = [1, 2], [1, 4, 3]           # (s + 2)/((s + 1)(s + 3))
TAU_Q = 0.1                                  # Q = 1/(0.1 s + 1)^2

OPEN_LOOP_DOB = f"""
name: dob_closed_forms
time: {{dt: 0.001, t_end: 6}}
plant: {{type: tf, num: {P_NUM}, den: {P_DEN}}}
controller: {{type: tf, num: [1], den: [1]}}
compensators:
  - {{type: open_loop}}
  - type: dob
    inverse: exact
    model: {{type: tf, num: {PN_NUM}, den: {PN_DEN}}}
    q_tau: {TAU_Q}
    q_order: 2
analysis: {{margins: false}}
"""


def _closed_forms():
    """eq. 2-1, 2-2, 2-3 for P = 1.2·N/D and Pn = N/D (N = s + 2, D = (s + 1)(s + 3)).

    With a common N/D the denominator Pn + (P − Pn)Q = (N/D)(1 + 0.2Q); cancelling N/D by hand
    keeps python-control away from the repeated poles a numerical minreal leaves split.
    """
    s = control.tf("s")
    N, D = control.tf(PN_NUM, [1]), control.tf(PN_DEN, [1])
    Q = 1 / (TAU_Q * s + 1) ** 2
    k = 1.2
    one_plus = 1 + (k - 1) * Q                                     # (P − Pn)Q/Pn + 1
    gry = k * N / D / one_plus                                    # eq. 2-1: P·Pn/den
    gdy = k * N / D * (1 - Q) / one_plus                          # eq. 2-2: P·Pn(1 − Q)/den
    gsy = k * Q / one_plus                                        # eq. 2-3: P·Q/den
    # sanity: the simplification is the printed formula, at a few frequencies
    P, Pn = control.tf(P_NUM, P_DEN), control.tf(PN_NUM, PN_DEN)
    for w in (0.3, 2.0, 17.0):
        jw = 1j * w
        den = Pn(jw) + (P(jw) - Pn(jw)) * Q(jw)
        assert np.isclose(gry(jw), P(jw) * Pn(jw) / den)
        assert np.isclose(gdy(jw), P(jw) * Pn(jw) * (1 - Q(jw)) / den)
        assert np.isclose(gsy(jw), P(jw) * Q(jw) / den)
    return (control.minreal(gry, verbose=False), control.minreal(gdy, verbose=False),
            control.minreal(gsy, verbose=False))


def _sim(text, **overrides):
    sc = parse_scenario(text, overrides=[f"{k}={v}" for k, v in overrides.items()])
    return simulate(sc).cases["main"]


@pytest.mark.parametrize("which", ["r", "d", "noise"])
def test_dob_responses_match_closed_forms(which):
    """y from r, d and σ: eq. 2-1, 2-2 and −(2-3) (σ enters y_meas = y + σ)."""
    Gry, Gdy, Gsy = _closed_forms()
    if which == "r":
        case = _sim(OPEN_LOOP_DOB)
        G, inp = Gry, "r"
    elif which == "d":
        case = _sim(OPEN_LOOP_DOB, reference="{type: constant, value: 0}",
                    disturbance="{type: sine, amplitude: 1, omega: 3}")
        G, inp = Gdy, "d"
    else:
        case = _sim(OPEN_LOOP_DOB, reference="{type: constant, value: 0}",
                    noise="{type: gaussian, std: 1, hold: 0.05, seed: 4}")
        G, inp = -Gsy, "noise"
    t, y, u = case.t, case.signals["y"], case.signals[inp]
    # the inputs are staircases on the 1 ms grid: the closed form sampled with a zero-order hold
    # sees exactly that input; the kernel discretises each block of the loop separately
    # (Tustin Q, ZOH plant), so the two agree to O(dt)
    ref = control.forced_response(control.sample_system(G, t[1] - t[0], "zoh"), T=t,
                                  U=u).outputs
    scale = np.max(np.abs(ref))
    assert scale > 0.05
    np.testing.assert_allclose(y, ref, atol=5e-3 * scale)


def test_classical_dob_removes_a_constant_input_disturbance():
    text = """
name: dob_step
time: {dt: 0.005, t_end: 40}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [2], den: [1]}          # proportional: leaves an offset alone
reference: {type: constant, value: 0}
disturbance: {type: step, amplitude: 1, t0: 5}
analysis: {margins: false}
cases:
  controller: {}
  dob: {compensators: [{type: dob, inverse: exact, q_tau: 0.2, q_order: 1}]}
"""
    res = simulate(parse_scenario(text))
    y_c = res.cases["controller"].signals["y"]
    y_d = res.cases["dob"].signals["y"]
    assert y_c[-1] == pytest.approx(1 / 3, rel=1e-3)   # P(0)/(1 + K P(0)) = 1/3
    assert abs(y_d[-1]) < 1e-6                          # 1 − Q(0) = 0: removed completely
    d_hat = res.cases["dob"].signals.get("dob/d_hat")
    assert d_hat is None or d_hat[-1] == pytest.approx(1.0, abs=1e-6)


def test_improper_q_times_inverse_is_refused():
    text = OPEN_LOOP_DOB.replace("q_order: 2", "q_order: 1").replace(
        f"model: {{type: tf, num: {PN_NUM}, den: {PN_DEN}}}",
        "model: {type: tf, num: [1], den: [1, 4, 3]}")
    with pytest.raises(DesignError, match=r"Pm has relative degree 2, so Q needs relative "
                                          r"degree ≥ 2 \(found 1\)"):
        simulate(parse_scenario(text))


def test_classical_dob_on_the_nmp_plant_is_unstable_and_warned():
    text = """
name: classical_nmp
time: {dt: 0.01, t_end: 20}
plant: {type: tower_trainer_60}
controller: {type: hinf_mixsyn}
divergence: {bound: 1.0e4}
compensators: [{type: dob, inverse: exact, q_tau: 0.2}]
"""
    case = simulate(parse_scenario(text)).cases["main"]
    assert case.status == "diverged"
    assert any("eq. 2-6" in w for w in case.warnings)
    assert case.loops["dob_inner"]["margins"].stable is False


def test_fig5_10_dob_reduces_the_disturbance_3x_with_6db_inner_margin(tmp_path):
    _, trace, _ = run_scenario(CONFIGS / "fig5_10.yaml", out_dir=tmp_path, plot=False)
    tr = read_traces(trace)
    rms_c = tr.cases["controller"].metrics["rms_vs_nominal"]
    rms_d = tr.cases["dob"].metrics["rms_vs_nominal"]
    assert rms_c / rms_d >= 3.0
    inner = tr.cases["dob"].loops["dob_inner"]["margins"]
    assert inner.stable
    assert inner.gm_db >= 6.0 - 1e-3
    assert "dob/d_hat" in tr.cases["dob"].signals
    # |d → y| at 1 rad/s of the H∞ loop alone is ≈ 128 (issue's measurement): the RMS of a
    # 1 rad/s sine through it is ≈ 128/√2 ≈ 90; ours includes the start-up transient
    assert 85 < rms_c < 110
    # and the reproduction report reads the same numbers from the file
    from delaycomp.report import render_report

    text = render_report([tr], base=tmp_path)
    row = next(line for line in text.splitlines() if "disturbance reduction by the NMP-DOB" in line)
    assert f"{rms_c / rms_d:.2f}×" in row
    assert "| match |" in row
    from delaycomp.report import BY_CONSTRUCTION, DIFFERS, ROW_BUILDERS
    from delaycomp.report.disturbance import dob_design, rejection_bandwidth, residual_factor

    rows = {r.rule: r for b in ROW_BUILDERS["fig5_10"] for r in b(tr)}
    # the residual is read against the unit step: ±35-ish is neither "close" nor "eliminated"
    y_dob, y_nom = tr.cases["dob"].signals["y"], tr.cases["nominal"].signals["y"]
    half = slice(y_dob.size // 2, None)
    residual = float(np.max(np.abs(y_dob[half] - y_nom[half])))
    assert residual > 10.0
    close = rows["fig5_10.close"]
    assert close.verdict == DIFFERS
    assert "§5.5" in close.thesis  # one row for both claims: the counts do not double
    # the why gives the Q-bandwidth factor of this trace's own design at d's 1 rad/s ...
    design = dob_design(tr.cases["dob"])
    assert f"{float(residual_factor(design, 1.0)):.3f}" in close.why
    # ... and the measured ratio of the two residuals
    y_c = tr.cases["controller"].signals["y"]
    res_c = float(np.max(np.abs(y_c[half] - y_nom[half])))
    assert f"a measured ratio of {residual / res_c:.3f}" in close.why
    assert rows["fig5_10.inner"].verdict == BY_CONSTRUCTION  # q_tau: auto, min_gm_db 6
    # "a bandwidth of 12 rad/s": the DOB's −3 dB rejection band, independently scanned
    w = np.geomspace(0.01, 100.0, 20001)
    band = w[np.argmax(residual_factor(design, w) >= 1 / np.sqrt(2))]
    assert band == pytest.approx(rejection_bandwidth(design), rel=1e-3)
    assert rows["fig5_5.bandwidth"].verdict == (DIFFERS if abs(band - 12.0) > 0.5 else "match")
    # the outer loop's margins are those of the analysed main loop (eq. 5-11)
    main = tr.cases["dob"].loops["main"]["margins"]
    assert f"GM {main.gm_db:.4g} dB" in rows["eq5_11.outer"].ours
    assert "sec5_4.signals" not in rows  # given once, with fig 5.9
