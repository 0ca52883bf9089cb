"""The report's DOB residual readings against an independent python-control computation."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from delaycomp.design import qfilter
from delaycomp.design.mp_approx import THESIS_APPROXIMATIONS
from delaycomp.design.plants import TOWER_TRAINER_60_DEN, TOWER_TRAINER_60_NUM
from delaycomp.report.disturbance import (
    inner_margin_text,
    q_bandwidth_reason,
    rejection_bandwidth,
    residual_factor,
    tau_q_for_bandwidth,
)

TAU_Q = 0.1683


def _design(tau_q: float = TAU_Q) -> dict:
    """A DOB design record as the ``dob`` block writes it (eq. 5-9, binomial Q of order 2)."""
    a = THESIS_APPROXIMATIONS["5-9"]
    pm = qfilter.modified_nominal_model(TOWER_TRAINER_60_NUM, TOWER_TRAINER_60_DEN, a)
    q = qfilter.binomial_q(tau_q, 2)
    return {"q_num": list(np.ravel(q.num[0][0])), "q_den": list(np.ravel(q.den[0][0])),
            "approx_num": list(a.num), "approx_den": list(a.den), "n_p": list(pm.n_p),
            "pm_num": list(pm.num), "pm_den": list(pm.den),
            "plant_tf": {"num": list(TOWER_TRAINER_60_NUM), "den": list(TOWER_TRAINER_60_DEN)}}


def _dob_without_controller(d: dict) -> control.TransferFunction:
    # d → y with the DOB around the plant and no outer loop: y = P·(d − d̂),
    # d̂ = Q/(1 − Q)·Pm⁻¹·y, formed by python-control's own feedback
    p = control.tf(d["plant_tf"]["num"], d["plant_tf"]["den"])
    q = control.tf(d["q_num"], d["q_den"])
    qi = qfilter.q_times_inverse((d["q_num"], d["q_den"]), d["pm_num"], d["pm_den"])
    return control.feedback(p, qi * control.feedback(1, q, sign=1))  # 1/(1 − Q)


@pytest.mark.parametrize("omega", [0.1, 1.0, 3.0, 10.0])
def test_the_residual_factor_is_the_dob_loop_over_the_plant_without_a_controller(omega):
    d = _design()
    h = _dob_without_controller(d)
    p = control.tf(d["plant_tf"]["num"], d["plant_tf"]["den"])
    expected = abs(complex(h(1j * omega))) / abs(complex(p(1j * omega)))
    assert float(residual_factor(d, omega)) == pytest.approx(expected, rel=1e-6)


def test_rejection_bandwidth_is_where_the_factor_reaches_minus_3_db():
    d = _design()
    wb = rejection_bandwidth(d)
    assert float(residual_factor(d, wb)) == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    w = np.geomspace(1e-3, wb * 0.999, 200)
    assert np.all(residual_factor(d, w) < 1 / math.sqrt(2))
    # a faster Q widens the band
    assert rejection_bandwidth(d, tau_q=TAU_Q / 2) > 1.5 * wb


def test_tau_q_for_a_bandwidth_inverts_rejection_bandwidth():
    d = _design()
    tau = tau_q_for_bandwidth(d, 12.0)
    assert rejection_bandwidth(d, tau_q=tau) == pytest.approx(12.0, rel=1e-3)
    assert tau < TAU_Q


def test_the_reason_quantifies_the_needed_tau_q_and_its_cost():
    d = _design()
    text = q_bandwidth_reason(d, 1.0, 138.3, without="H∞ loop", measured=36.13, target=0.1,
                              target_text="10 % of the step")
    factor = float(residual_factor(d, 1.0))
    assert f"{factor:.3f}" in text
    assert "a measured ratio of 0.261" in text  # 36.13/138.3
    need = float(text.split("needs τ_Q ≤ ")[1].split(" s")[0])
    # at the τ_Q it names, the predicted residual is the row's target (to its printed digits)
    assert float(residual_factor(d, 1.0, need)) * 138.3 == pytest.approx(0.1, rel=5e-3)
    # and the inner loop (eq. 5-10, real plant) is unstable there: checked independently
    inner = qfilter.dob_inner_loop((d["plant_tf"]["num"], d["plant_tf"]["den"]),
                                   (d["pm_num"], d["pm_den"]), qfilter.binomial_q(need, 2))
    assert not inner.margins().stable
    assert "where the inner loop is unstable" in text
    assert q_bandwidth_reason({}, 1.0, 138.3, without="x") == ""


def test_the_inner_loop_text_tells_unstable_from_an_infinite_margin():
    d = _design()
    assert inner_margin_text(d, 0.02) == "the inner loop is unstable"
    assert inner_margin_text(d, TAU_Q).startswith("the inner loop keeps 6.0")
    # with the nominal model as the plant (P = Pm) the inner loop Q/(1 − Q) has GM ∞ and is
    # stable: an infinite margin is not "unstable"
    nominal = {**d, "plant_tf": {"num": d["pm_num"], "den": d["pm_den"]}}
    assert inner_margin_text(nominal, TAU_Q) == "the inner loop keeps ∞ dB of gain margin"
