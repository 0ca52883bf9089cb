"""Wall-clock pacing: ticks on an absolute schedule, never early; jitter statistics."""

from __future__ import annotations

import time

import numpy as np
import pytest

from delaycomp.realtime import Ticker, jitter_stats


def test_jitter_statistics_of_a_known_sample():
    j = np.arange(100) * 1e-6  # 0 … 99 µs, shuffled: the order must not matter
    rng = np.random.default_rng(1)
    s = jitter_stats(rng.permutation(j), late_after=89.5e-6)
    assert s.n == 100
    assert s.median == pytest.approx(49.5e-6, abs=1e-15)   # mean of the 50th and 51st
    # linear interpolation between order statistics: position 0.99·(n − 1) = 98.01
    assert s.p99 == pytest.approx(98.01e-6, abs=1e-15)
    assert s.max == pytest.approx(99e-6, abs=1e-15)
    assert s.late == 10                                    # 90 … 99 µs
    assert s.to_dict()["late_ticks"] == 10


def test_jitter_statistics_of_nothing():
    s = jitter_stats([], late_after=0.0)
    assert s.n == 0
    assert s.late == 0
    assert np.isnan(s.median)


def test_ticks_are_never_early_and_keep_an_absolute_schedule():
    period = 0.004
    t = Ticker(period)
    for k in range(25):
        t.wait(k)
        if k == 10:
            time.sleep(2.5 * period)  # a stall: ticks 11 and 12 run late, at once
    sched = np.asarray(t.scheduled)
    assert np.array_equal(sched, t.t0 + np.arange(25) * period)  # no drift after the stall
    jitter = t.jitter()
    assert np.all(jitter >= 0)
    assert jitter[11] > period  # run late, not skipped
    # after the stall the schedule resumes: tick 20 is due 10 periods after tick 10
    assert sched[20] - sched[10] == pytest.approx(10 * period, abs=1e-12)


def test_a_period_must_be_positive():
    with pytest.raises(ValueError, match="period must be > 0 s, found 0"):
        Ticker(0.0)
