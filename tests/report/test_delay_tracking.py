"""The delay-tracking readings of the report against closed forms on synthetic traces."""

from __future__ import annotations

import numpy as np

from delaycomp.report.ch6 import held_staircase_fraction
from delaycomp.report.delay_tracking import mc_errors, step_fractions


def test_step_fractions_judge_each_stretch_after_the_window():
    t = np.arange(0.0, 300.0, 1.0)
    tau = np.where(t < 100.0, 10.0, 20.0)
    tau_hat = tau.copy()
    tau_hat[100:180] = 10.0  # wrong for 80 s after the step, right after
    parts = step_fractions(t, tau, tau_hat, window=60.0)
    assert [(a, b) for a, b, _ in parts] == [(0.0, 10.0), (100.0, 20.0)]
    assert parts[0][2] == 1.0
    # judged from 160 s on (140 samples), wrong until 180 s (20 samples)
    assert parts[1][2] == 120 / 140


def test_a_held_staircase_of_a_constant_delay_is_always_right():
    t = np.arange(0.0, 200.0, 0.5)
    r = (np.floor(t / 20.0) % 2).astype(float)
    assert held_staircase_fraction(t, r, np.full(t.size, 5.0), track_from=60.0) == 1.0


def test_mc_errors_are_the_rms_and_the_share_within_ten_percent():
    t = np.arange(0.0, 200.0, 1.0)
    tau = np.array([10.0, 20.0])
    th = np.vstack([np.full(t.size, 10.5), np.full(t.size, 25.0)])
    rms, share = mc_errors(t, th, tau, t_from=100.0)
    np.testing.assert_allclose(rms, [0.5, 5.0])
    np.testing.assert_array_equal(share, [1.0, 0.0])
