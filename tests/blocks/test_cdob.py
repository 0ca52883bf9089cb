"""The communication disturbance observer alone (Figs 2.4–2.6, eq. 2-18/2-19)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

PLANT = {"type": "tf", "num": [1.0], "den": [1.0, 1.0]}  # minimum phase: the exact inverse
Q_TAU, Q_ORDER = 0.1, 2


def _dlsim(num, den, dt, u, method):
    """An independent discretisation: scipy's, through a state-space realisation."""
    A, B, C, D, _ = scipy.signal.cont2discrete(scipy.signal.tf2ss(num, den), dt, method=method)
    return scipy.signal.dlsim((A, B, C, D, dt), u)[1].ravel()


def _q():
    return [1.0], np.polymul([Q_TAU, 1.0], [Q_TAU, 1.0])


def test_cdob_alone_is_q_u_minus_q_inverse_y_fed_back_through_the_model(block_alone):
    blk = block_alone({"type": "cdob", "q_tau": Q_TAU, "q_order": Q_ORDER}, plant=PLANT,
                      dt=0.01, t_end=10.0)
    t = blk.t
    u = np.sin(0.5 * t) + (t >= 1.0)
    y = 0.3 * np.cos(t) - 0.1 * t
    out = blk.run({"u": u, "y_meas": y}, ["cdob/nd_hat", "cdob/y_nd"])
    qn, qd = _q()
    # an independent discretisation of the block's two filters (Tustin) and its model (ZOH)
    nd = (_dlsim(qn, qd, 0.01, u, "bilinear")
          - _dlsim(np.polymul(qn, [1.0, 1.0]), qd, 0.01, y, "bilinear"))
    np.testing.assert_allclose(out["cdob/nd_hat"], nd, atol=1e-10)
    np.testing.assert_allclose(out["cdob/y_nd"], _dlsim([1.0], [1.0, 1.0], 0.01, nd, "zoh"),
                               atol=1e-10)
    # it acts on the controller's input: e = r − y_meas − P_n·ND̂
    assert blk.loop.slot("feedback")[-1].signal == "cdob/y_nd"
    assert blk.loop.slot("feedback")[-1].gain == -1.0
    assert blk.loop.design["cdob"]["inverse"] == "exact"


def test_cdob_estimates_the_network_disturbance_u_minus_delayed_u(block_alone):
    # y = P·u(t − τ): the CDOB's estimate is Q·(u − u·e^(−sτ)) (eq. 2-18), no delay value used
    dt, tau = 0.001, 0.5
    blk = block_alone({"type": "cdob", "q_tau": Q_TAU, "q_order": Q_ORDER}, plant=PLANT,
                      dt=dt, t_end=8.0)
    t = blk.t
    u = np.sin(1.3 * t) + 0.5 * (t >= 0.2)
    m = round(tau / dt)
    u_late = np.concatenate([np.zeros(m), u[:-m]])
    y = _dlsim([1.0], [1.0, 1.0], dt, u_late, "zoh")
    nd = blk.run({"u": u, "y_meas": y}, ["cdob/nd_hat"])["cdob/nd_hat"]
    want = _dlsim(*_q(), dt, u - u_late, "bilinear")
    assert np.max(np.abs(nd - want)) < 0.01 * np.max(np.abs(want))


def test_cdob_on_an_nmp_model_warns_with_the_exact_inverse_and_uses_the_mp_one_by_default(
        block_alone):
    nmp = {"type": "tower_trainer_60"}
    exact = block_alone({"type": "cdob", "inverse": "exact", "q_tau": 0.2, "q_order": 2},
                        plant=nmp, dt=0.01, t_end=5.0)
    assert any("unstable" in w for w in exact.loop.ctx.warnings)
    auto = block_alone({"type": "cdob", "q_tau": 0.2, "q_order": 2}, plant=nmp, dt=0.01,
                       t_end=5.0)
    d = auto.loop.design["cdob"]
    assert d["inverse"] == "mp_approx"
    # Pm has the MP approximation's minimum-phase numerator: every zero in the open LHP
    assert np.all(np.roots(d["pm_num"]).real < 0)
    # P_n/Pm at DC is N_P(0)/A(0) of eq. 5-9: −12.449/(−72.63/6.963)
    assert d["pn_over_pm_dc"] == pytest.approx(12.449088 / (72.63 / 6.963), rel=1e-6)
