"""RLS (thesis ch. 4.3, eq. 4-12, 4-14, 4-15): the numpy reference against theory, and the
kernel's RLSElement against the reference, step for step.

Independent computations: scipy.signal.lfilter generates ARX data with known parameters; the
identified delay of a pure (whole or fractional) delay is known in closed form; wind-up without
excitation is P(m) = P(0) λ^-(m+1); the kernel is compared with :class:`delaycomp.estimation.RLS`,
which is a separate, plain numpy implementation (the kernel's covariance update is organised
differently: one deferred sweep, exactly symmetric downdate).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.signal

from delaycomp.errors import DelaycompError, TooManyParametersError, TopologyError
from delaycomp.estimation import (
    MAX_PARAMETERS,
    RLS,
    arx_regressor,
    delay_from_taps,
    fast_forgetting_min,
    fir_regressor,
    resolve_algorithm,
    taps_for,
)
from delaycomp.loop import DelayElement, Diagram, LTIElement, RLSElement, signal_sum
from delaycomp.sim import compile_diagram, simulate_diagram
from delaycomp.sim import kernel as sim_kernel

#: ARX test system A(q⁻¹) y = B(q⁻¹) u: poles 0.6 ± 0.37j (stable), b0 ≠ 0.
ARX_B = np.array([0.5, -0.3, 0.2])
ARX_A = np.array([1.0, -1.2, 0.5])
ARX_THETA = np.r_[ARX_B, ARX_A[1:]]  # θ = [b0 b1 b2 a1 a2]


def arx_data(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(n)
    return u, scipy.signal.lfilter(ARX_B, ARX_A, u)


def run_reference(rls: RLS, phis: list[np.ndarray], ys: np.ndarray):
    """Step the reference; per step ŷ, e and the posterior θ."""
    y_hat, err, theta = [], [], []
    for phi, y in zip(phis, ys, strict=True):
        a, b = rls.update(phi, y)
        y_hat.append(a)
        err.append(b)
        theta.append(rls.theta.copy())
    return np.array(y_hat), np.array(err), np.array(theta)


def fir_phis(x: np.ndarray, n_taps: int, first_lag: int = 0) -> list[np.ndarray]:
    return [fir_regressor(x[:k + 1 - first_lag], n_taps) for k in range(x.size)]


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


# ------------------------------------------------------------------------------------------------
# the reference against theory
# ------------------------------------------------------------------------------------------------


def test_plain_rls_recovers_noise_free_arx_parameters():
    # λ = 1, P0 = 1e8·I: the prior's pull (ΦᵀΦ)⁻¹ θ / p0 is ≈ 5e-10 after 2000 samples of a
    # white (persistently exciting) input; measured 5.1e-10
    u, y = arx_data(2000)
    rls = RLS(5, p0=1e8)
    for k in range(u.size):
        rls.update(arx_regressor(y[:k], u[:k + 1], 2, 3), y[k])
    assert np.max(np.abs(rls.theta - ARX_THETA)) < 1e-8
    assert rls.n_updates == u.size


def test_kernel_arx_recovers_parameters_and_equals_reference():
    u, y = arx_data(2000)
    diagram = Diagram(
        dt=0.01, n_steps=u.size, exogenous={"u": u, "y": y},
        elements=[RLSElement("arx", ((signal_sum("u"), 3),), signal_sum("y"), "y_hat",
                             p0=1e8, ar_taps=2)],
        record={"y_hat": "y_hat"})
    result = simulate_diagram(diagram)
    est = result.estimates["arx"]
    assert np.max(np.abs(est["theta_final"] - ARX_THETA)) < 1e-8
    ref = RLS(5, p0=1e8)
    y_hat, _, _ = run_reference(ref, [arx_regressor(y[:k], u[:k + 1], 2, 3)
                                      for k in range(u.size)], y)
    assert np.max(np.abs(result.signals["y_hat"] - y_hat)) < 1e-10 * np.max(np.abs(y))
    assert np.max(np.abs(est["theta_final"] - ref.theta)) < 1e-10


@pytest.mark.parametrize("lam", [0.98, 1.0])
def test_forgetting_tracks_a_parameter_step(lam):
    # FIR y = φᵀθ, θ_1 steps 0.5 → 0.8 at m0; λ = 0.98 must hold θ_1 within 1 % of 0.8 from
    # m0 + 5/(1 − λ) = m0 + 250 on (measured: from m0 + 187); λ = 1 averages over all the data
    # and is still ≈ 30 % off there
    rng = np.random.default_rng(7)
    m0, n_total = 1000, 2000
    before = np.array([1.0, 0.5, -0.3, 0.2])
    after = before.copy()
    after[1] = 0.8
    u = rng.standard_normal(n_total)
    rls = RLS(4, forgetting=lam, p0=1e4)
    theta1 = []
    for k in range(n_total):
        phi = fir_regressor(u[:k + 1], 4)
        rls.update(phi, phi @ (before if k < m0 else after))
        theta1.append(rls.theta[1])
    settle = m0 + round(5 / (1 - 0.98))
    err = np.abs(np.array(theta1[settle:]) - 0.8) / 0.8
    if lam < 1:
        assert np.all(err < 0.01)
    else:
        assert err[0] > 0.2


def test_delay_from_taps_closed_forms():
    T = 0.05
    whole = np.zeros(30)
    whole[20] = 1.0
    assert delay_from_taps(whole, T) == pytest.approx(1.0, abs=1e-15)
    frac = np.zeros(30)
    frac[20], frac[21] = 0.5, 0.5  # 20.5 samples: linear interpolation between two samples
    assert delay_from_taps(frac, T) == pytest.approx(1.025, abs=1e-15)
    quarter = np.zeros(30)
    quarter[20], quarter[21] = -0.75 * 2.0, -0.25 * 2.0  # gain −2: sign and scale cancel
    assert delay_from_taps(quarter, T) == pytest.approx(20.25 * T, abs=1e-15)
    # a neighbour of the opposite sign does not pull the estimate out of the window
    ring = np.zeros(30)
    ring[19], ring[20], ring[21] = -0.3, 1.0, 0.2
    assert delay_from_taps(ring, T) == pytest.approx((20 + 0.2 / 1.2) * T, abs=1e-15)
    assert delay_from_taps(np.zeros(5), T, lag0=1) == pytest.approx(T)  # nothing identified yet
    edge = np.zeros(5)
    edge[4] = 1.0
    assert delay_from_taps(edge, T, lag0=2) == pytest.approx(6 * T)
    assert math.isnan(delay_from_taps(np.array([1.0, np.nan]), T))


def test_regressor_helpers_layout():
    x = np.array([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(fir_regressor(x, 5), [3.0, 2.0, 1.0, 0.0, 0.0])
    np.testing.assert_array_equal(fir_regressor(x, 2), [3.0, 2.0])
    np.testing.assert_array_equal(fir_regressor([], 2), [0.0, 0.0])
    y_past = np.array([10.0, 20.0])  # ends at y(m−1)
    np.testing.assert_array_equal(arx_regressor(y_past, x, 3, 2), [3.0, 2.0, -20.0, -10.0, 0.0])


def test_taps_for_sizes_and_snaps():
    assert taps_for(1.0, 0.05) == 22  # 1.0/0.05 = 20.000000000000004 counts as 20
    assert taps_for(1.01, 0.05) == 23
    assert taps_for(0.0, 0.05) == 2
    with pytest.raises(ValueError, match="T must be"):
        taps_for(1.0, 0.0)


def test_too_many_taps_error_suggests_a_slower_rate():
    # a 10 s delay at 1 ms: 10 002 taps, an 800 MB covariance
    with pytest.raises(TooManyParametersError,
                       match=r"10002 parameters, more than MAX_PARAMETERS = 2000 .*800 MB.*"
                             r"slower rate: T = 0\.001 s → at least 0\.006 s") as info:
        taps_for(10.0, 1e-3)
    assert isinstance(info.value, DelaycompError)  # the CLI exits 2 on it
    assert isinstance(info.value, TopologyError)
    assert taps_for(10.0, 0.006) <= MAX_PARAMETERS
    with pytest.raises(TooManyParametersError, match="slower rate"):
        RLS(MAX_PARAMETERS + 1)
    n = 50
    diagram = Diagram(
        dt=1e-3, n_steps=n, exogenous={"u": np.zeros(n), "y": np.zeros(n)},
        elements=[RLSElement("asp/rls", ((signal_sum("u"), 10_002),), signal_sum("y"), "y_hat",
                             every=2)])
    with pytest.raises(TooManyParametersError,
                       match=r"RLS element 'asp/rls' \(10002 taps\) has 10002 parameters.*"
                             r"T = 0\.002 s → at least 0\.012 s \(every = 12 instead of 2\)"):
        compile_diagram(diagram)


# ------------------------------------------------------------------------------------------------
# the kernel's RLSElement against the reference
# ------------------------------------------------------------------------------------------------


def fir_identification(n_steps: int = 600, tau: float = 0.1, n_taps: int = 16, *,
                       dt: float = 0.01, **rls_kw) -> Diagram:
    """u (random) → plant → delay → y; the RLS fits an FIR of the undelayed u to y."""
    rng = np.random.default_rng(11)
    u = rng.standard_normal(n_steps)
    plant = control.tf([1.0], [0.05, 1.0])
    return Diagram(
        dt=dt, n_steps=n_steps, exogenous={"u": u},
        elements=[
            LTIElement("plant", plant, (signal_sum("u"),), ("y_p",), method="zoh"),
            DelayElement("delay", signal_sum("y_p"), "y", tau),
            RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("y"), "y_hat",
                       error="e", tau_hat="tau_hat", **rls_kw),
        ],
        record={"u": "u", "y": "y", "y_hat": "y_hat", "e": "e", "tau_hat": "tau_hat"})


def test_kernel_equals_reference_step_for_step():
    n_taps = 40
    diagram = fir_identification(n_taps=n_taps, forgetting=0.99, p0=1e3, theta_every=1)
    result = simulate_diagram(diagram)
    assert result.status == "ok"
    s = result.signals
    est = result.estimates["rls"]
    ref = RLS(n_taps, forgetting=0.99, p0=1e3)
    y_hat, err, theta = run_reference(ref, fir_phis(s["u"], n_taps), s["y"])
    assert np.max(np.abs(s["y_hat"] - y_hat)) < 1e-10
    assert np.max(np.abs(s["e"] - err)) < 1e-10
    np.testing.assert_array_equal(s["e"], s["y"] - s["y_hat"])
    assert est["theta_history"].shape == (diagram.n_steps, n_taps)
    assert np.max(np.abs(est["theta_history"] - theta)) < 1e-10
    assert np.max(np.abs(est["theta_final"] - ref.theta)) < 1e-10
    assert rel(est["P_final"], ref.P) < 1e-10
    np.testing.assert_allclose(est["theta_t"], diagram.t, atol=1e-12)
    np.testing.assert_allclose(est["P_trace_history"][-1], np.trace(ref.P), rtol=1e-10)
    assert est["n_updates"] == est["n_samples"] == diagram.n_steps
    # the taps are the plant's ZOH impulse response delayed by 10 samples, truncated after
    # 30 taps (pole e^(−0.2): the rest is below 0.82**30 ≈ 0.3 % of the first tap)
    a = math.exp(-0.01 / 0.05)  # ZOH of 1/(0.05 s + 1): h(0) = 0, h(j) = (1 − a) a^(j−1)
    pulse = np.r_[0.0, (1 - a) * a ** np.arange(n_taps - 11)]
    assert np.max(np.abs(est["theta_final"][:10])) < 0.01
    assert np.max(np.abs(est["theta_final"][10:] - pulse)) < 0.02 * np.max(pulse)
    # the prediction is made before the sample is used: y_hat(0) = 0 with θ(−1) = 0
    assert s["y_hat"][0] == 0.0


@pytest.mark.parametrize("tau", [1.0, 1.025])
def test_fir_on_delayed_signal_identifies_the_delay(tau):
    # T = 0.05 s: 1.0 s is 20 samples (one tap), 1.025 s is 20.5 (taps 20 and 21, 0.5 each)
    T, n_steps = 0.05, 400
    n_taps = taps_for(1.2, T)
    rng = np.random.default_rng(5)
    u = rng.standard_normal(n_steps)
    # the delay line outputs 0 until t = tau, where the FIR would already read 0.5·u(0): start
    # the input after tau so that the data are exactly an FIR of u
    u[:30] = 0.0
    diagram = Diagram(
        dt=T, n_steps=n_steps, exogenous={"u": u},
        elements=[DelayElement("delay", signal_sum("u"), "u_delayed", tau),
                  RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("u_delayed"),
                             "y_hat", tau_hat="tau_hat", p0=1e6)],
        record={"tau_hat": "tau_hat"})
    result = simulate_diagram(diagram)
    theta = result.estimates["rls"]["theta_final"]
    s = round(tau / T, 9)
    expected = np.zeros(n_taps)
    expected[int(s)] = 1.0 - (s - int(s))
    if s != int(s):
        expected[int(s) + 1] = s - int(s)
    assert np.max(np.abs(theta - expected)) < 1e-6
    assert delay_from_taps(theta, T) == pytest.approx(tau, abs=1e-6)
    # the held output uses θ before each update: its last value is the estimate of the step
    # before, equal to the final one once converged
    assert result.signals["tau_hat"][-1] == pytest.approx(tau, abs=1e-6)


def test_multirate_holds_outputs_and_equals_decimated_reference():
    every, dt, n_steps = 5, 0.01, 1000
    diagram = fir_identification(n_steps, 0.1, 8, dt=dt, every=every, forgetting=0.995,
                                 theta_every=3)
    result = simulate_diagram(diagram)
    s = result.signals
    k = np.arange(n_steps)
    for name in ("y_hat", "e", "tau_hat"):
        np.testing.assert_array_equal(s[name], s[name][k - k % every])  # held in between
    # the estimator sees the signals sampled every 5 steps, T = 0.05 s
    ref = RLS(8, forgetting=0.995, p0=1e4)
    u_m, y_m = s["u"][::every], s["y"][::every]
    y_hat, err, theta = run_reference(ref, fir_phis(u_m, 8), y_m)
    assert np.max(np.abs(s["y_hat"][::every] - y_hat)) < 1e-10
    assert np.max(np.abs(s["e"][::every] - err)) < 1e-10
    est = result.estimates["rls"]
    assert est["n_samples"] == n_steps // every
    assert est["theta_history"].shape == (math.ceil(200 / 3), 8)  # samples 0, 3, 6, ...
    np.testing.assert_allclose(est["theta_t"], np.arange(0, 200, 3) * every * dt, atol=1e-12)
    assert np.max(np.abs(est["theta_history"] - theta[::3])) < 1e-10
    taus = [delay_from_taps(th, every * dt) for th in theta]
    # tau_hat at estimator sample m is read from θ(m − 1), held for the next 5 steps
    np.testing.assert_allclose(s["tau_hat"][::every][1:], taus[:-1], atol=1e-12)


def test_first_lag_regressor_uses_past_samples_only():
    diagram = fir_identification(300, 0.1, 12, first_lag=1, forgetting=0.99, theta_every=1)
    result = simulate_diagram(diagram)
    s = result.signals
    ref = RLS(12, forgetting=0.99, p0=1e4)
    y_hat, _, theta = run_reference(ref, fir_phis(s["u"], 12, first_lag=1), s["y"])
    assert np.max(np.abs(s["y_hat"] - y_hat)) < 1e-10
    assert np.max(np.abs(result.estimates["rls"]["theta_history"] - theta)) < 1e-10
    # tap i sits at lag 1 + i: tau_hat counts the first lag
    th = result.estimates["rls"]["theta_history"][-2]
    assert s["tau_hat"][-1] == pytest.approx(delay_from_taps(th, 0.01, lag0=1), abs=1e-12)


def test_trace_cap_bounds_windup_without_excitation():
    # φ ≡ 0 and λ = 0.98: eq. 4-14 is P ← P/λ, trace P(m) = n·p0·λ^-(m+1) (wind-up)
    n_steps, n_taps, lam, cap = 400, 10, 0.98, 1e3
    zeros = np.zeros(n_steps)

    def run(trace_cap):
        diagram = Diagram(
            dt=0.01, n_steps=n_steps, exogenous={"u": zeros, "y": zeros},
            elements=[RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("y"),
                                 "y_hat", forgetting=lam, p0=1.0, trace_cap=trace_cap,
                                 theta_every=1)])
        return simulate_diagram(diagram).estimates["rls"]

    free = run(None)["P_trace_history"]
    m = np.arange(n_steps)
    np.testing.assert_allclose(free, n_taps * lam ** -(m + 1.0), rtol=1e-12)
    assert free[-1] > 1e4
    capped = run(cap)
    tr = capped["P_trace_history"]
    assert np.all(tr <= cap * (1 + 1e-12))
    assert tr[-1] == pytest.approx(cap, rel=1e-12)
    np.testing.assert_allclose(np.trace(capped["P_final"]), cap, rtol=1e-12)
    # the reference does the same
    ref = RLS(n_taps, forgetting=lam, p0=1.0, trace_cap=cap)
    for _ in range(n_steps):
        ref.update(np.zeros(n_taps), 0.0)
        assert np.trace(ref.P) <= cap * (1 + 1e-12)
    np.testing.assert_allclose(ref.P, capped["P_final"], rtol=1e-12)


def test_dead_zone_skips_small_errors():
    u, y = arx_data(500)
    dead = 10 * float(np.max(np.abs(y)))  # every error is inside the dead zone
    diagram = Diagram(
        dt=0.01, n_steps=u.size, exogenous={"u": u, "y": y},
        elements=[RLSElement("rls", ((signal_sum("u"), 3),), signal_sum("y"), "y_hat",
                             ar_taps=2, dead_zone=dead, theta0=(0.1, 0, 0, 0, 0))])
    est = simulate_diagram(diagram).estimates["rls"]
    assert est["n_updates"] == 0
    np.testing.assert_array_equal(est["theta_final"], [0.1, 0, 0, 0, 0])
    np.testing.assert_array_equal(est["P_final"], 1e4 * np.eye(5))
    # a dead zone between the errors: the kernel skips exactly where the reference does
    diagram = fir_identification(400, 0.1, 8, dead_zone=0.05, theta_every=1)
    result = simulate_diagram(diagram)
    s = result.signals
    ref = RLS(8, dead_zone=0.05)
    y_hat, err, theta = run_reference(ref, fir_phis(s["u"], 8), s["y"])
    assert np.max(np.abs(s["y_hat"] - y_hat)) < 1e-10
    assert 0 < result.estimates["rls"]["n_updates"] == ref.n_updates < 400
    assert ref.n_updates == int(np.sum(np.abs(err) > 0.05))
    assert np.max(np.abs(result.estimates["rls"]["theta_history"] - theta)) < 1e-10


def test_freeze_above_skips_updates_while_a_disturbance_acts():
    # FIR target plus a large disturbance pulse: with the freeze the estimate ignores it
    rng = np.random.default_rng(3)
    n_steps, n_taps = 800, 6
    u = rng.standard_normal(n_steps)
    true = np.array([0.0, 0.0, 1.0, 0.5, 0.25, 0.0])
    y = np.array([fir_regressor(u[:k + 1], n_taps) @ true for k in range(n_steps)])
    y[500:540] += 20.0

    def run(freeze):
        diagram = Diagram(
            dt=0.01, n_steps=n_steps, exogenous={"u": u, "y": y},
            elements=[RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("y"),
                                 "y_hat", error="e", forgetting=0.98, freeze_above=freeze,
                                 theta_every=1)],
            record={"e": "e"})
        return simulate_diagram(diagram)

    frozen, free = run(5.0), run(None)
    ref = RLS(n_taps, forgetting=0.98, freeze_above=5.0)
    _, err, theta = run_reference(ref, fir_phis(u, n_taps), y)
    est = frozen.estimates["rls"]
    assert est["n_updates"] == ref.n_updates == n_steps - int(np.sum(np.abs(err) > 5.0))
    assert np.sum(np.abs(err) > 5.0) >= 40  # the pulse froze the estimator
    assert np.max(np.abs(est["theta_history"] - theta)) < 1e-10
    at_end_of_pulse = 539
    assert np.max(np.abs(est["theta_history"][at_end_of_pulse] - true)) < 1e-6
    assert np.max(np.abs(free.estimates["rls"]["theta_history"][at_end_of_pulse] - true)) > 0.1


def test_covariance_stays_symmetric_positive_definite_over_a_long_run():
    # 20 000 steps, λ = 0.98, an input that is off for long stretches (poor excitation), noise
    rng = np.random.default_rng(9)
    n_steps, n_taps = 20_000, 12
    u = rng.standard_normal(n_steps) * (np.sin(np.arange(n_steps) / 400.0) > -0.3)
    y = np.convolve(u, rng.standard_normal(n_taps))[:n_steps] + 1e-3 * rng.standard_normal(n_steps)
    diagram = Diagram(
        dt=0.01, n_steps=n_steps, exogenous={"u": u, "y": y},
        elements=[RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("y"), "y_hat",
                             forgetting=0.98, p0=1e4, trace_cap=1e5, theta_every=100)],
        record={"y_hat": "y_hat"})
    result = simulate_diagram(diagram)
    est = result.estimates["rls"]
    P = est["P_final"]
    np.testing.assert_array_equal(P, P.T)  # exactly: the downdate P_ij − h_i h_j is symmetric
    assert np.min(np.linalg.eigvalsh(P)) > 0
    assert est["n_updates"] == n_steps
    assert np.all(est["P_trace_history"] <= 1e5 * (1 + 1e-12))
    ref = RLS(n_taps, forgetting=0.98, p0=1e4, trace_cap=1e5)
    for k in range(n_steps):
        ref.update(fir_regressor(u[max(0, k + 1 - n_taps):k + 1], n_taps), y[k])
    np.testing.assert_array_equal(ref.P, ref.P.T)
    assert np.min(np.linalg.eigvalsh(ref.P)) > 0
    assert rel(est["theta_final"], ref.theta) < 1e-8


def test_divergence_detection_covers_rls_outputs():
    # an exogenous target of 1000 is open loop (never a divergence); the prediction that
    # learns it is an element output and stops the run at the bound
    n = 200
    diagram = Diagram(
        dt=0.01, n_steps=n, exogenous={"u": np.ones(n), "y": np.full(n, 1e3)},
        elements=[RLSElement("rls", ((signal_sum("u"), 2),), signal_sum("y"), "y_hat",
                             theta_every=1)],
        record={"y_hat": "y_hat"}, divergence_bound=100.0)
    result = simulate_diagram(diagram)
    assert result.status == "diverged"
    k = result.n_steps
    assert 0 < k < n
    assert np.all(np.abs(result.signals["y_hat"]) <= 100.0)
    est = result.estimates["rls"]
    assert est["n_samples"] == k  # the estimates stop with the finished prefix
    assert est["theta_history"].shape == (k, 2)


def test_rls_element_validation():
    n = 10
    exo = {"u": np.zeros(n), "y": np.zeros(n)}

    def compile_with(**kw):
        args = {"name": "rls", "regressors": ((signal_sum("u"), 3),),
                "target": signal_sum("y"), "y_hat": "y_hat", **kw}
        return compile_diagram(Diagram(dt=0.1, n_steps=n, exogenous=exo,
                                       elements=[RLSElement(**args)]))

    with pytest.raises(TopologyError, match=r"RLS element 'rls': forgetting factor must be in "
                                            r"\(0, 1\], got 1.5"):
        compile_with(forgetting=1.5)
    with pytest.raises(TopologyError, match="theta0 must be 3 finite values"):
        compile_with(theta0=(1.0, 0.0))
    with pytest.raises(TopologyError, match=r"RLS element 'rls' regressor 0 reads unknown "
                                            r"signal 'uu' \(did you mean 'u'\?\)"):
        compile_with(regressors=((signal_sum("uu"), 3),))
    with pytest.raises(TopologyError, match="regressor 0 n_taps must be an integer >= 1"):
        compile_with(regressors=((signal_sum("u"), 0),))
    with pytest.raises(TopologyError, match="y_hat must be a signal name"):
        compile_with(y_hat=None)
    with pytest.raises(TopologyError, match="every must be an integer >= 1"):
        compile_with(every=0)
    with pytest.raises(TopologyError, match="freeze_above must be > dead_zone"):
        compile_with(dead_zone=0.5, freeze_above=0.1)
    with pytest.raises(TopologyError, match=r"theta_every = 1 keeps .* use theta_every >= "):
        compile_diagram(Diagram(
            dt=0.1, n_steps=20_000, exogenous={"u": np.zeros(20_000), "y": np.zeros(20_000)},
            elements=[RLSElement("rls", ((signal_sum("u"), 1500),), signal_sum("y"), "y_hat",
                                 theta_every=1)]))


def test_kernel_specialised_once_with_and_without_rls():
    simulate_diagram(fir_identification(50))
    simulate_diagram(Diagram(dt=0.1, n_steps=5, exogenous={"u": np.ones(5)},
                             elements=[DelayElement("d", signal_sum("u"), "v", 0.1)]))
    assert len(sim_kernel.step_loop.signatures) == 1


# --------------------------------------------------------------------------------------------
# choosing the covariance form (the fast form itself: tests/sim/test_rls_fast.py)
# --------------------------------------------------------------------------------------------

def _resolve(algorithm, n=100, **kw):
    settings = {"forgetting": 0.999, "trace_cap": None, "dead_zone": 0.0, "freeze_above": None,
                "fir": True, **kw}
    return resolve_algorithm(algorithm, n, what="est", **settings)


def test_fast_forgetting_bound_is_one_minus_half_over_n():
    assert fast_forgetting_min(1) == 0.5
    assert fast_forgetting_min(242) == pytest.approx(1.0 - 1.0 / 484.0, rel=0, abs=1e-15)
    # the adaptive SP defaults (λ = 0.995) allow the fast form up to n = 100 taps
    assert fast_forgetting_min(100) == pytest.approx(0.995, rel=0, abs=1e-15)
    assert fast_forgetting_min(101) > 0.995


@pytest.mark.parametrize(("kw", "key"), [
    ({"trace_cap": 1e3}, "trace_cap = 1000"),
    ({"dead_zone": 0.01}, "dead_zone = 0.01"),
    ({"freeze_above": 2.0}, "freeze_above = 2"),
    ({"fir": False}, "not one FIR delay line"),
    ({"forgetting": 0.99}, r"forgetting = 0.99 is below 1 − 1/\(2n\) = 0.995 for n = 100"),
])
def test_fast_is_refused_naming_the_setting_and_auto_falls_back(kw, key):
    with pytest.raises(ValueError, match=rf"^est: algorithm fast is not available: .*{key}"):
        _resolve("fast", **kw)
    assert _resolve("auto", **kw) == "exact"
    assert _resolve("exact", **kw) == "exact"


def test_fast_allowed_with_every_safeguard_off():
    # inf is "off" for trace_cap and freeze_above, as the compiler stores them
    assert _resolve("fast") == _resolve("auto") == "fast"
    assert _resolve("fast", trace_cap=math.inf, freeze_above=math.inf) == "fast"
    assert _resolve("fast", forgetting=0.995) == "fast"  # exactly on the bound for n = 100
    with pytest.raises(ValueError, match="algorithm must be one of exact, fast, auto"):
        _resolve("fastest")


def taps_confidence(theta: np.ndarray) -> float:
    """1 − |θ_r|/|θ_i*|: the dominant tap against the largest two or more taps away."""
    a = np.abs(theta)
    i = int(np.argmax(a))
    far = np.abs(np.arange(a.size) - i) >= 2
    return 1.0 - (a[far].max() if far.any() else 0.0) / a[i] if a[i] > 0 else 0.0


def test_tau_confidence_is_the_dominant_tap_against_the_runner_up():
    """The kernel's tau_confidence at sample m is taps_confidence(θ(m − 1)), from the recorded
    θ history (a noisy FIR, so the runner-up taps are not zero)."""
    T, n_steps, n_taps = 0.05, 600, 30
    rng = np.random.default_rng(7)
    u = rng.standard_normal(n_steps)
    noise = 0.3 * rng.standard_normal(n_steps)
    diagram = Diagram(
        dt=T, n_steps=n_steps, exogenous={"u": u, "v": noise},
        elements=[DelayElement("delay", signal_sum("u"), "u_delayed", 0.5),
                  RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("u_delayed", "v"),
                             "y_hat", tau_hat="tau_hat", tau_confidence="tau_conf",
                             forgetting=0.98, p0=1e2, theta_every=1)],
        record={"tau_hat": "tau_hat", "tau_conf": "tau_conf"})
    result = simulate_diagram(diagram)
    hist = result.estimates["rls"]["theta_history"]
    expected = [taps_confidence(th) for th in hist[:-1]]
    np.testing.assert_allclose(result.signals["tau_conf"][1:], expected, rtol=0, atol=1e-12)
    assert result.signals["tau_conf"][0] == 0.0  # θ(0) = 0: no estimate yet
    assert np.min(expected) >= 0.0
    assert np.max(expected) <= 1.0


def test_tau_confidence_needs_tau_hat():
    diagram = Diagram(dt=0.1, n_steps=10, exogenous={"u": np.zeros(10)},
                      elements=[RLSElement("rls", ((signal_sum("u"), 3),), signal_sum("u"),
                                           "y_hat", tau_confidence="c")])
    with pytest.raises(TopologyError, match="tau_confidence needs tau_hat"):
        simulate_diagram(diagram)


def test_variable_forgetting_follows_the_fortescue_law():
    """RLSWVF: the kernel's λ(m) and θ equal the numpy reference's, whose λ(m) is
    1 − e²/(Σ₀ (1 + φᵀPφ)) clamped to [λ_min, 1] (Fortescue, Kershenbaum & Ydstie 1981); the
    law lowers λ where the FIR changes (sample 200) and keeps it at 1 on noise alone."""
    T, n_steps, n_taps = 0.05, 400, 4
    rng = np.random.default_rng(11)
    u = rng.standard_normal(n_steps)
    v = 0.01 * rng.standard_normal(n_steps)
    w_a, w_b = np.array([0.0, 1.0, 0.5, 0.0]), np.array([0.0, 0.0, 1.0, -0.3])
    phis = fir_phis(u, n_taps)
    y = np.array([phis[m] @ (w_a if m < 200 else w_b) for m in range(n_steps)]) + v
    sigma0, lam_min = 0.05, 0.7
    diagram = Diagram(
        dt=T, n_steps=n_steps, exogenous={"u": u, "y": y},
        elements=[RLSElement("rls", ((signal_sum("u"), n_taps),), signal_sum("y"), "y_hat",
                             forgetting=0.99, p0=1e3, theta_every=1, sigma0=sigma0,
                             forgetting_min=lam_min, forgetting_out="lam")],
        record={"lam": "lam"})
    result = simulate_diagram(diagram)
    ref = RLS(n_taps, forgetting=0.99, p0=1e3, sigma0=sigma0, forgetting_min=lam_min)
    lams = []
    for m in range(n_steps):
        ref.update(phis[m], y[m])
        lams.append(ref.last_forgetting)
    lams = np.array(lams)
    # recorded at step m: the λ of the update of step m − 1 (the constant one at step 0)
    assert result.signals["lam"][0] == 0.99
    np.testing.assert_allclose(result.signals["lam"][1:], lams[:-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.estimates["rls"]["theta_final"], ref.theta, atol=1e-10)
    assert lams[200:205].min() < 0.9 < lams[150:199].min()  # the change shortens the memory
    assert lams.min() >= lam_min
    assert lams.max() <= 1.0


def test_constant_forgetting_reports_its_lambda_and_fast_refuses_the_variable_law():
    base = dict(dt=0.1, n_steps=50, exogenous={"u": np.ones(50)})
    d = Diagram(**base, elements=[RLSElement("rls", ((signal_sum("u"), 2),), signal_sum("u"),
                                             "y_hat", forgetting=0.97, forgetting_out="lam")],
                record={"lam": "lam"})
    assert np.all(simulate_diagram(d).signals["lam"] == 0.97)
    d = Diagram(**base, elements=[RLSElement("rls", ((signal_sum("u"), 2),), signal_sum("u"),
                                             "y_hat", forgetting=0.999, sigma0=1.0,
                                             algorithm="fast")])
    with pytest.raises(TopologyError, match=r"variable forgetting law .* needs algorithm exact"):
        compile_diagram(d)
