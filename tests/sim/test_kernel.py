"""The compiled kernel against independent computations (python-control, closed forms, numpy).

Every loop here is small (≤ 3000 steps) so the whole file runs in seconds once numba has the
kernel (its on-disk cache makes that a load, not a compile, after the first run).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from delaycomp.errors import SimulationError, TopologyError
from delaycomp.loop import DelayElement, Diagram, LTIElement, StaticElement, signal_sum
from delaycomp.sim import compile_diagram, run_compiled, simulate_diagram
from delaycomp.sim import kernel as sim_kernel

#: Thesis eq. 5-1 (the Tower Trainer plant; an integrator, an RHP zero at ≈ 12.4 rad/s).
PLANT = control.tf([-34.16, -144.4, 7047.0, 557.2], [1.0, 13.18, 95.93, 14.61, 31.94, 0.0])
#: A lead controller that stabilises PLANT with margin for a 0.1 s delay (checked below).
LEAD = control.tf([0.006, 0.003], [0.2, 1.0])


def delayed_loop(dt: float, t_end: float, tau: float, **kw) -> Diagram:
    """e = r − y, u = K e, plant input = u(t − tau) + d; r a unit step, d a small sine."""
    n = round(t_end / dt)
    t = np.arange(n) * dt
    return Diagram(
        dt=dt, n_steps=n,
        exogenous={"r": np.ones(n), "d": 0.01 * np.sin(3.0 * t)},
        elements=[
            LTIElement("controller", LEAD, (signal_sum("r", ("y", -1.0)),), ("u",),
                       method="tustin"),
            DelayElement("delay", signal_sum("u"), "u_delayed", tau),
            LTIElement("plant", PLANT, (signal_sum("u_delayed", "d"),), ("y",), method="zoh"),
        ],
        record={"y": "y", "u": "u"}, **kw)


def shift_register(n: int, dt: float) -> control.StateSpace:
    """z^-n as a state-space system (n states)."""
    A = np.eye(n, k=-1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, n))
    C[0, -1] = 1.0
    return control.ss(A, B, C, [[0.0]], dt)


def python_control_loop(dt: float, tau: float) -> control.StateSpace:
    """The same loop, interconnected by python-control in discrete time (inputs r, d)."""
    Kd = control.sample_system(control.ss(LEAD), dt, method="tustin")
    Pd = control.sample_system(control.ss(PLANT), dt, method="zoh")
    Z = shift_register(round(tau / dt), dt)
    Kd = control.ss(Kd, inputs="e", outputs="u", name="K")
    Z = control.ss(Z, inputs="u", outputs="u_delayed", name="Z")
    Pd = control.ss(Pd, inputs="up", outputs="y", name="P")
    err = control.summing_junction(["r", "-y"], "e", dt=dt, name="err")
    add = control.summing_junction(["u_delayed", "d"], "up", dt=dt, name="add")
    return control.interconnect([Kd, Z, Pd, err, add], inplist=["r", "d"], outlist=["y", "u"])


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# ------------------------------------------------------------------------------------------------
# (1) the LTI loop with a whole-sample delay equals python-control's
# ------------------------------------------------------------------------------------------------


def test_delayed_loop_matches_python_control():
    dt, tau = 0.01, 0.1
    ref_sys = python_control_loop(dt, tau)
    assert np.max(np.abs(ref_sys.poles())) < 1.0  # the reference loop is stable
    diagram = delayed_loop(dt, 30.0, tau)
    result = simulate_diagram(diagram)
    assert result.status == "ok"
    assert result.diverged_at is None
    ref = control.forced_response(ref_sys, diagram.t,
                                  np.vstack([diagram.exogenous["r"], diagram.exogenous["d"]]))
    np.testing.assert_allclose(result.t, diagram.t)
    assert rel_err(result.signals["y"], ref.outputs[0]) < 1e-9
    assert rel_err(result.signals["u"], ref.outputs[1]) < 1e-9
    # a stable, if slow, step response (the lead leaves a lightly damped mode at ≈ 0.6 rad/s)
    assert np.max(np.abs(result.signals["y"])) < 1.5


def test_kernel_compiled_once_and_timings_reported():
    result = simulate_diagram(delayed_loop(0.01, 1.0, 0.1))
    assert len(sim_kernel.step_loop.signatures) == 1  # one specialisation for every diagram
    assert result.compile_s > 0
    assert result.run_s > 0
    assert result.jit_s >= 0
    assert result.warnings == ()


# ------------------------------------------------------------------------------------------------
# (2) convergence in dt
# ------------------------------------------------------------------------------------------------

#: Halving dt (0.01 → 0.005 s) moves the response by O(dt): the controller is sampled (ZOH of its
#: output, Tustin of its dynamics). Measured 2.0e-3 of the peak |y|; allowed 1e-2.
DT_HALVING_TOL = 1e-2


def test_halving_dt_changes_little():
    coarse = simulate_diagram(delayed_loop(0.01, 20.0, 0.1))
    fine = simulate_diagram(delayed_loop(0.005, 20.0, 0.1))
    y_coarse, y_fine = coarse.signals["y"], fine.signals["y"][::2]  # common times k·0.01 s
    np.testing.assert_allclose(fine.t[::2], coarse.t, atol=1e-12)
    assert rel_err(y_fine, y_coarse) < DT_HALVING_TOL


# ------------------------------------------------------------------------------------------------
# (3) an algebraic loop through LTI feedthrough is solved exactly
# ------------------------------------------------------------------------------------------------


def test_algebraic_loop_through_feedthrough_is_exact():
    # y1 = G1 (r − y2), y2 = Q y1: both Tustin-discretised, so both have D ≠ 0 (as a Q-filter in
    # a disturbance observer); a plant outside the loop reads y2.
    dt, n = 0.01, 1500
    G1 = control.tf([1.0, 2.0], [1.0, 1.0])
    Q = control.tf([1.0], [0.1, 1.0])
    t = np.arange(n) * dt
    r = np.sin(1.3 * t) + (t > 2.0)
    diagram = Diagram(
        dt=dt, n_steps=n, exogenous={"r": r},
        elements=[
            LTIElement("G1", G1, (signal_sum("r", ("y2", -1.0)),), ("y1",), method="tustin"),
            LTIElement("q_filter", Q, (signal_sum("y1"),), ("y2",), method="tustin"),
            LTIElement("plant", control.tf([1.0], [1.0, 1.0]), (signal_sum("y2"),), ("y3",)),
        ],
        record={"y1": "y1", "y2": "y2", "y3": "y3"})
    compiled = compile_diagram(diagram)
    assert "G1+q_filter" in compiled.order
    result = run_compiled(compiled)

    G1d = control.sample_system(control.ss(G1), dt, method="tustin")
    Qd = control.sample_system(control.ss(Q), dt, method="tustin")
    P3 = control.sample_system(control.ss(control.tf([1.0], [1.0, 1.0])), dt, method="zoh")
    closed = control.feedback(G1d, Qd)  # r → y1, negative feedback through Q
    y1 = control.forced_response(closed, t, r).outputs
    y2 = control.forced_response(control.series(closed, Qd), t, r).outputs
    y3 = control.forced_response(control.series(closed, Qd, P3), t, r).outputs
    assert rel_err(result.signals["y1"], y1) < 1e-10
    assert rel_err(result.signals["y2"], y2) < 1e-10
    assert rel_err(result.signals["y3"], y3) < 1e-10


def test_ill_posed_algebraic_loop_is_refused():
    # y1 = r − y2, y2 = −y1  →  0 · y1 = r: no solution
    n = 10
    one = control.ss([], [], [], [[1.0]])
    diagram = Diagram(
        dt=0.1, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[LTIElement("a", one, (signal_sum("r", ("y2", -1.0)),), ("y1",)),
                  LTIElement("b", one, (signal_sum(("y1", -1.0)),), ("y2",))])
    with pytest.raises(TopologyError, match=r"ill-posed algebraic loop through a\+b"):
        compile_diagram(diagram)


# ------------------------------------------------------------------------------------------------
# (4) an algebraic loop through a static element or a delay shorter than dt is refused
# ------------------------------------------------------------------------------------------------


def _loop_through(blocker, dt=0.01, n=20) -> Diagram:
    K = control.tf([1.0], [1.0, 1.0])  # Tustin: D ≠ 0
    return Diagram(
        dt=dt, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[LTIElement("K", K, (signal_sum("r", ("y_fb", -1.0)),), ("y",),
                             method="tustin"),
                  blocker])


def test_algebraic_loop_through_saturation_is_refused():
    sat = StaticElement("sat", "saturation", signal_sum("y"), "y_fb", (-1.0, 1.0))
    with pytest.raises(TopologyError, match=r"algebraic loop (K → sat → K|sat → K → sat).*"
                                            r"static saturation 'sat'"):
        compile_diagram(_loop_through(sat))


def test_algebraic_loop_through_short_delay_is_refused():
    short = DelayElement("delay", signal_sum("y"), "y_fb", 0.5 * 0.01)
    with pytest.raises(TopologyError, match=r"algebraic loop .*K.*delay 'delay' \(tau < dt\)"):
        compile_diagram(_loop_through(short))


def test_delay_of_one_sample_breaks_the_loop():
    ok = DelayElement("delay", signal_sum("y"), "y_fb", 0.01)
    assert simulate_diagram(_loop_through(ok)).status == "ok"


# ------------------------------------------------------------------------------------------------
# (5) divergence stops the case and keeps the finished prefix
# ------------------------------------------------------------------------------------------------


def test_unstable_loop_diverges_with_prefix_kept():
    # the lead loop with a 0.3 s delay and 30× the gain is unstable
    diagram = delayed_loop(0.01, 60.0, 0.3, divergence_bound=1e3)
    diagram.elements[0] = LTIElement("controller", 30 * LEAD,
                                     (signal_sum("r", ("y", -1.0)),), ("u",), method="tustin")
    result = simulate_diagram(diagram)
    assert result.status == "diverged"
    k = result.n_steps
    assert 0 < k < diagram.n_steps
    assert result.diverged_at == pytest.approx(k * diagram.dt)
    np.testing.assert_allclose(result.t, diagram.t[:k])
    for trace in result.signals.values():
        assert trace.shape == (k,)
        assert np.all(np.isfinite(trace))
        assert np.all(np.abs(trace) <= 1e3)


def test_overflow_to_inf_is_caught_with_infinite_bound():
    # x⁺ = e^50 x: overflows to inf within a few steps; an infinite bound must not hide it
    n = 100
    diagram = Diagram(
        dt=0.1, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[LTIElement("g", control.tf([1.0], [1.0, -500.0]), (signal_sum("r"),), ("y",))],
        record={"y": "y"}, divergence_bound=np.inf)
    result = simulate_diagram(diagram)
    assert result.status == "diverged"
    assert result.n_steps < 30
    assert np.all(np.isfinite(result.signals["y"]))


# ------------------------------------------------------------------------------------------------
# (6) time-varying delay: exact on a ramp, never reads the future
# ------------------------------------------------------------------------------------------------


def _delay_line(x: np.ndarray, tau: np.ndarray, dt: float) -> np.ndarray:
    diagram = Diagram(dt=dt, n_steps=x.size, exogenous={"x": x},
                      elements=[DelayElement("delay", signal_sum("x"), "x_delayed", tau)],
                      record={"out": "x_delayed"})
    return simulate_diagram(diagram).signals["out"]


def test_varying_delay_is_exact_on_a_ramp():
    dt, n = 0.01, 600
    t = np.arange(n) * dt
    tau = 0.3 + 0.2 * np.sin(2 * np.pi * 0.5 * t)  # 10 … 50 samples, mostly fractional
    out = _delay_line(t, tau, dt)
    # in(t) = t for t >= 0 and 0 before: linear interpolation of a ramp is exact
    np.testing.assert_allclose(out, np.maximum(t - tau, 0.0), rtol=0, atol=1e-12)


def test_varying_delay_below_one_sample_never_reads_the_future():
    dt, n = 0.01, 400
    rng = np.random.default_rng(3)
    t = np.arange(n) * dt
    tau = 0.5 * dt * (1.0 + np.sin(2 * np.pi * 2.0 * t))  # 0 … 1 sample: reads sample k
    x = rng.standard_normal(n)
    out = _delay_line(x, tau, dt)
    # definition: in(k − tau/dt), linear between neighbouring samples, 0 before the first
    expected = np.interp(np.arange(n) - tau / dt, np.arange(n), x, left=0.0)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)
    for j in (1, 57, 200, 399):
        x_changed = x.copy()
        x_changed[j:] = rng.standard_normal(n - j)
        np.testing.assert_array_equal(_delay_line(x_changed, tau, dt)[:j], out[:j])


def test_zero_delay_is_identity():
    x = np.linspace(-1.0, 2.0, 50)
    np.testing.assert_array_equal(_delay_line(x, np.zeros(50), 0.1), x)


# ------------------------------------------------------------------------------------------------
# (7) multi-rate: a slower element holds its output and equals the slow discrete system
# ------------------------------------------------------------------------------------------------


def test_slow_element_holds_and_matches_slow_system():
    dt, every, n = 0.01, 5, 1000
    t = np.arange(n) * dt
    u = np.sin(2.0 * t) + 0.5 * np.cos(7.0 * t)
    G = control.tf([2.0, 1.0], [0.3, 1.0])  # Tustin at 0.05 s: D ≠ 0, so y reads u now
    diagram = Diagram(
        dt=dt, n_steps=n, exogenous={"u": u},
        elements=[
            LTIElement("slow", G, (signal_sum("u"),), ("y",), method="tustin", every=every),
            # a fast element downstream sees the held value
            LTIElement("gain", control.ss([], [], [], [[3.0]]), (signal_sum("y"),), ("y3",)),
        ],
        record={"y": "y", "y3": "y3"})
    result = simulate_diagram(diagram)
    y = result.signals["y"]
    np.testing.assert_array_equal(y, np.repeat(y[::every], every))  # held between its samples
    np.testing.assert_array_equal(result.signals["y3"], 3.0 * y)
    Gd = control.sample_system(control.ss(G), every * dt, method="tustin")
    ref = control.forced_response(Gd, t[::every], u[::every]).outputs
    assert rel_err(y[::every], ref) < 1e-12


def test_discrete_element_at_the_wrong_rate_is_refused():
    n = 10
    Gd = control.ss(0.5, 1.0, 1.0, 0.0, 0.02)
    diagram = Diagram(dt=0.01, n_steps=n, exogenous={"u": np.ones(n)},
                      elements=[LTIElement("slow", Gd, (signal_sum("u"),), ("y",), every=3)])
    with pytest.raises(TopologyError, match=r"'slow' is discrete with dt = 0.02 s but runs "
                                            r"every 3 × loop step = 0.03 s"):
        compile_diagram(diagram)
    ok = Diagram(dt=0.01, n_steps=n, exogenous={"u": np.ones(n)},
                 elements=[LTIElement("slow", Gd, (signal_sum("u"),), ("y",), every=2)],
                 record={"y": "y"})
    np.testing.assert_allclose(simulate_diagram(ok).signals["y"][::2], [0, 1, 1.5, 1.75, 1.875])


def test_algebraic_loop_across_rates_is_refused():
    n = 10
    K = control.tf([1.0], [1.0, 1.0])
    diagram = Diagram(
        dt=0.01, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[LTIElement("fast", K, (signal_sum("r", ("y2", -1.0)),), ("y1",),
                             method="tustin"),
                  LTIElement("slow", K, (signal_sum("y1"),), ("y2",), method="tustin", every=2)])
    with pytest.raises(TopologyError, match=r"different rates: 'fast' \(every 1\), 'slow'"):
        compile_diagram(diagram)


# ------------------------------------------------------------------------------------------------
# (8) saturation
# ------------------------------------------------------------------------------------------------


def test_saturation_clips():
    n = 300
    u = 2.0 * np.sin(np.linspace(0.0, 6.0, n))
    diagram = Diagram(dt=0.01, n_steps=n, exogenous={"u": u},
                      elements=[StaticElement("sat", "saturation", signal_sum("u"), "u_sat",
                                              (-1.0, 0.5))],
                      record={"u_sat": "u_sat"})
    np.testing.assert_array_equal(simulate_diagram(diagram).signals["u_sat"],
                                  np.clip(u, -1.0, 0.5))


# ------------------------------------------------------------------------------------------------
# (9) wiring errors
# ------------------------------------------------------------------------------------------------


def test_unknown_signal_is_refused_naming_element_and_signal():
    n = 5
    diagram = Diagram(dt=0.1, n_steps=n, exogenous={"r": np.ones(n)},
                      elements=[LTIElement("controller", LEAD, (signal_sum("r", ("y_mes", -1)),),
                                           ("u",))])
    with pytest.raises(TopologyError, match=r"element 'controller' input 0 reads unknown "
                                            r"signal 'y_mes'"):
        compile_diagram(diagram)


def test_unknown_record_and_duplicate_output_are_refused():
    n = 5
    gain = control.ss([], [], [], [[1.0]])
    dup = Diagram(dt=0.1, n_steps=n, exogenous={"r": np.ones(n)},
                  elements=[LTIElement("a", gain, (signal_sum("r"),), ("y",)),
                            LTIElement("b", gain, (signal_sum("r"),), ("y",))])
    with pytest.raises(TopologyError, match=r"element 'b': output signal 'y' is already "
                                            r"produced by element 'a'"):
        compile_diagram(dup)
    rec = Diagram(dt=0.1, n_steps=n, exogenous={"r": np.ones(n)},
                  elements=[LTIElement("a", gain, (signal_sum("r"),), ("y",))],
                  record={"y": "yy"})
    with pytest.raises(TopologyError, match=r"record 'y' names unknown signal 'yy' "
                                            r"\(did you mean 'y'\?\)"):
        compile_diagram(rec)


def test_bad_exogenous_is_a_simulation_error():
    diagram = Diagram(dt=0.1, n_steps=5, exogenous={"r": np.ones(4)})
    with pytest.raises(SimulationError, match=r"exogenous signal 'r' has shape \(4,\)"):
        compile_diagram(diagram)


# ------------------------------------------------------------------------------------------------
# discretisation warnings
# ------------------------------------------------------------------------------------------------


def _high_gain_loop(dt: float) -> Diagram:
    # continuous: pole at −51 rad/s, stable; ZOH at 0.1 s: pole at 0.905 − 50·0.095 ≈ −3.85
    n = 20
    return Diagram(
        dt=dt, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[LTIElement("controller", control.tf(50.0, 1.0),
                             (signal_sum("r", ("y", -1.0)),), ("u",)),
                  LTIElement("plant", control.tf(1.0, [1.0, 1.0]), (signal_sum("u"),), ("y",))],
        record={"y": "y"}, divergence_bound=1e9)


def test_warns_when_sampling_destabilises_the_loop():
    compiled = compile_diagram(_high_gain_loop(0.1))
    assert len(compiled.warnings) == 1
    assert "destabilises the loop" in compiled.warnings[0]
    assert "max |z| = 3.8" in compiled.warnings[0]
    assert compile_diagram(_high_gain_loop(0.001)).warnings == ()


@pytest.mark.parametrize("method", ["zoh", "foh", "tustin", "bilinear", "backward_diff",
                                    "matched"])
def test_every_discretisation_keeps_the_dc_gain(method):
    # G(s) = 2/(s + 1): every method but 'impulse' (which scales by dt) keeps G(0) = 2
    n = 2000
    diagram = Diagram(dt=0.01, n_steps=n, exogenous={"u": np.ones(n)},
                      elements=[LTIElement("g", control.tf([2.0], [1.0, 1.0]),
                                           (signal_sum("u"),), ("y",), method=method)],
                      record={"y": "y"})
    assert simulate_diagram(diagram).signals["y"][-1] == pytest.approx(2.0, abs=1e-7)


def test_unknown_discretisation_method_is_refused():
    diagram = Diagram(dt=0.01, n_steps=3, exogenous={"u": np.ones(3)},
                      elements=[LTIElement("g", control.tf([1.0], [1.0, 1.0]),
                                           (signal_sum("u"),), ("y",), method="euler")])
    with pytest.raises(TopologyError, match=r"element 'g': unknown discretisation method "
                                            r"'euler'"):
        compile_diagram(diagram)


def test_large_exogenous_signal_is_not_a_divergence():
    # a reference above the bound is open loop: only element outputs are tested
    n = 10
    diagram = Diagram(dt=0.1, n_steps=n, exogenous={"r": np.full(n, 50.0)},
                      elements=[LTIElement("g", control.tf(0.01, 1.0), (signal_sum("r"),),
                                           ("y",))],
                      record={"r": "r", "y": "y"}, divergence_bound=10.0)
    result = simulate_diagram(diagram)
    assert result.status == "ok"
    np.testing.assert_allclose(result.signals["y"], 0.5)


# ------------------------------------------------------------------------------------------------
# RLS elements in the ordering (the estimator itself: tests/test_rls.py)
# ------------------------------------------------------------------------------------------------


def _adaptive_loop(first_lag: int, n: int = 300) -> Diagram:
    """u = K (r − e), e = y − ŷ from an RLS on u; K has feedthrough (Tustin)."""
    from delaycomp.loop import RLSElement

    return Diagram(
        dt=0.01, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[
            RLSElement("rls", ((signal_sum("u"), 8),), signal_sum("y"), "y_hat", error="e",
                       first_lag=first_lag, forgetting=0.99),
            LTIElement("K", LEAD, (signal_sum("r", ("e", -1.0)),), ("u",), method="tustin"),
            DelayElement("delay", signal_sum("u"), "u_delayed", 0.03),
            LTIElement("plant", control.tf([1.0], [0.5, 1.0]), (signal_sum("u_delayed"),),
                       ("y",)),
        ],
        record={"u": "u", "y": "y", "y_hat": "y_hat", "e": "e"})


def test_algebraic_loop_through_rls_prediction_is_refused():
    # tap 0 of the regressor is u(k), which K computes from e(k) = y(k) − ŷ(k): a cycle
    with pytest.raises(TopologyError, match=r"algebraic loop .*RLS estimator 'rls' .*"
                                            r"first_lag = 1 removes that"):
        compile_diagram(_adaptive_loop(first_lag=0))


def test_rls_with_first_lag_breaks_the_loop_and_orders_its_error_after_the_target():
    compiled = compile_diagram(_adaptive_loop(first_lag=1))
    order = compiled.order
    # the estimator needs nothing of this step; its error waits for the plant output y
    assert order.index("rls/error") > order.index("plant")
    assert order.index("K") > order.index("rls/error")
    result = run_compiled(compiled)
    assert result.status == "ok"
    s = result.signals
    np.testing.assert_array_equal(s["e"], s["y"] - s["y_hat"])  # the same step's y
    assert np.all(np.isfinite(s["u"]))


def test_warm_runs_the_kernel_and_the_batched_frequency_kernels():
    # `make figures` calls it to fill numba's cache once; it must exercise the real kernels
    from delaycomp.analysis.frequency import BATCH_KERNELS
    from delaycomp.api import warm_kernels
    from delaycomp.sim import kernel

    assert warm_kernels() > 0.0
    assert kernel.step_loop.signatures  # compiled (or loaded) for the loop's argument types
    assert all(k.signatures for k in BATCH_KERNELS)  # both, continuous and discrete


# ------------------------------------------------------------------------------------------------
# The divergence bound watches loop signals, not an estimator's delay estimate in seconds
# ------------------------------------------------------------------------------------------------


def _delay_estimator(bound: float, tau: float = 3.0, n: int = 2000) -> Diagram:
    """y = x(t − τ) with x a square wave of amplitude 0.5; an FIR of x (80 taps at 50 ms)
    identifies y: its delay estimate tau_hat → τ = 3 s, above the bound of 1 on the signals."""
    from delaycomp.loop import RLSElement

    t = np.arange(n) * 0.01
    x = 0.5 * np.sign(np.sin(2 * np.pi * t / 4.0) + 1e-9)
    return Diagram(
        dt=0.01, n_steps=n, exogenous={"x": x},
        elements=[DelayElement("plant", signal_sum("x"), "y", tau),
                  RLSElement("rls", ((signal_sum("x"), 80),), signal_sum("y"), "y_hat",
                             error="e", tau_hat="tau_hat", every=5, forgetting=0.99,
                             p0=100.0)],
        record={"y": "y", "y_hat": "y_hat", "tau_hat": "tau_hat"}, divergence_bound=bound)


def test_a_delay_estimate_above_the_bound_is_no_divergence():
    compiled = compile_diagram(_delay_estimator(bound=1.0))
    assert compiled.unbounded == ("tau_hat",)
    # the signal table: exogenous, the loop signals (bounded), then the delay estimate
    assert compiled.signal_names[-1] == "tau_hat"
    assert compiled.n_bounded == len(compiled.signal_names) - 1
    result = run_compiled(compiled)
    assert result.status == "ok"
    assert result.signals["tau_hat"][-1] == pytest.approx(3.0, abs=0.05)
    assert np.max(np.abs(result.signals["y_hat"])) <= 1.0   # the loop signals obey the bound
    # the estimator's prediction is a loop signal (the target's units): still bounded
    tight = run_compiled(compile_diagram(_delay_estimator(bound=0.4)))
    assert tight.status == "diverged"
    assert tight.diverged_signal in ("y", "y_hat", "e")
    assert abs(tight.diverged_value) > 0.4


def test_a_non_finite_unbounded_signal_still_stops_the_run():
    # an output moved to the unbounded group (as tau_hat is): it passes the bound of 1 and
    # runs on until it overflows; inf stops the run there, named, with its value
    import dataclasses

    n = 200
    diagram = Diagram(
        dt=0.1, n_steps=n, exogenous={"r": np.ones(n)},
        elements=[LTIElement("g", control.tf([1.0], [1.0, -500.0]), (signal_sum("r"),), ("y",))],
        record={"y": "y"}, divergence_bound=1.0)
    bounded = run_compiled(compile_diagram(diagram))
    assert bounded.status == "diverged"
    assert bounded.diverged_signal == "y"
    assert bounded.diverged_value > 1.0
    assert bounded.n_steps < 3
    compiled = compile_diagram(diagram)
    unbounded = run_compiled(dataclasses.replace(compiled, n_bounded=compiled.exo.shape[1]))
    assert unbounded.status == "diverged"
    assert bounded.n_steps < unbounded.n_steps < 30
    assert np.isinf(unbounded.diverged_value)
    assert np.all(np.isfinite(unbounded.signals["y"]))
