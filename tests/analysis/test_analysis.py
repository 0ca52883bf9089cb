"""Tests of delaycomp.analysis against closed forms and independent computations.

Frequency-domain checks use loops with closed-form margins (K/(s(s+1)(s+2)), k/s,
K·e^{-sτ}/(s+1), a discrete integrator), python-control (``stability_margins``,
``nyquist_response(...).count``) and the closed-loop poles (Z - P); time-domain metrics use
the first- and second-order step responses.
"""

from __future__ import annotations

import math
import subprocess
import sys

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

from delaycomp.analysis import (
    batch_frequency_response,
    batch_margins,
    bode_data,
    default_grid,
    finite_prefix,
    frequency_response,
    iae,
    ise,
    itae,
    loop_margins,
    nyquist_data,
    overshoot,
    rms,
    settling_time,
    steady_state_error,
    step_metrics,
    undershoot,
)

s = ct.tf("s")


def db(x):
    return 20.0 * np.log10(x)


def cl_unstable(L) -> int:
    """Closed-loop poles of 1/(1 + L) in the unstable region (independent of the code)."""
    p = ct.feedback(L, 1).poles()
    return int(np.sum(np.abs(p) > 1.0)) if L.isdtime(strict=True) else int(np.sum(p.real > 0))


def ol_unstable(L) -> int:
    p = L.poles()
    return int(np.sum(np.abs(p) > 1.0 + 1e-9)) if L.isdtime(strict=True) \
        else int(np.sum(p.real > 1e-9))


def random_loop(rng, *, integrator=True):
    """K (s + z)/((s or s + p₂)(s + p)(s² + 2ζω s + ω²)), moderate damping, both crossovers."""
    z = rng.uniform(0.2, 5.0)
    p = rng.uniform(0.1, 10.0)
    wn = rng.uniform(0.5, 10.0)
    zeta = rng.uniform(0.25, 0.9)
    k = rng.uniform(0.05, 3.0) * wn**2 * p / z
    L = k * (s + z) / ((s + p) * (s**2 + 2 * zeta * wn * s + wn**2))
    if integrator:
        return L / s
    p2 = rng.uniform(0.2, 10.0)
    return L * rng.uniform(2.0, 20.0) * p2 / (s + p2)


# --------------------------------------------------------------------------------------------
# frequency.py
# --------------------------------------------------------------------------------------------
class TestFrequencyResponse:
    def test_continuous_matches_formula_and_delay(self):
        L = 2 / (s * (s + 1))
        w = np.geomspace(0.01, 100, 50)
        jw = 1j * w
        np.testing.assert_allclose(frequency_response(L, w), 2 / (jw * (jw + 1)), rtol=1e-13)
        np.testing.assert_allclose(frequency_response(L, w, delay=0.3),
                                   2 / (jw * (jw + 1)) * np.exp(-0.3 * jw), rtol=1e-13)

    def test_state_space_equals_transfer_function(self):
        L = (s + 3) / (s**3 + 2 * s**2 + 4 * s + 1)
        w = np.geomspace(0.01, 100, 40)
        np.testing.assert_allclose(frequency_response(ct.ss(L), w), frequency_response(L, w),
                                   rtol=1e-10)

    def test_discrete_on_unit_circle_and_integer_delay(self):
        dt = 0.1
        L = ct.tf([0.3, 0.1], [1, -1.5, 0.7], dt)
        w = np.linspace(0.1, np.pi / dt, 30)
        z = np.exp(1j * w * dt)
        ref = (0.3 * z + 0.1) / (z**2 - 1.5 * z + 0.7)
        np.testing.assert_allclose(frequency_response(L, w), ref, rtol=1e-13)
        np.testing.assert_allclose(frequency_response(L, w, delay=3 * dt), ref * z**-3,
                                   rtol=1e-12)
        with pytest.raises(ValueError, match="whole number of samples"):
            frequency_response(L, w, delay=0.25)

    def test_pole_on_grid_gives_inf_without_warning(self):
        out = frequency_response(1 / s, [0.0, 1.0])
        assert not np.isfinite(out[0])
        assert out[1] == pytest.approx(-1j)

    def test_rejects_bad_input(self):
        with pytest.raises(ValueError, match="SISO"):
            frequency_response(ct.rss(2, 2, 2), [1.0])
        with pytest.raises(ValueError, match="improper"):
            frequency_response(s**2 / (s + 1), [1.0])
        with pytest.raises(TypeError):
            frequency_response(1 / s, [1.0], dealy=1.0)
        with pytest.raises(ValueError, match="delay"):
            frequency_response(1 / s, [1.0], delay=-1.0)


class TestDefaultGrid:
    def test_covers_poles_and_zeros_by_two_decades(self):
        w = default_grid((s + 0.5) / ((s + 2) * (s + 40)), n=500)
        assert w.size == 500
        assert np.all(np.diff(w) > 0)
        assert w[0] == pytest.approx(0.005)
        assert w[-1] == pytest.approx(4000)

    def test_contains_asymptotic_gain_crossover(self):
        for k in (1e-6, 1e6):
            w = default_grid(k / s)
            assert w[0] <= k / 100 * 1.0001
            assert w[-1] >= k * 100 / 1.0001

    def test_discrete_ends_at_nyquist_frequency(self):
        w = default_grid(ct.tf([1], [1, -0.5], 0.01))
        assert w[-1] == np.pi / 0.01
        assert w[0] < 1.0


class TestBode:
    def test_type1_phase_starts_at_minus_90(self):
        b = bode_data(1 / (s * (s + 1) * (s + 2)))
        w = b.omega
        expected = -90 - np.degrees(np.arctan(w) + np.arctan(w / 2))
        np.testing.assert_allclose(b.phase_deg, expected, atol=1e-9)
        np.testing.assert_allclose(b.mag_db, db(1 / (w * np.hypot(1, w) * np.hypot(2, w))),
                                   rtol=1e-12)

    def test_negative_gain_and_nmp_zero(self):
        assert bode_data(-2 / (s + 1)).phase_deg[0] == pytest.approx(-180, abs=1)
        b = bode_data((1 - s) / (1 + s))
        np.testing.assert_allclose(b.phase_deg, np.degrees(-2 * np.arctan(b.omega)), atol=1e-9)

    def test_coarse_grid_through_light_resonance_unwraps(self):
        # 10 points only; the phase falls by 180° inside one interval around ω = 1
        L = 1 / (s**2 + 0.02 * s + 1)
        w = np.geomspace(0.1, 10, 10)
        expected = -np.degrees(np.arctan2(0.02 * w, 1 - w**2))
        np.testing.assert_allclose(bode_data(L, w).phase_deg, expected, atol=1e-9)

    def test_delay_phase_is_exact(self):
        w = np.geomspace(0.1, 100, 300)   # e^{-jωτ} wraps ~ 40 times here
        b = bode_data(1 / (s + 1), w, delay=2.5)
        np.testing.assert_allclose(b.phase_deg, -np.degrees(np.arctan(w) + 2.5 * w), atol=1e-9)


_NYQUIST_CASES = {
    "type1_stable": 1 / (s * (s + 1) * (s + 2)),
    "type1_unstable": 10 / (s * (s + 1) * (s + 2)),
    "type2": 4 * (s + 1) / (s**2 * (s + 10)),
    "ol_unstable_cl_stable": 2 / (s - 1),
    "ol_unstable_cl_unstable": 0.5 / (s - 1),
    "negative_gain": -2 / (s + 1),
    "nmp_uav_plant": ct.tf([-34.16, -144.4, 7047, 557.2],
                           [1, 13.18, 95.93, 14.61, 31.94, 0]),
    "biproper": (2 * s + 1) / (s + 3),
    "dt_integrator": ct.tf([0.5], [1, -1], 0.1),
    "dt_integrator_unstable": ct.tf([2.5], [1, -1], 0.1),
    "dt_ol_unstable": ct.tf([1.5], [1, -1.2], 0.1),
    "dt_second_order": ct.tf([1], [1, 0.3, -0.1], 0.1),
}


class TestNyquist:
    @pytest.mark.parametrize("name", sorted(_NYQUIST_CASES))
    def test_count_matches_python_control_and_poles(self, name):
        L = _NYQUIST_CASES[name]
        nd = nyquist_data(L)
        assert nd.encirclements == ct.nyquist_response(L).count
        assert nd.open_loop_unstable == ol_unstable(L)
        assert nd.closed_loop_unstable == cl_unstable(L)
        assert nd.stable == (cl_unstable(L) == 0)

    @pytest.mark.parametrize("L", [1 / ((s**2 + 1) * (s + 2)),        # undamped ±j poles
                                   ct.tf([0.3], [1, 1], 0.1),          # pole at z = -1
                                   ct.ss(10 / (s * (s + 1) * (s + 2)))])
    def test_boundary_poles_against_closed_loop_poles(self, L):
        # python-control cannot do these two (wrong count / IndexError), so use Z - P
        nd = nyquist_data(L)
        assert nd.closed_loop_unstable == cl_unstable(L)

    def test_ill_conditioned_loops_against_closed_loop_poles(self):
        # regressions: evaluating these through polyval / python-control's state-space
        # response was too noisy near clustered or near-boundary poles for the winding count
        clustered = ct.tf(  # discrete, 7 poles within 0.1 of z = 1 (one at 1 - 3e-7)
            [0.009219184492637034, -0.034664158885284735, 0.0397225442513367,
             0.003947690751651578, -0.04176016569379115, 0.030794980319022613,
             -0.0072599663244971024],
            [1.0, -6.745058696216531, 19.518766732903615, -31.412820741518765,
             30.36513495049588, -17.630252934628842, 5.692902592011202, -0.7886719030465569],
            0.05)
        uav = _NYQUIST_CASES["nmp_uav_plant"]
        ws = ct.tf([1, 1.84, 0.846], [0.001, 1.002, 1.84, 1.84e-6])  # thesis W_S, (5-5)
        for L in (clustered, ct.ss(clustered), 1e-2 * uav * ws, ct.ss(1e-2 * uav * ws)):
            assert nyquist_data(L).closed_loop_unstable == cl_unstable(L)
            assert loop_margins(L).stable == (cl_unstable(L) == 0)

    def test_random_loops_against_closed_loop_poles(self):
        rng = np.random.default_rng(2024)
        for i in range(40):
            n = int(rng.integers(1, 4))
            re = rng.uniform(-3, 1, n)            # some open-loop unstable poles
            im = rng.uniform(0, 4, n) * (rng.random(n) < 0.5)
            poles = np.concatenate([re + 1j * im, (re - 1j * im)[im > 0]])
            zeros = rng.uniform(-4, 4, int(rng.integers(0, poles.size)))
            L = ct.tf(np.poly(zeros).real * rng.uniform(0.2, 20), np.poly(poles).real)
            if i % 4 == 1:
                L = L / s
            if i % 3 == 2:
                L = ct.c2d(L, 0.05)
            if i % 5 == 3:
                L = ct.ss(L)
            assert nyquist_data(L).closed_loop_unstable == cl_unstable(L), L

    def test_curve_is_the_frequency_response(self):
        L = 3 / (s * (s + 2))
        nd = nyquist_data(L, np.geomspace(0.1, 10, 20), delay=0.1)
        np.testing.assert_allclose(nd.response, frequency_response(L, nd.omega, delay=0.1))

    def test_delay_against_critical_gain(self):
        # K e^{-sτ}/(s + 1): critical at ωτ + atan ω = π, K_c = sqrt(1 + ω²)
        tau = 1.0
        wc = brentq(lambda w: w * tau + np.arctan(w) - np.pi, 0.1, 10)
        kc = math.hypot(1.0, wc)
        assert nyquist_data(0.99 * kc / (s + 1), delay=tau).closed_loop_unstable == 0
        assert nyquist_data(1.01 * kc / (s + 1), delay=tau).closed_loop_unstable == 2

    def test_long_delay_against_critical_gain(self):
        # K e^{-10s}/(s + 1)²: critical at 10ω + 2 atan ω = π, K_c = 1 + ω². The delay spins
        # L for ever, the count only needs dense samples where |L| is not small.
        tau = 10.0
        wc = brentq(lambda w: w * tau + 2 * np.arctan(w) - np.pi, 1e-3, 1.0)
        kc = 1.0 + wc**2
        assert nyquist_data(0.99 * kc / (s + 1) ** 2, delay=tau).closed_loop_unstable == 0
        assert nyquist_data(1.01 * kc / (s + 1) ** 2, delay=tau).closed_loop_unstable == 2
        assert loop_margins(0.99 * kc / (s + 1) ** 2, delay=tau).stable
        assert not loop_margins(1.01 * kc / (s + 1) ** 2, delay=tau).stable

    @pytest.mark.parametrize(("k", "zeta", "unstable"), [(1e-3, 1e-5, 2), (1e-5, 1e-4, 0)])
    def test_quiet_resonance_with_delay(self, k, zeta, unstable):
        # k·ω0²/(s² + 2ζω0 s + ω0²)·e^{-sτ}, τ = (π/2)/ω0: |L| is small except on a resonance
        # narrower than the grid. The closed-loop pair near jω0 moves by δs ≈ ω0(k/2 − ζ)
        # (first order in k, ζ), so it is unstable iff k/2 > ζ. Regression: the count must
        # follow the delay-free phase across the resonance even where |L| is small.
        for w0 in (1.0, 1.0013, 1.0031):
            L = ct.tf([k * w0**2], [1, 2 * zeta * w0, w0**2])
            tau = (math.pi / 2) / w0
            assert nyquist_data(L, delay=tau).closed_loop_unstable == unstable, w0
            assert loop_margins(L, delay=tau).stable == (unstable == 0), w0

    def test_loud_at_high_frequency_with_delay(self):
        # |L(∞)| = 0.8 < 1: 1 + L e^{-sτ} never reaches 0 (stable for every τ), but L keeps
        # a modulus above 1/2 for ever, where each turn of the delay must be followed
        L = 0.8 * (s + 0.1) / (s + 1)
        for tau in (0.3, 10.0):
            assert nyquist_data(L, delay=tau).closed_loop_unstable == 0
        # and one a delay does destabilise: 0.9(s+3)/(s+1) crosses |L| = 1 at
        # ω² = (9·0.81 - 1)/(1 - 0.81), phase there atan(ω/3) - atan(ω) - ωτ
        wg = math.sqrt((9 * 0.81 - 1) / (1 - 0.81))
        tau_c = (math.pi + math.atan(wg / 3) - math.atan(wg)) / wg
        L2 = 0.9 * (s + 3) / (s + 1)
        assert loop_margins(L2, delay=0.95 * tau_c).stable
        assert not loop_margins(L2, delay=1.05 * tau_c).stable

    def test_delay_against_pade_approximation(self):
        L = 8 / (s * (s + 2) * (s + 4))
        for tau in (0.05, 0.3, 1.0):
            num, den = ct.pade(tau, 12)
            ref = ct.nyquist_response(L * ct.tf(num, den)).count
            assert nyquist_data(L, delay=tau).encirclements == ref

    def test_neutral_loop_with_delay_is_refused(self):
        with pytest.raises(ValueError, match="neutral"):
            nyquist_data((2 * s + 1) / (s + 1), delay=0.1)


# --------------------------------------------------------------------------------------------
# margins.py
# --------------------------------------------------------------------------------------------
class TestLoopMargins:
    @pytest.mark.parametrize("k", [1.0, 3.0, 10.0])
    def test_third_order_type1(self, k):
        # Im L = 0 at ω² = 2; there L = -k/6, so GM = 6/k
        m = loop_margins(k / (s * (s + 1) * (s + 2)))
        assert m.wpc == pytest.approx(math.sqrt(2), rel=1e-12)
        assert m.gm_db == pytest.approx(db(6 / k), abs=1e-10)
        assert m.gm_ratio == pytest.approx(6 / k, rel=1e-10)
        wgc = brentq(lambda w: k - w * math.hypot(1, w) * math.hypot(2, w), 1e-3, 10)
        assert m.wgc == pytest.approx(wgc, rel=1e-12)
        pm = 90 - math.degrees(math.atan(wgc) + math.atan(wgc / 2))
        assert m.pm_deg == pytest.approx(pm, abs=1e-9)
        assert m.stable == (k < 6)
        assert len(m.phase_crossings) == 1
        assert len(m.gain_crossings) == 1

    def test_integrator(self):
        m = loop_margins(3 / s)
        assert m.gm_db == math.inf
        assert math.isnan(m.wpc)
        assert m.phase_crossings == ()
        assert m.pm_deg == pytest.approx(90.0, abs=1e-12)
        assert m.wgc == pytest.approx(3.0, rel=1e-13)
        assert m.dm_s == pytest.approx(math.pi / 2 / 3, rel=1e-12)
        assert m.stable

    def test_phase_touching_minus_180_is_not_a_crossing(self):
        m = loop_margins(1 / s**2)
        assert m.phase_crossings == ()
        assert m.gm_db == math.inf
        assert m.pm_deg == pytest.approx(0.0, abs=1e-9)
        assert not m.stable

    def test_no_gain_crossover(self):
        m = loop_margins(0.5 / (s + 1))
        assert m.pm_deg == math.inf
        assert math.isnan(m.wgc)
        assert m.dm_s == math.inf

    def test_first_order_with_delay(self):
        k, tau = 2.0, 0.5
        m = loop_margins(k / (s + 1), delay=tau)
        wgc = math.sqrt(k**2 - 1)
        pm = 180 - math.degrees(math.atan(wgc) + wgc * tau)
        assert m.wgc == pytest.approx(wgc, rel=1e-12)
        assert m.pm_deg == pytest.approx(pm, abs=1e-9)
        assert m.dm_s == pytest.approx(math.radians(pm) / wgc, rel=1e-10)
        # every phase crossover: atan ω + ωτ = (2n + 1)π, GM = 20 log10(sqrt(1 + ω²)/k)
        assert len(m.phase_crossings) > 5
        for n, (w, gm) in enumerate(m.phase_crossings):
            assert math.atan(w) + w * tau == pytest.approx((2 * n + 1) * math.pi, abs=1e-10)
            assert gm == pytest.approx(db(math.hypot(1, w) / k), abs=1e-10)
        assert m.gm_db == m.phase_crossings[0][1]
        assert m.stable
        capped = loop_margins(k / (s + 1), delay=tau, max_crossings=3)
        assert capped.truncated
        assert len(capped.phase_crossings) == 3

    def test_gain_and_phase_crossings_are_capped_separately(self):
        # a discrete loop with several gain crossings: capping them must not drop the phase
        # crossing at the Nyquist frequency (which sets GM here)
        L = ct.tf([-0.98943522, -0.58032058], [1, 0.16960353, -0.43022732, -0.46910873], 0.1)
        full = loop_margins(L)
        assert len(full.gain_crossings) > 2
        capped = loop_margins(L, max_crossings=2)
        assert capped.truncated
        assert capped.phase_crossings == full.phase_crossings
        assert capped.gm_db == full.gm_db

    def test_delay_margin_is_the_delay_that_destabilises(self):
        L = 4 * (s + 1) / (s * (s + 2) * (s + 5))
        m = loop_margins(L, delay=0.05)
        assert m.stable
        assert loop_margins(L, delay=0.05 + 0.99 * m.dm_s).stable
        assert not loop_margins(L, delay=0.05 + 1.01 * m.dm_s).stable

    def test_negative_static_gain_crossing_at_zero_frequency(self):
        m = loop_margins(-2 / (s + 1))
        assert m.phase_crossings[0] == (0.0, pytest.approx(db(0.5)))
        gm, *_ = ct.stability_margins(-2 / (s + 1))
        assert m.gm_db == pytest.approx(db(gm))
        assert not m.stable

    def test_discrete_integrator(self):
        # L = 0.5/(z - 1): |e^{jθ} - 1| = 2 sin(θ/2) = 0.5 at crossover, arg L = -90° - θ/2;
        # at z = -1 (Nyquist frequency) L = -1/4, so GM = 4
        dt = 0.1
        L = ct.tf([0.5], [1, -1], dt)
        theta = 2 * math.asin(0.25)
        m = loop_margins(L)
        assert m.wgc == pytest.approx(theta / dt, rel=1e-12)
        assert m.pm_deg == pytest.approx(90 - math.degrees(theta / 2), abs=1e-9)
        assert m.wpc == pytest.approx(math.pi / dt)
        assert m.gm_db == pytest.approx(db(4))
        assert m.stable
        # two samples of delay = z^{-2}: PM falls by 2θ exactly; closed loop from its poles
        m2 = loop_margins(L, delay=2 * dt)
        assert m2.pm_deg == pytest.approx(m.pm_deg - math.degrees(2 * theta), abs=1e-9)
        assert m2.stable == (cl_unstable(L * ct.tf([1], [1, 0, 0], dt)) == 0)

    def test_state_space_equals_transfer_function(self):
        L = 10 * (s + 0.5) / (s * (s + 1) * (s**2 + 2 * s + 4))
        a, b = loop_margins(L), loop_margins(ct.ss(L))
        assert a.gm_db == pytest.approx(b.gm_db, abs=1e-8)
        assert a.pm_deg == pytest.approx(b.pm_deg, abs=1e-8)
        assert a.stable == b.stable

    @pytest.mark.parametrize("seed", range(6))
    def test_random_loops_match_python_control(self, seed):
        rng = np.random.default_rng(seed)
        L = random_loop(rng, integrator=seed % 2 == 0)
        m = loop_margins(L)
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(L)
        np.testing.assert_allclose([m.gm_db, m.pm_deg], [db(gm), pm], atol=1e-6)
        np.testing.assert_allclose([m.wpc, m.wgc], [wpc, wgc], rtol=1e-6)  # nan == nan
        gm_all, pm_all, _, wpc_all, _wgc_all, _ = ct.stability_margins(L, returnall=True)
        np.testing.assert_allclose([w for w, _ in m.phase_crossings], wpc_all, rtol=1e-6)
        np.testing.assert_allclose([g for _, g in m.phase_crossings], db(gm_all), atol=1e-6)
        np.testing.assert_allclose([p for _, p in m.gain_crossings], pm_all, atol=1e-6)
        assert m.stable == (cl_unstable(L) == 0)

    def test_random_discrete_loops_match_python_control(self):
        rng = np.random.default_rng(7)
        for _ in range(4):
            L = ct.c2d(random_loop(rng, integrator=False) * 0.3, 0.02, "zoh")
            m = loop_margins(L)
            # python-control's discrete 'poly' roots are only good to ~1e-7 in |L| here (it
            # warns about it), so compare loosely and check our own residuals tightly
            gm, pm, _, wpc, wgc, _ = ct.stability_margins(L, method="poly")
            np.testing.assert_allclose([m.gm_db, m.pm_deg], [db(gm), pm], atol=1e-4)
            np.testing.assert_allclose([m.wpc, m.wgc], [wpc, wgc], rtol=1e-6)
            at_gc = frequency_response(L, m.wgc)
            at_pc = frequency_response(L, m.wpc)
            assert abs(at_gc) == pytest.approx(1.0, abs=1e-12)
            assert abs(at_pc.imag) < 1e-12 * abs(at_pc)
            assert at_pc.real < 0
            assert m.stable == (cl_unstable(L) == 0)

    def test_rejects_bad_arguments(self):
        with pytest.raises(TypeError):
            loop_margins(1 / s, tau=1.0)
        with pytest.raises(ValueError, match="increasing"):
            loop_margins(1 / s, omega=[2.0, 1.0])
        with pytest.raises(ValueError, match="Nyquist"):
            loop_margins(ct.tf([1], [1, -0.5], 0.1), omega=[1.0, 100.0])


# --------------------------------------------------------------------------------------------
# batched paths
# --------------------------------------------------------------------------------------------
class TestBatch:
    def test_batch_frequency_response_matches_polyval(self):
        rng = np.random.default_rng(3)
        num = rng.normal(size=(5, 4))
        den = np.hstack([np.ones((5, 1)), rng.uniform(0.5, 3, (5, 6))])
        w = np.geomspace(1e-2, 1e2, 300)
        H = batch_frequency_response(num, den, w)
        for i in range(5):
            ref = np.polyval(num[i], 1j * w) / np.polyval(den[i], 1j * w)
            np.testing.assert_allclose(H[i], ref, rtol=1e-12)
        Hz = batch_frequency_response(num, den, w / 100, dt=0.1)
        z = np.exp(1j * w / 100 * 0.1)
        np.testing.assert_allclose(Hz[2], np.polyval(num[2], z) / np.polyval(den[2], z),
                                   rtol=1e-12)
        # a single row is shared by all plants
        Hs = batch_frequency_response(num[0], den, w)
        np.testing.assert_allclose(Hs[4], np.polyval(num[0], 1j * w) /
                                   np.polyval(den[4], 1j * w), rtol=1e-12)

    def test_batch_frequency_response_shape_errors(self):
        with pytest.raises(ValueError, match="rows"):
            batch_frequency_response(np.ones((3, 2)), np.ones((2, 3)), [1.0])

    def test_pole_on_grid_is_not_an_error(self):
        H = batch_frequency_response([1.0], [1.0, 0.0], [0.0, 1.0])
        assert not np.isfinite(H[0, 0])
        assert H[0, 1] == pytest.approx(-1j)

    def test_batch_margins_match_loop_margins(self):
        rng = np.random.default_rng(11)
        loops = [random_loop(rng, integrator=i % 3 != 0) for i in range(20)]
        w = np.geomspace(1e-3, 1e3, 2000)
        deg = max(L.den_array[0, 0].size for L in loops)
        num = np.array([np.pad(L.num_array[0, 0], (deg - L.num_array[0, 0].size, 0))
                        for L in loops])
        den = np.array([np.pad(L.den_array[0, 0], (deg - L.den_array[0, 0].size, 0))
                        for L in loops])
        bm = batch_margins(batch_frequency_response(num, den, w), w)
        for i, L in enumerate(loops):
            m = loop_margins(L)
            assert bm.gm_db[i] == pytest.approx(m.gm_db, abs=1e-3)
            assert bm.pm_deg[i] == pytest.approx(m.pm_deg, abs=1e-3)
            assert bm.wgc[i] == pytest.approx(m.wgc, rel=1e-4)
            assert bm.dm_s[i] == pytest.approx(m.dm_s, rel=1e-4)
            assert bm.n_gain_crossings[i] == len(m.gain_crossings)

    def test_batch_margins_with_delay(self):
        L = 2 / (s + 1)
        w = np.geomspace(1e-2, 1e2, 2000)
        H = batch_frequency_response([2.0], [1.0, 1.0], w) * np.exp(-0.5j * w)
        bm = batch_margins(H, w)
        m = loop_margins(L, delay=0.5, omega=w)
        assert bm.gm_db[0] == pytest.approx(m.gm_db, abs=1e-3)
        assert bm.pm_deg[0] == pytest.approx(m.pm_deg, abs=1e-3)
        assert bm.n_phase_crossings[0] == len(m.phase_crossings)

    def test_no_crossing_and_bad_shapes(self):
        w = np.geomspace(0.1, 10, 50)
        bm = batch_margins(np.full((2, 50), 0.5 + 0j), w)
        assert np.all(np.isinf(bm.gm_db))
        assert np.all(np.isinf(bm.pm_deg))
        assert np.all(np.isnan(bm.wgc))
        assert np.all(np.isinf(bm.dm_s))
        with pytest.raises(ValueError, match="columns"):
            batch_margins(np.ones((2, 49)), w)


# --------------------------------------------------------------------------------------------
# metrics.py
# --------------------------------------------------------------------------------------------
class TestMetrics:
    T = 2.0

    def first_order(self, n=40001, t_end=40.0):
        t = np.linspace(0.0, t_end, n)
        return t, 1.0 - np.exp(-t / self.T), np.ones_like(t)

    def test_first_order_step(self):
        t, y, r = self.first_order()
        T, tf = self.T, t[-1]
        assert settling_time(t, y, r) == pytest.approx(T * math.log(50), rel=1e-7)
        assert settling_time(t, y, r, band=0.05) == pytest.approx(T * math.log(20), rel=1e-7)
        assert iae(t, y, r) == pytest.approx(T * (1 - math.exp(-tf / T)), rel=1e-6)
        assert ise(t, y, r) == pytest.approx(T / 2 * (1 - math.exp(-2 * tf / T)), rel=1e-6)
        itae_exact = T**2 - T * (tf + T) * math.exp(-tf / T)
        assert itae(t, y, r) == pytest.approx(itae_exact, rel=1e-6)
        assert overshoot(t, y, r) == 0.0
        assert undershoot(t, y, r) == 0.0
        # last 10 %: t in [36, 40], mean of e^{-t/T}
        sse = T * (math.exp(-36 / T) - math.exp(-40 / T)) / 4
        assert steady_state_error(t, y, r) == pytest.approx(sse, rel=1e-5)

    def test_second_order_overshoot_and_settling(self):
        zeta, wn = 0.3, 2.0
        wd = wn * math.sqrt(1 - zeta**2)

        def step(t):
            return 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                                  * np.sin(wd * t))

        t = np.linspace(0, 30, 30001)
        y = step(t)
        os_exact = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
        assert overshoot(t, y, 1.0) == pytest.approx(os_exact, rel=1e-6)
        # independent settling time: last exit from the 2 % band, found on the exact response
        tt = np.linspace(0, 30, 300001)
        k = np.flatnonzero(np.abs(step(tt) - 1) > 0.02)[-1]
        ts = brentq(lambda x: abs(step(x) - 1) - 0.02, tt[k], tt[k + 1])
        assert settling_time(t, y, 1.0) == pytest.approx(ts, abs=1e-5)

    def test_negative_step_and_undershoot(self):
        # NMP-like response to a step of -2: starts the wrong way, overshoots by 10 %
        t = np.linspace(0, 10, 1001)
        y = -2 + 2 * np.exp(-t) * np.cos(2 * t)
        y[:50] = np.linspace(0, 0.4, 50)      # wrong-way start, 20 % of |A|
        assert undershoot(t, y, -2.0) == pytest.approx(20.0)
        assert overshoot(t, y, -2.0) == pytest.approx(
            100 * np.max(-(y - (-2))) / 2, rel=1e-12)

    def test_never_settles_is_inf(self):
        t = np.linspace(0, 10, 1001)
        y = 1 + 0.1 * np.sin(t)
        y[0] = 0.0    # a step from rest that ends up oscillating by ±10 %
        assert settling_time(t, y, 1.0) == math.inf
        assert settling_time(t, np.ones_like(t) * 0.5, np.ones_like(t) * 0.5) != \
            settling_time(t, np.ones_like(t) * 0.5, np.ones_like(t) * 0.5)  # nan: no step

    def test_rms_and_steady_state_offset(self):
        t = np.linspace(0, 2 * np.pi, 100001)
        assert rms(np.sin(t)) == pytest.approx(1 / math.sqrt(2), rel=1e-4)
        assert rms(np.ones(5) * 3, 1.0) == pytest.approx(2.0)
        assert steady_state_error(t, np.ones_like(t) * 0.9, 1.0) == pytest.approx(0.1)
        assert steady_state_error(t, np.ones_like(t) * 0.9, 1.0, tail=0.5) == \
            pytest.approx(0.1)

    def test_diverged_trace_uses_finite_prefix(self):
        t, y, r = self.first_order(n=4001)
        y = y.copy()
        y[3000:] = np.nan
        y[2999] = np.inf
        p = finite_prefix(t, y, r)
        assert p.n_valid == 2999
        assert p.truncated
        assert iae(t, y, r) == pytest.approx(iae(t[:2999], y[:2999], r[:2999]))
        out = step_metrics(t, y, r)
        assert out["truncated"] == 1.0
        assert out["t_valid_s"] == pytest.approx(t[2998])
        assert out["settling_time_s"] == math.inf
        assert all(isinstance(v, float) for v in out.values())
        assert np.isfinite(out["iae"])
        assert np.isfinite(out["rms_error"])

    def test_all_nan_trace_does_not_crash(self):
        t = np.linspace(0, 1, 11)
        out = step_metrics(t, np.full(11, np.nan), np.ones(11))
        assert out["truncated"] == 1.0
        assert math.isnan(out["iae"])
        assert math.isnan(out["overshoot_pct"])
        assert out["t_valid_s"] == 0.0

    def test_step_metrics_consistent_with_single_metrics(self):
        t, y, r = self.first_order()
        out = step_metrics(t, y, r, band=0.05)
        assert out["truncated"] == 0.0
        assert out["settling_time_s"] == settling_time(t, y, r, band=0.05)
        assert out["ise"] == ise(t, y, r)
        assert out["rms_error"] == rms(y, r)
        assert set(out) == {"iae", "ise", "itae", "overshoot_pct", "undershoot_pct",
                            "settling_time_s", "steady_state_error", "rms_error", "truncated",
                            "t_valid_s"}

    def test_rejects_bad_input(self):
        with pytest.raises(ValueError, match="equal length"):
            iae([0, 1, 2], [0, 1], 1.0)
        with pytest.raises(ValueError, match="band"):
            settling_time([0, 1], [0, 1], 1.0, band=0.0)
        with pytest.raises(ValueError, match="non-decreasing"):
            ise([0, 2, 1], [0, 1, 1], 1.0)
        with pytest.raises(TypeError):
            step_metrics([0, 1], [0, 1], 1.0, bandwidth=0.1)


def test_analysis_does_not_import_simulation_or_plotting():
    code = ("import sys, delaycomp.analysis; "
            "bad = [m for m in sys.modules if m.startswith(('delaycomp.sim', "
            "'delaycomp.figures', 'delaycomp.blocks'))]; print(bad); sys.exit(bool(bad))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr


def test_loop_poles_are_python_controls_without_the_numerator_warning():
    from delaycomp.analysis.open_loop import loop_poles

    regular = ct.tf([2.0, 1.0], [1.0, 3.0, 2.0, 0.5])
    np.testing.assert_array_equal(loop_poles(regular), regular.poles())
    # a leading numerator coefficient 1e-16 of the largest: scipy's normalize warns
    # BadCoefficients inside tf.poles() (an error under the suite's filterwarnings)
    bad = ct.tf([1e-16, 1.0, 1.0], [1e8, 1.0, 2.0])
    with pytest.warns(Warning, match="Badly conditioned"):
        bad.poles()
    got = np.sort_complex(loop_poles(bad))
    np.testing.assert_allclose(got, np.sort_complex(np.roots([1e8, 1.0, 2.0])), rtol=1e-12)
