"""A diverged run's growth rate is a property of the loop, not of the bound (issue 10 §2, item 3),
and the run's peak is max |y| with max y / min y by name (item 4).

* synthetic envelopes: C·e^(σt)·cos(ωt) (+ offset, + a decaying transient) and e^(σt) − 1
  give σ back;
* simulated loops with a known unstable closed-loop pole a: a real pole (1/(s − 1) under a gain
  0.5: a = 0.5) and a pair (1/(s − 0.1)² under a gain 1: 0.1 ± j): the fitted exponent is a, and
  it does not move with the divergence bound while "diverged at" does.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from delaycomp.analysis.metrics import growth_rate, peak_metrics
from delaycomp.runner import simulate
from delaycomp.scenario import parse_scenario


@pytest.mark.parametrize(("sigma", "omega"), [(0.05, 0.3), (0.1, 2.0), (0.5, 3.0)])
def test_growing_oscillations_give_their_exponent(sigma, omega):
    t = np.arange(0.0, 12.0 / sigma, 0.01)
    # a decaying transient first, an offset the reference removes
    y = 1.0 + np.exp(sigma * t) * np.cos(omega * t + 0.3) + 5.0 * np.exp(-2.0 * t)
    fit = growth_rate(t, y, 1.0)
    assert fit.method == "peaks"
    assert fit.rate == pytest.approx(sigma, rel=1e-3)
    assert 3 <= fit.n_points <= 4
    assert fit.t_to <= t[-1]


def test_a_real_pole_gives_its_exponent_from_the_monotone_rise():
    t = np.arange(0.0, 30.0, 0.01)
    fit = growth_rate(t, np.exp(0.5 * t) - 1.0)
    assert fit.method == "tail"
    assert fit.rate == pytest.approx(0.5, rel=1e-3)


def test_too_little_growth_is_no_fit():
    t = np.arange(0.0, 10.0, 0.01)
    fit = growth_rate(t, np.cos(t) * (1 + 0.001 * t) + 0.2 * np.cos(3.1 * t))
    assert np.isnan(fit.rate)
    assert fit.method == "none"
    assert np.isnan(growth_rate(t[:3], t[:3]).rate)


def test_peak_is_the_magnitude_and_the_extremes_are_named():
    assert peak_metrics([0.0, 0.5, -2.0, 1.0]) == {"peak": 2.0, "max_y": 1.0, "min_y": -2.0}
    got = peak_metrics([1.0, -3.0, np.nan, 10.0])  # the finite prefix only
    assert got == {"peak": 3.0, "max_y": 1.0, "min_y": -3.0}
    assert all(np.isnan(v) for v in peak_metrics([]).values())


_LOOP = """
name: growth
time: {{dt: 0.01, t_end: 200}}
plant: {plant}
controller: {{type: tf, num: [{k}], den: [1.0]}}
reference: {{type: step}}
delay: {{type: constant, tau: 0.0}}
divergence: {{bound: {bound}}}
"""

REAL = ("{type: tf, num: [1.0], den: [1.0, -1.0]}", 0.5, 0.5)        # s − 1 + 0.5: a = 0.5
PAIR = ("{type: tf, num: [1.0], den: [1.0, -0.2, 0.01]}", 1.0, 0.1)  # s² − 0.2s + 1.01


@pytest.mark.parametrize(("plant", "k", "a"), [REAL, PAIR], ids=["real_pole", "pair"])
def test_the_fitted_exponent_is_the_unstable_pole_whatever_the_bound(plant, k, a):
    rates, times = [], []
    for bound in (1e2, 1e4, 1e8):
        c = simulate(parse_scenario(_LOOP.format(plant=plant, k=k, bound=bound))).cases["main"]
        assert c.status == "diverged"
        # the loop analysis knows the pole exactly: Z and the rightmost pole
        assert c.margins.stable is False
        assert c.margins.max_real_pole == pytest.approx(a, abs=1e-9)
        assert c.divergence_text().startswith(f"diverged at {c.diverged_at:.4g} s (|")
        assert c.divergence_text().endswith(f"> {bound:.4g})")
        rates.append(c.metrics["growth_rate"])
        times.append(c.diverged_at)
    # the simulated loop is the sampled one (ZOH plant, dt = 10 ms): it grows at ln|z|/dt of
    # its discrete closed-loop poles, a few % from the continuous a
    num, den = (np.array(v) for v in (([1.0], [1.0, -1.0]) if a == 0.5 else
                                      ([1.0], [1.0, -0.2, 0.01])))
    cl = control.feedback(k * control.c2d(control.tf(num, den), 0.01, "zoh"), 1)
    a_sampled = float(np.max(np.log(np.abs(cl.poles())))) / 0.01
    assert a_sampled == pytest.approx(a, rel=0.03)
    # "diverged at" moves with the bound (ln(bound ratio)/a later, to within the half-period
    # of an oscillation: the signal crosses near a peak of its envelope), the rate does not
    assert times[0] < times[1] < times[2]
    w = c.margins.max_real_pole_freq
    half_period = np.pi / w if w > 0 else 0.0
    assert times[2] - times[1] == pytest.approx(np.log(1e4) / a_sampled,
                                                abs=half_period + 0.01 * np.log(1e4) / a)
    np.testing.assert_allclose(rates, a_sampled, rtol=1e-3)
    assert np.ptp(rates) <= 1e-3 * a


def test_the_run_records_peak_max_and_min_of_y():
    c = simulate(parse_scenario(_LOOP.format(plant=PAIR[0], k=1.0, bound=1e3))).cases["main"]
    y = c.signals["y"]
    m = c.metrics
    assert m["peak"] == np.max(np.abs(y))
    assert m["max_y"] == np.max(y)
    assert m["min_y"] == np.min(y)
    assert m["min_y"] < 0.0 < m["max_y"]
    assert m["peak"] == max(m["max_y"], -m["min_y"])
