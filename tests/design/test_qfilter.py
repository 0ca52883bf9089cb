"""Q-filters, the NMP-DOB nominal model and the DOB loops (thesis eqs. 2-1 … 2-6, 5-10, 5-11)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from delaycomp.design.mp_approx import THESIS_APPROXIMATIONS
from delaycomp.design.qfilter import (
    binomial_q,
    default_tau_q,
    dob_inner_loop,
    dob_outer_loop,
    modified_nominal_model,
    nominal_inverse,
    q_times_inverse,
    relative_degree,
    user_q,
)
from delaycomp.errors import DesignError

PLANT_NUM = (-34.16, -144.4, 7047.0, 557.2)  # eq. 5-1
PLANT_DEN = (1.0, 13.18, 95.93, 14.61, 31.94, 0.0)
EQ59 = THESIS_APPROXIMATIONS["5-9"]
W = np.geomspace(1e-2, 1e3, 37)


@pytest.fixture(scope="module")
def plant() -> control.TransferFunction:
    return control.tf(list(PLANT_NUM), list(PLANT_DEN))


@pytest.fixture(scope="module")
def pm():
    return modified_nominal_model(PLANT_NUM, PLANT_DEN, EQ59)


# ------------------------------------------------------------------------------- Q-filters


def test_binomial_q():
    q = binomial_q(0.2, 3)
    np.testing.assert_allclose(q.den[0][0], np.poly([-5.0, -5.0, -5.0]) * 0.2 ** 3)
    np.testing.assert_allclose(q.num[0][0], [1.0])
    assert q.dcgain() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="tau"):
        binomial_q(0.0)
    with pytest.raises(ValueError, match="order"):
        binomial_q(0.1, 0)


def test_user_q_is_checked():
    assert user_q([1.0], [0.1, 1.0]).dcgain() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="proper"):
        user_q([1.0, 0.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="stable"):
        user_q([1.0], [1.0, -1.0])


# ------------------------------------------------------------------------- nominal model


def test_modified_nominal_model_has_relative_degree_2(pm):
    # Pm = (N_rest N_approx)/(D_P D_approx): degree 2 + 2 over 5 + 1
    assert pm.relative_degree == 2
    assert relative_degree(pm.num, pm.den) == 2
    assert len(pm.num) == 5
    assert len(pm.den) == 7
    np.testing.assert_allclose(pm.den, np.polymul(PLANT_DEN, EQ59.den))
    assert np.all(np.roots(pm.num).real < 0)  # minimum phase
    # Pm(jω) = P_n(jω) · A(jω)/N_P(jω)
    s = 1j * W
    pn = np.polyval(PLANT_NUM, s) / np.polyval(PLANT_DEN, s)
    a = np.polyval(EQ59.num, s) / np.polyval(EQ59.den, s)
    np.testing.assert_allclose(pm.tf(s), pn * a / np.polyval(pm.n_p, s), rtol=1e-9)


def test_modified_nominal_model_rejects_another_n_p():
    with pytest.raises(ValueError, match="RHP"):
        modified_nominal_model(PLANT_NUM, PLANT_DEN, THESIS_APPROXIMATIONS["5-13"])
    with pytest.raises(DesignError, match="no RHP zero"):
        modified_nominal_model((1.0, 2.0), (1.0, 3.0, 2.0), EQ59)
    # a plain (num, den) pair is accepted
    assert modified_nominal_model(PLANT_NUM, PLANT_DEN, (EQ59.num, EQ59.den)).num == \
        modified_nominal_model(PLANT_NUM, PLANT_DEN, EQ59).num


def test_nominal_inverse_needs_minimum_phase(pm):
    inv = nominal_inverse(pm.num, pm.den)
    np.testing.assert_allclose(inv(2j) * pm.tf(2j), 1.0, rtol=1e-12)
    with pytest.raises(DesignError, match="not minimum phase"):
        nominal_inverse(PLANT_NUM, PLANT_DEN)


def test_q_times_inverse_improper_is_refused(pm):
    with pytest.raises(DesignError) as exc:
        q_times_inverse(binomial_q(0.1, 1), pm.num, pm.den)
    assert str(exc.value) == ("Q·Pm⁻¹ is improper: Pm has relative degree 2, so Q needs "
                              "relative degree ≥ 2 (found 1)")
    f = q_times_inverse(binomial_q(0.1, 2), pm.num, pm.den)
    assert relative_degree(f.num[0][0], f.den[0][0]) == 0
    control.ss(f)  # proper: realisable
    s = 1j * W
    np.testing.assert_allclose(f(s), binomial_q(0.1, 2)(s) / pm.tf(s), rtol=1e-9)


# ------------------------------------------------------------------------------ the loops


@pytest.mark.parametrize(("tau", "gm_db", "pm_deg"), [(0.1, 0.2, 4.3), (0.2, 8.1, 68.4),
                                                      (0.5, 19.7, 72.8)])
def test_inner_loop_margins_with_the_real_plant(plant, pm, tau, gm_db, pm_deg):
    L = dob_inner_loop(plant, pm, binomial_q(tau, 2))
    m = L.margins()
    assert m.stable
    assert L.stable
    assert m.gm_db == pytest.approx(gm_db, abs=0.3)
    assert m.pm_deg == pytest.approx(pm_deg, abs=1.0)
    # the polynomial form equals the factor-by-factor evaluation of eq. 5-10
    np.testing.assert_allclose(L.tf(1j * W), L.frequency_response(W), rtol=1e-9)


@pytest.mark.parametrize("tau", [0.02, 0.05])
def test_inner_loop_is_unstable_for_a_fast_q(plant, pm, tau):
    L = dob_inner_loop(plant, pm, binomial_q(tau, 2))
    assert not L.stable
    assert not L.margins().stable


def test_inner_loop_with_pm_as_a_plain_tf_gives_the_same_margins(plant, pm):
    a = dob_inner_loop(plant, pm, binomial_q(0.2, 2)).margins()
    b = dob_inner_loop(plant, pm.tf, binomial_q(0.2, 2)).margins()
    assert b.stable
    assert b.gm_db == pytest.approx(a.gm_db, abs=1e-6)
    assert b.pm_deg == pytest.approx(a.pm_deg, abs=1e-6)


def test_inner_loop_with_the_nominal_plant_is_q_over_1_minus_q(pm):
    # thesis Fig. 5.7 text: GM ∞, PM 90°; exactly so for a first-order Q (L = 1/(τs)) ...
    L1 = dob_inner_loop(pm, pm, binomial_q(0.2, 1))
    np.testing.assert_allclose(L1.num, [1.0])
    np.testing.assert_allclose(L1.den, [0.2, 0.0])
    m1 = L1.margins()
    assert m1.gm_db == np.inf
    assert m1.phase_crossings == ()
    assert m1.pm_deg == pytest.approx(90.0, abs=1e-9)
    # ... while the second-order Q that Pm's relative degree 2 needs gives 1/(τs(τs + 2)):
    # still no phase crossover, but PM = 76.3° for every τ
    for tau in (0.1, 0.5):
        m2 = dob_inner_loop(pm, pm, binomial_q(tau, 2)).margins()
        assert m2.gm_db == np.inf
        assert m2.phase_crossings == ()
        assert m2.pm_deg == pytest.approx(76.345, abs=1e-2)


def test_default_tau_q_is_the_smallest_with_6_db(plant, pm):
    choice = default_tau_q(plant, pm)
    assert 0.1 < choice.tau < 0.2
    assert choice.margins.stable
    assert choice.margins.gm_db >= 6.0
    lower = dob_inner_loop(plant, pm, binomial_q(choice.tau * (1 - 2e-3), 2)).margins()
    assert not (lower.stable and lower.gm_db >= 6.0)
    coarse = default_tau_q(plant, pm, candidates=[0.05, 0.1, 0.2, 0.5], refine=False)
    assert coarse.tau == 0.2
    assert [t for t, *_ in coarse.scanned] == [0.05, 0.1, 0.2]
    with pytest.raises(DesignError, match="no τ_Q"):
        default_tau_q(plant, pm, candidates=[0.01, 0.05])


def test_outer_loop(plant, pm):
    C = control.tf([0.05, 0.01], [1.0, 0.0])
    Q = binomial_q(0.2, 2)
    # with P = Pm the DOB is transparent: L_outer = C·Pm
    nominal = dob_outer_loop(C, pm, pm, Q)
    np.testing.assert_allclose(nominal.tf(1j * W), (C * pm.tf)(1j * W), rtol=1e-9)
    real = dob_outer_loop(C, plant, pm, Q)
    np.testing.assert_allclose(real.tf(1j * W), real.frequency_response(W), rtol=1e-8)
    s = 1j * W
    P, Pm, Qs, Cs = plant(s), pm.tf(s), Q(s), C(s)
    np.testing.assert_allclose(real.frequency_response(W), Cs * P * Pm / (Pm * (1 - Qs) + P * Qs),
                               rtol=1e-12)
    # the plant integrator is cancelled structurally, not left as a closed-loop pole at 0
    assert np.all(np.abs(real.closed_loop_poles) > 1e-9)
