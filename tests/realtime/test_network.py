"""The injected network delay: a datagram sent at loop step k is released d(k·dt) later, in
the wall clock's seconds (scaled by period/dt)."""

from __future__ import annotations

import numpy as np
import pytest

from delaycomp.errors import ScenarioError
from delaycomp.realtime import DelayLine, NetworkDelay

DT = 0.05


def test_no_delay_releases_on_arrival():
    line = DelayLine(None)
    assert line.push("a", 1.0, 0.5) == 1.0
    assert line.pop_ready(1.0) == [(1.0, "a")]


@pytest.mark.parametrize("m", [1, 2, 5])
def test_a_delay_of_m_steps_releases_at_the_tick_m_later(m):
    period = 0.004                     # accelerated ×12.5
    eps = 1e-4                         # the datagram's trip and the controller's compute
    delay = NetworkDelay.fixed(m * DT)
    assert delay.whole_periods(DT) == m
    line = DelayLine(delay, time_scale=period / DT)
    n = 40
    for k in range(n):  # u(k) arrives eps after tick k
        line.push(k, k * period + eps, k * DT)
    for j in range(n + m):
        # what has been released by the plant's application deadline of step j (half a period)
        got = [item for _, item in line.pop_ready(j * period + 0.5 * period)]
        assert got == ([j - m] if 0 <= j - m < n else [])
    assert len(line) == 0


def test_a_varying_delay_follows_its_schedule_and_may_reorder():
    delay = NetworkDelay.from_spec("{type: piecewise_constant, times: [0, 1.0], values: [0.3, 0]}")
    assert delay.constant is None
    assert delay.max_delay == 0.3
    assert delay.whole_periods(DT) is None
    line = DelayLine(delay, time_scale=1.0)
    line.push("sent at 0.95 s", 0.95, 0.95)   # held 0.3 s: released at 1.25 s
    line.push("sent at 1.00 s", 1.00, 1.00)   # no delay from t = 1 s on: released at once
    assert line.next_release() == pytest.approx(1.0)
    assert [i for _, i in line.pop_ready(1.1)] == ["sent at 1.00 s"]
    assert [i for _, i in line.pop_ready(1.3)] == ["sent at 0.95 s"]


def test_a_sinusoidal_delay_matches_its_formula():
    delay = NetworkDelay.from_spec({"type": "sinusoidal", "mean": 0.1, "amplitude": 0.05,
                                    "period": 4.0})
    line = DelayLine(delay, time_scale=0.2)  # accelerated ×5
    for t in (0.0, 1.0, 2.7):
        d = 0.1 + 0.05 * np.sin(2 * np.pi * t / 4.0)
        assert line.release_time(10.0, t) == pytest.approx(10.0 + 0.2 * d, abs=1e-15)


def test_a_bad_profile_is_a_scenario_error_naming_the_option():
    with pytest.raises(ScenarioError, match=r"--network-delay-profile.*sinusiodal.*did you mean"):
        NetworkDelay.from_spec({"type": "sinusiodal", "mean": 0.1})
    with pytest.raises(ValueError, match="finite and >= 0 s, found -1"):
        NetworkDelay.fixed(-1.0)


def test_whole_periods_of_a_fractional_delay_is_none():
    assert NetworkDelay.fixed(0.07).whole_periods(DT) is None
    assert NetworkDelay.fixed(0.0).whole_periods(DT) == 0
