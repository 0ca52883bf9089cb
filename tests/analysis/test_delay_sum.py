"""A loop with several delays, Σ R_k(s)·e^(−sτ_k) (analysis.open_loop.DelaySum), against
independent computations (issue 10 §2, item 2).

* split into two equal halves, a one-delay loop is the same loop: every margin, Z and the
  rightmost pole agree with the one-delay engine (which shares none of the sum's code: the
  delay phase analytic there, tracked here; the pole orders counted there, measured here);
* a Smith predictor's loop K·[P·e^(−sτ) + P_m·(1 − e^(−sτ_m))] with P_m = P and τ_m = τ is
  K·P_m;
* with a wrong model delay: stability, Z and the rightmost pole against the closed loop with
  every delay replaced by a Padé approximant of order 10 (a rational loop: eigenvalues);
* an integrator that cancels between terms (P_m·(1 − e^(−sτ_m)) is finite at s = 0).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from delaycomp.analysis import (
    DelaySum,
    bode_data,
    frequency_response,
    loop_margins,
    nyquist_data,
)

K = control.tf([2.0, 2.0], [1.0, 0.0])      # PI, 2(s + 1)/s
P = control.tf([1.0], [1.0, 1.0])           # 1/(s + 1): K·P = 2/s
TAU = 1.5


def _sp(tau_m: float, plant=P, model=P, tau: float = TAU) -> DelaySum:
    return DelaySum([(K * plant, tau), (K * model, 0.0), (-(K * model), tau_m)])


@pytest.mark.parametrize("tau", [0.5, 2.0, 6.0])
def test_a_one_delay_loop_split_in_halves_is_the_same_loop(tau):
    R = control.tf([1.0], [1.0, 1.0, 0.0])
    one = loop_margins(R, delay=tau)
    two = loop_margins(DelaySum([(0.5 * R, tau), (0.5 * R, tau)]))
    for key in ("gm_db", "pm_deg", "wgc", "wpc", "dm_s"):
        assert getattr(two, key) == pytest.approx(getattr(one, key), rel=1e-9), key
    assert two.stable is one.stable
    assert two.unstable_poles == one.unstable_poles
    assert len(two.phase_crossings) == len(one.phase_crossings)
    np.testing.assert_allclose(np.array(two.phase_crossings)[:10],
                               np.array(one.phase_crossings)[:10], rtol=1e-9)
    if one.unstable_poles:
        assert two.max_real_pole == pytest.approx(one.max_real_pole, abs=1e-9)
        assert two.max_real_pole_freq == pytest.approx(one.max_real_pole_freq, abs=1e-9)
    n1, n2 = nyquist_data(R, delay=tau), nyquist_data(DelaySum([(0.5 * R, tau), (0.5 * R, tau)]))
    assert (n2.encirclements, n2.open_loop_unstable) == (n1.encirclements, n1.open_loop_unstable)


def test_an_exact_smith_predictor_is_the_ideal_loop():
    L = _sp(TAU)
    single = L.single()
    assert single is not None  # the delayed terms cancelled exactly
    assert single[1] == 0.0
    got, want = loop_margins(L), loop_margins(K * P)
    for key in ("gm_db", "pm_deg", "wgc", "dm_s", "max_real_pole"):
        assert getattr(got, key) == pytest.approx(getattr(want, key), rel=1e-12), key
    assert got.stable is True


def test_the_response_is_the_sum_of_the_delayed_terms():
    w = np.logspace(-2, 2, 50)
    s = 1j * w
    L = _sp(2.2)
    want = (2.0 / s) * (np.exp(-TAU * s) + 1.0 - np.exp(-2.2 * s))
    np.testing.assert_allclose(frequency_response(L, w), want, rtol=1e-12)
    np.testing.assert_allclose(frequency_response(L, w, delay=0.3), want * np.exp(-0.3 * s),
                               rtol=1e-12)
    # the phase is unwrapped continuously: Bode's phase agrees with the angle mod 360°
    b = bode_data(L, w)
    d = np.remainder(b.phase_deg - np.degrees(np.angle(want)) + 180.0, 360.0) - 180.0
    np.testing.assert_allclose(d, 0.0, atol=1e-9)


def _pade_closed_loop(L: DelaySum, order: int = 10) -> np.ndarray:
    total = None
    for R, tau in L.terms:
        sys = control.ss(R)
        if tau > 0:
            sys = control.series(control.ss(control.tf(*control.pade(tau, order))), sys)
        total = sys if total is None else control.parallel(total, sys)
    return np.atleast_1d(control.feedback(total, 1).poles())


@pytest.mark.parametrize("tau_m", [0.5, 1.0, 1.3, 1.7, 2.0, 2.2, 2.5, 3.0, 4.0])
def test_a_wrong_model_delay_against_the_pade_closed_loop(tau_m):
    L = _sp(tau_m)
    m = loop_margins(L)
    poles = _pade_closed_loop(L)
    rhp = poles[poles.real > 1e-9]
    assert m.unstable_poles == rhp.size
    assert m.stable is (rhp.size == 0)
    if rhp.size:
        top = rhp[np.argmax(rhp.real)]
        assert m.max_real_pole == pytest.approx(top.real, abs=1e-5)
        assert m.max_real_pole_freq == pytest.approx(abs(top.imag), abs=1e-5)
        assert m.margins_text() == f"unstable (Z = {rhp.size})"
    else:
        # the real loop's margins are not the ideal loop's (GM ∞, PM 90°)
        assert np.isfinite(m.gm_db)
        assert m.pm_deg < 90.0 + 5.0


def test_a_wrong_model_gain_with_the_exact_delay():
    # τ_m = τ but P = 1.2·P_m: L = K·P_m·(1 + 0.2·e^(−sτ)); |0.2| < 1 keeps it stable at any τ
    L = _sp(TAU, plant=1.2 * P)
    assert len(L.terms) == 3
    m = loop_margins(L)
    assert m.stable is True
    # (the parallel realisation repeats K's integrator in each branch: hidden modes at 0)
    assert _pade_closed_loop(L).real.max() < 1e-9
    # and 1 + L has no root for the gain crossover of K·P_m·(1 + 0.2 e^(−jωτ)) = 1
    w = m.wgc
    val = (2.0 / (1j * w)) * (1.0 + 0.2 * np.exp(-1j * w * TAU))
    assert abs(val) == pytest.approx(1.0, rel=1e-9)


def test_an_integrator_cancelled_between_terms_is_no_pole():
    # (1/s)·(1 − e^(−s)) is finite at s = 0 (→ 1): no indentation there; 1 + L = (s + 1 −
    # e^(−s))/s has its roots in the left half-plane only (s = 0 cancels)
    L = DelaySum([(control.tf([1.0], [1.0, 0.0]), 0.0), (control.tf([-1.0], [1.0, 0.0]), 1.0)])
    assert abs(frequency_response(L, 1e-6) - 1.0) < 1e-5
    m = loop_margins(L)
    nd = nyquist_data(L)
    assert nd.open_loop_unstable == 0
    assert m.stable is True
    assert m.unstable_poles == 0
    # and with a gain of 3, s + 3 − 3e^(−s) = 0: the count agrees with the Padé loop's
    m3 = loop_margins(DelaySum([(control.tf([3.0], [1.0, 0.0]), 0.0),
                                (control.tf([-3.0], [1.0, 0.0]), 1.0)]))
    pade = _pade_closed_loop(DelaySum([(control.tf([3.0], [1.0, 0.0]), 0.0),
                                       (control.tf([-3.0], [1.0, 0.0]), 1.0)]))
    assert m3.unstable_poles == int(np.sum(pade.real > 1e-9))


def test_bad_terms_are_refused():
    with pytest.raises(ValueError, match="cancel"):
        DelaySum([(P, 1.0), (-P, 1.0)])
    with pytest.raises(ValueError, match="continuous"):
        DelaySum([(control.tf([1.0], [1.0, 0.5], 0.1), 0.0), (P, 1.0)])
    with pytest.raises(ValueError, match="delay"):
        DelaySum([(P, -1.0), (P, 0.0)])
    with pytest.raises(TypeError, match="expected"):
        DelaySum([P])
