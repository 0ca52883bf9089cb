"""The margins of an unstable loop are no margins: stability, Z and the rightmost closed-loop
pole against closed forms (issue 10 §2, item 1).

* k/(s(s+1)²): the closed loop s³ + 2s² + s + k is stable for k < 2 (Routh), with a right
  half-plane pair beyond;
* k/(s(s+1))·e^(−sτ): the critical delay τ* = (π/2 − atan ω_c)/ω_c at the gain crossover
  ω_c² = (√(1 + 4k²) − 1)/2; a pair crosses into the right half-plane there;
* 1/(s − 1) with a gain 2 and a delay: P = 1 open-loop unstable pole, stable below
  τ* = (π/3)/√3, Z = N + P = 2 above;
* a loop built to have the closed-loop poles 0.5 ± 2j and −3: Z = 2, rightmost pole 0.5 ± 2j.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from delaycomp.analysis import loop_margins, nyquist_data
from delaycomp.results import Margins


def _roots_rhp(poly) -> int:
    return int(np.sum(np.roots(poly).real > 0.0))


@pytest.mark.parametrize("k", [0.5, 1.0, 1.9, 2.1, 3.0, 10.0])
def test_k_over_s_s_plus_1_squared_is_stable_below_2(k):
    L = control.tf([k], [1.0, 2.0, 1.0, 0.0])
    m = loop_margins(L)
    char = [1.0, 2.0, 1.0, k]
    assert m.stable is (k < 2.0)
    assert m.unstable_poles == _roots_rhp(char) == (0 if k < 2.0 else 2)
    assert m.max_real_pole == pytest.approx(np.max(np.roots(char).real), abs=1e-9)
    if k < 2.0:
        assert m.unstable_text() is None
        assert m.margins_text().startswith("GM ")
        assert m.gm_db == pytest.approx(20 * math.log10(2.0 / k), abs=1e-9)  # at ω = 1
    else:
        assert m.unstable_text() == "unstable (Z = 2)"
        assert m.margins_text() == "unstable (Z = 2)"  # in place of GM/PM/DM
        assert m.gm_db < 0.0  # the crossing exists; it is just no margin


def test_a_loop_with_a_known_right_half_plane_pair():
    # D + N = (s² − s + 4.25)(s + 3) = s³ + 2s² + 1.25s + 12.75 with D = s(s + 1)²
    L = control.tf([0.25, 12.75], [1.0, 2.0, 1.0, 0.0])
    m = loop_margins(L)
    assert m.stable is False
    assert m.unstable_poles == 2
    assert m.max_real_pole == pytest.approx(0.5, abs=1e-9)
    assert m.max_real_pole_freq == pytest.approx(2.0, abs=1e-9)
    assert m.margins_text() == "unstable (Z = 2)"
    # the same count from the Nyquist criterion (Z = N + P with P = 0)
    assert nyquist_data(L).closed_loop_unstable == 2


def _critical_delay(k: float) -> tuple[float, float]:
    wc = math.sqrt((math.sqrt(1.0 + 4.0 * k * k) - 1.0) / 2.0)
    return (math.pi / 2.0 - math.atan(wc)) / wc, wc


@pytest.mark.parametrize("k", [0.5, 1.0, 4.0])
def test_a_delay_destabilises_k_over_s_s_plus_1_at_its_closed_form(k):
    L = control.tf([k], [1.0, 1.0, 0.0])
    tau_c, wc = _critical_delay(k)
    assert loop_margins(L).dm_s == pytest.approx(tau_c, rel=1e-9)
    below = loop_margins(L, delay=0.97 * tau_c)
    above = loop_margins(L, delay=1.03 * tau_c)
    assert below.stable is True
    assert below.unstable_poles == 0
    assert math.isnan(below.max_real_pole)  # not located for a stable delayed loop
    assert above.stable is False
    assert above.unstable_poles == 2
    assert above.margins_text() == "unstable (Z = 2)"
    # the pair that crossed: just right of the axis, near the crossover, and a root of the
    # characteristic equation s(s + 1) + k·e^(−sτ) = 0
    s = complex(above.max_real_pole, above.max_real_pole_freq)
    assert 0.0 < s.real < 0.1 * wc
    assert s.imag == pytest.approx(wc, rel=0.05)
    assert abs(s * (s + 1.0) + k * np.exp(-s * 1.03 * tau_c)) < 1e-9 * (1.0 + abs(s) ** 2)


def test_the_rightmost_root_of_a_delayed_loop_matches_a_high_order_pade_loop():
    # independent: the delay as a Padé approximant of order 10 (exact to ~1e-9 for |sτ| < 2)
    k, tau = 1.0, 3.0
    L = control.tf([k], [1.0, 1.0, 0.0])
    m = loop_margins(L, delay=tau)
    pade = control.feedback(L * control.tf(*control.pade(tau, 10)), 1).poles()
    rhp = pade[pade.real > 0]
    assert m.unstable_poles == rhp.size == 2
    top = rhp[np.argmax(rhp.real)]
    assert m.max_real_pole == pytest.approx(top.real, abs=1e-6)
    assert m.max_real_pole_freq == pytest.approx(abs(top.imag), abs=1e-6)


@pytest.mark.parametrize(("tau", "z"), [(0.3, 0), (0.58, 0), (0.63, 2), (1.0, 2)])
def test_an_open_loop_unstable_plant_with_a_delay_counts_z_equals_n_plus_p(tau, z):
    # 2/(s − 1)·e^(−sτ): s − 1 + 2e^(−sτ) = 0; stable iff τ < (π/3)/√3 = 0.6046 s
    L = control.tf([2.0], [1.0, -1.0])
    m = loop_margins(L, delay=tau)
    nd = nyquist_data(L, delay=tau)
    assert nd.open_loop_unstable == 1
    assert m.unstable_poles == nd.closed_loop_unstable == z
    assert m.stable is (z == 0)
    if z:
        s = complex(m.max_real_pole, m.max_real_pole_freq)
        assert abs(s - 1.0 + 2.0 * np.exp(-s * tau)) < 1e-9


def test_unstable_loops_round_trip_through_the_trace_form():
    m = loop_margins(control.tf([3.0], [1.0, 2.0, 1.0, 0.0]))
    d = m.to_dict()
    assert d["unstable_poles"] == 2
    back = Margins.from_dict(d)
    assert back.unstable_poles == 2
    assert back.max_real_pole == m.max_real_pole
    assert back.margins_text() == "unstable (Z = 2)"
    # not determined: stored as −1, read back as None
    lost = Margins.from_dict({**d, "unstable_poles": -1})
    assert lost.unstable_poles is None
    assert lost.margins_text() == "unstable"


def test_a_closed_loop_pole_on_the_boundary_is_marginal_not_unstable():
    # k/(s(s + 1)²) at k = 2: s³ + 2s² + s + 2 = (s² + 1)(s + 2), poles ±j
    m = loop_margins(control.tf([2.0], [1.0, 2.0, 1.0, 0.0]))
    assert m.stable is False
    assert m.unstable_poles == 0
    assert m.unstable_text().startswith("marginal (Z = 0")
