"""The DOB on the controller side of a delayed loop alone (Figs 1.6/7.1, Kato et al.)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from delaycomp.api import simulate
from delaycomp.scenario import parse_scenario

PLANT = {"type": "tf", "num": [1.0], "den": [1.0, 1.0]}  # minimum phase: exact inverse allowed


def _dlsim(num, den, dt, u, method="bilinear"):
    """An independent discretisation: scipy's, through a state-space realisation."""
    A, B, C, D, _ = scipy.signal.cont2discrete(scipy.signal.tf2ss(num, den), dt, method=method)
    return scipy.signal.dlsim((A, B, C, D, dt), u)[1].ravel()


def _late(x, m):
    return np.concatenate([np.zeros(m), x[:-m]])


def test_delayed_dob_alone_satisfies_its_defining_equation(block_alone):
    # d̂ = Q·Pm⁻¹·y − Q·e^(−sτ_m)·(u − d̂), then −d̂ through the plant's own input delay
    dt, tau, q_tau = 0.01, 0.5, 0.1
    blk = block_alone({"type": "dob_delayed", "inverse": "exact", "q_tau": q_tau,
                       "q_order": 2}, plant=PLANT, dt=dt, t_end=10.0, delay=tau)
    t = blk.t
    u = np.sin(0.7 * t) + (t >= 2.0)
    y = 0.2 * np.sin(2.0 * t) + 0.05 * t
    out = blk.run({"u": u, "y_meas": y}, ["dob_delayed/d_hat", "dob_delayed/d_hat_delayed"])
    d_hat = out["dob_delayed/d_hat"]
    m = round(tau / dt)
    qn, qd = [1.0], np.polymul([q_tau, 1.0], [q_tau, 1.0])
    # the recorded d̂ in the delayed branch (which is m samples old): an independent Tustin
    # discretisation of both filters must give the same d̂ back
    check = (_dlsim(np.polymul(qn, [1.0, 1.0]), qd, dt, y)
             - _dlsim(qn, qd, dt, _late(u - d_hat, m)))
    np.testing.assert_allclose(d_hat, check, atol=1e-10)
    np.testing.assert_allclose(out["dob_delayed/d_hat_delayed"], _late(d_hat, m), atol=1e-12)
    slot = blk.loop.slot("plant_input")
    assert (slot[-1].signal, slot[-1].gain) == ("dob_delayed/d_hat_delayed", -1.0)
    assert blk.loop.design["dob_delayed"]["tau_model"] == pytest.approx(tau)


def test_delayed_dob_with_exact_model_and_delay_estimates_q_times_d():
    # with Pm = P and τ_m = τ the command terms cancel: Pm⁻¹·y − e^(−sτ)(u − d̂) = d, so d̂ = Q·d
    dt, tau, q_tau = 0.001, 0.4, 0.05
    sc = parse_scenario(f"""
time: {{dt: {dt}, t_end: 6}}
plant: {{type: tf, num: [1], den: [1, 1]}}
controller: {{type: tf, num: [1], den: [1]}}
reference: {{type: constant, value: 0}}
delay: {{type: constant, tau: {tau}}}
disturbance: {{type: step, amplitude: 0.1, t0: 1.0}}
compensators: [{{type: dob_delayed, inverse: exact, q_tau: {q_tau}, q_order: 2}}]
record: {{signals: [t, d, y, dob_delayed/d_hat]}}
analysis: {{margins: false}}
""")
    case = simulate(sc).cases["main"]
    want = _dlsim([1.0], np.polymul([q_tau, 1.0], [q_tau, 1.0]), dt, case.signals["d"])
    err = np.max(np.abs(case.signals["dob_delayed/d_hat"] - want))
    assert err < 0.01 * 0.1  # 1 % of the step: the ZOH plant against the Tustin inverse
