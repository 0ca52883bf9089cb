"""The delay bank (``DelayBankElement``, thesis Fig 3.4) in the kernel, against theory.

A first-order plant 1/(10s + 1) under a PI controller, its nominal model driven by the same u:
with the model exact, the delayed measurement is the model output shifted by the delay (a
whole-sample delay exactly; a fractional one by the delay line's linear interpolation, which an
LTI plant carries through to its output), so the bank must find it to round-off, on the grid and
between grid points. Then: the hold flag under no excitation, the confidence ordering, the
hysteresis against chattering under noise, and the compile-time checks.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from delaycomp.errors import TopologyError
from delaycomp.loop import DelayBankElement, DelayElement, Diagram, LTIElement, signal_sum
from delaycomp.sim import compile_diagram, simulate_diagram

PLANT = control.tf([1.0], [10.0, 1.0])
PI = control.tf([0.3, 0.03], [1.0, 0.0])


def fopdt_loop(tau: float, *, dt: float = 0.1, t_end: float = 300.0, period: float = 80.0,
               noise: float = 0.0, reference=None, **bank) -> Diagram:
    """e = r − y, u = PI e, y = P u(t − τ) (+ noise), y_n = P u; the bank from y_n to y."""
    n = round(t_end / dt)
    t = np.arange(n) * dt
    r = (np.floor(t / (period / 2)) % 2).astype(float) if reference is None else reference(t)
    rng = np.random.default_rng(1)
    exo = {"r": r, "v": noise * rng.standard_normal(n)}
    bank.setdefault("n_grid", round(40.0 / dt) + 1)
    return Diagram(dt=dt, n_steps=n, exogenous=exo, elements=[
        LTIElement("controller", PI, (signal_sum("r", ("y", -1.0)),), ("u",), method="tustin"),
        DelayElement("delay", signal_sum("u"), "u_delayed", tau),
        LTIElement("plant", PLANT, (signal_sum("u_delayed"),), ("y_plant",)),
        LTIElement("model", PLANT, (signal_sum("u"),), ("y_n",)),
        DelayBankElement("bank", signal_sum("y_n"), signal_sum("y_plant", "v"), "y_nd",
                         "tau_hat", "confidence", "held", **bank),
        LTIElement("sum", control.ss([], [], [], [[1.0, 1.0]]),
                   (signal_sum("y_plant"), signal_sum("v")), ("y",)),
    ], record={name: name for name in ("y", "y_n", "y_nd", "tau_hat", "confidence", "held")})


def run(tau: float, **kw):
    res = simulate_diagram(fopdt_loop(tau, **kw))
    assert res.status == "ok"
    return res.signals


@pytest.mark.parametrize("tau", [20.0, 7.3])
def test_on_grid_delay_is_found_exactly(tau):
    s = run(tau)
    d = round(tau / 0.1)
    locked = np.flatnonzero(s["held"] == 0.0)
    assert locked.size
    # from the first confident estimate on, τ̂ is the grid point d·dt itself
    assert np.all(s["tau_hat"][locked[0]:] == d * 0.1)
    # and the delayed model output is the measurement, sample for sample
    k = locked[0] + 1
    assert np.array_equal(s["y_nd"][k:], s["y"][k:])


@pytest.mark.parametrize("tau", [20.05, 13.37, 0.04])
def test_delay_between_grid_points_is_found_to_round_off(tau):
    """A fractional delay: the two-tap fit returns it exactly (linear interpolation, LTI)."""
    s = run(tau)
    locked = np.flatnonzero(s["held"] == 0.0)
    assert locked.size
    err = np.abs(s["tau_hat"][locked[0] + 10:] - tau)
    assert err.max() <= 1e-9 * 0.1  # a billionth of a sample


def test_coarse_grid_refines_between_candidates():
    """Candidates every 1 s (10 steps): the refinement still lands within a small fraction of
    the grid spacing of a delay halfway between two candidates."""
    s = run(12.5, grid_step=10, n_grid=41, separation=1)
    locked = np.flatnonzero(s["held"] == 0.0)
    assert abs(s["tau_hat"][-1] - 12.5) < 0.1 * 1.0
    assert locked.size


def test_no_excitation_holds_the_initial_delay():
    s = run(20.0, reference=lambda t: np.zeros_like(t), tau_initial=5.0)
    assert np.all(s["held"] == 1.0)
    assert np.all(s["tau_hat"] == 5.0)
    assert np.all(s["confidence"] == 0.0)


def test_estimate_holds_at_rest_and_confidence_orders():
    """One step at t = 0, then rest: confident while the step's response arrives, then the
    excitation decays, the confidence falls below the threshold and τ̂ holds its value."""
    s = run(15.0, t_end=400.0, reference=lambda t: np.ones_like(t), excitation_rate=1e-3)
    t = np.arange(s["held"].size) * 0.1
    arriving = (t > 16.0) & (t < 40.0)
    rest = t > 300.0
    assert np.median(s["confidence"][arriving]) > 0.5 > np.max(s["confidence"][rest])
    assert np.all(s["held"][rest] == 1.0)
    held_from = np.flatnonzero(np.diff(s["held"]) == 1.0)[-1] + 1
    assert np.all(s["tau_hat"][held_from:] == s["tau_hat"][held_from - 1])
    assert s["tau_hat"][-1] == 15.0


def switches(tau_hat: np.ndarray, spacing: float) -> int:
    """Jumps of the estimate by half a grid spacing or more (a change of candidate)."""
    return int(np.sum(np.abs(np.diff(tau_hat)) >= 0.5 * spacing))


def test_hysteresis_prevents_chattering_under_noise():
    kw = dict(noise=2e-3, grid_step=5, n_grid=81, separation=2, hold_below=0.0,
              forgetting=0.95)
    free = switches(run(20.0, hysteresis=0.0, **kw)["tau_hat"], 0.5)
    held = switches(run(20.0, hysteresis=0.5, **kw)["tau_hat"], 0.5)
    assert free > 4 * max(held, 1)


@pytest.mark.parametrize(("key", "value", "match"), [
    ("forgetting", 1.0, r"forgetting = 1.0, expected in \(0, 1\)"),
    ("hysteresis", -0.1, r"hysteresis = -0.1"),
    ("excitation_rate", 0.0, r"excitation_rate = 0.0, expected finite > 0"),
    ("tau_initial", 50.0, r"tau_initial = 50.0, expected in \[0, 40\] s"),
    ("n_grid", 1, r"n_grid must be an integer >= 2"),
    ("gain", "free", r"gain = 'free', expected one of fitted, nominal"),
])
def test_bad_settings_are_refused(key, value, match):
    with pytest.raises(TopologyError, match=match):
        compile_diagram(fopdt_loop(20.0, t_end=10.0, **{key: value}))


def test_outputs_in_seconds_are_not_bounded():
    """τ̂ (s), the confidence and the flag are no loop signals: a bound of 1 does not stop the
    run on τ̂ = 20 s."""
    d = fopdt_loop(20.0, t_end=60.0, tau_initial=20.0)
    d.divergence_bound = 5.0
    assert simulate_diagram(d).status == "ok"
    assert {"tau_hat", "confidence", "held"} <= set(compile_diagram(d).unbounded)


def test_tracks_the_fig_6_10_delay_under_persistent_excitation():
    """The issue's target on the fig 6.10 profile τ(t) = 8 + 2 sin(2πt/80) s — within 10 % of
    τ(t) for at least 90 % of the time after 60 s — when the signal carries the delay all the
    time: an input of random levels held 2 s, through 1/(s + 1), delayed, open loop (the
    closed loop's square wave informs only at its edges: docs/methods/delay_estimation.md)."""
    dt, n = 0.05, 8000
    t = np.arange(n) * dt
    u = np.repeat(np.random.default_rng(0).standard_normal(n // 40 + 1), 40)[:n]
    tau = 8.0 + 2.0 * np.sin(2.0 * np.pi * t / 80.0)
    lag = control.tf([1.0], [1.0, 1.0])
    d = Diagram(dt=dt, n_steps=n, exogenous={"u": u}, elements=[
        LTIElement("model", lag, (signal_sum("u"),), ("x",)),
        DelayElement("delay", signal_sum("u"), "u_delayed", tau),
        LTIElement("plant", lag, (signal_sum("u_delayed"),), ("y",)),
        DelayBankElement("bank", signal_sum("x"), signal_sum("y"), "x_delayed", "tau_hat",
                         "confidence", "held", n_grid=241, forgetting=0.95)],
        record={"tau_hat": "tau_hat"})
    tau_hat = simulate_diagram(d).signals["tau_hat"]
    m = t >= 60.0
    assert np.mean(np.abs(tau_hat[m] - tau[m]) <= 0.1 * tau[m]) >= 0.9
