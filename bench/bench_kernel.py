"""Speed of the simulation kernel on the thesis fig. 6.8 loop (``make bench``).

The loop (thesis ch. 6.3, fig. 6.8): Tower Trainer 60 plant (eq. 5-1, ZOH), H∞ controller
(Tustin), a 10 s input delay, a unit reference step, 200 s at dt = 1 ms (200 000 steps)::

    e = r − y,   u = K e,   plant input = u(t − 10 s) + d,   y = P (plant input)

It is timed four ways:

* **ours, cold** — the first call in a fresh process with an empty numba cache (the kernel is
  compiled), and with the on-disk cache already filled (the kernel is loaded);
* **ours, warm** — best of ``repeats`` calls once the kernel is in the process;
* **hand-fused** — the same discretised matrices stepped by a loop written for exactly this
  loop (:func:`hand_fused_loop`, numba). It does the same arithmetic in the same order as the
  kernel, so its trace is bit-identical to ours (printed as a check);
* **numpy** — the same loop with numpy matrix-vector products per step, run for fewer steps and
  extrapolated.

The issue's target is ours (warm) / hand-fused ≥ 0.5. Thread settings (``OPENBLAS_NUM_THREADS``
…) are left as the environment has them.

With the delay the loop is unstable (the thesis's point: "the system response loses its
stability"); ``|y|`` reaches ≈ 2e6 by 200 s, so the bench diagram raises the divergence bound to
1e12 to time all 200 000 steps.

``bench_kernel(diagram_builder)`` times any diagram builder the same way (e.g. one that goes
through the scenario path); the hand-fused and numpy baselines always step the fig. 6.8
matrices, so the ratios mean something only when the builder builds that same loop.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import control
import numba
import numpy as np
import scipy.signal

try:
    import delaycomp  # noqa: F401
except ImportError:  # run from a checkout without `pip install -e .`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from delaycomp.loop import DelayElement, Diagram, LTIElement, signal_sum
from delaycomp.sim import compile_diagram, run_compiled
from delaycomp.sim import kernel as sim_kernel

__all__ = [
    "DT",
    "PLANT_DEN",
    "PLANT_NUM",
    "TAU",
    "T_END",
    "bench_kernel",
    "fig6_8_controller",
    "fig6_8_diagram",
    "hand_fused_loop",
    "numpy_loop",
]

#: Thesis eq. 5-1: elevator angle (rad) → altitude, descending powers of s.
PLANT_NUM = (-34.16, -144.4, 7047.0, 557.2)
PLANT_DEN = (1.0, 13.18, 95.93, 14.61, 31.94, 0.0)
DT = 1e-3      # s
T_END = 200.0  # s
TAU = 10.0     # s
#: Divergence bound of the bench diagram: high enough for the unstable delayed loop to run 200 s.
BENCH_BOUND = 1e12


# ------------------------------------------------------------------------------------------------
# The loop
# ------------------------------------------------------------------------------------------------


def fig6_8_controller(dt: float = DT) -> tuple[control.StateSpace, str, str]:
    """Controller of the fig. 6.8 loop.

    Returns
    -------
    controller : control.StateSpace
        Continuous (to be discretised by ``method``) or discrete at ``dt``.
    method : str
        Discretisation method for a continuous controller (``"tustin"``).
    source : str
        Where it came from, printed with the results.
    """
    try:
        from delaycomp.design.hinf import tower_trainer_design

        K = tower_trainer_design().controller
    except Exception as exc:  # any failure of the other module: fall back, and say so
        return _fallback_controller(), "tustin", (
            f"FALLBACK 9th-order controller (delaycomp.design.hinf unavailable: "
            f"{type(exc).__name__}: {exc})")
    if K.isdtime() and not math.isclose(float(K.dt), dt, rel_tol=1e-9):
        return _fallback_controller(), "tustin", (
            f"FALLBACK 9th-order controller (the H∞ controller is discrete at {K.dt} s, the "
            f"loop runs at {dt} s)")
    return K, "tustin", f"delaycomp.design.hinf.tower_trainer_design() ({K.nstates} states)"


def _fallback_controller() -> control.StateSpace:
    """A stable 9th-order controller that stabilises the delay-free loop.

    Gain 1e-3, a notch on the lightly damped plant mode (−0.054 ± 0.58j rad/s), a lead and a
    6th-order Butterworth roll-off at 30 rad/s: 2 + 1 + 6 = 9 states. Delay-free loop: gain
    margin ≈ 17, phase margin ≈ 100°, closed-loop poles in Re s ≤ −0.014 rad/s.
    """
    s = control.tf("s")
    w0 = 0.58
    notch = (s**2 + 2 * 0.1 * w0 * s + w0**2) / (s**2 + 2 * 0.7 * w0 * s + w0**2)
    lead = (s / 0.3 + 1) / (s / 3.0 + 1)
    rolloff = control.tf(1, 1)
    for zeta in (0.26, 0.71, 0.97):  # 6th-order Butterworth at 30 rad/s
        rolloff = rolloff * (30.0**2 / (s**2 + 2 * zeta * 30.0 * s + 30.0**2))
    return control.ss(1e-3 * notch * lead * rolloff)


def fig6_8_diagram(dt: float = DT, t_end: float = T_END, tau: float = TAU) -> Diagram:
    """The fig. 6.8 loop as a :class:`~delaycomp.loop.Diagram` (records y and u)."""
    n = round(t_end / dt)
    K, method, _ = fig6_8_controller(dt)
    plant = control.tf(list(PLANT_NUM), list(PLANT_DEN))
    return Diagram(
        dt=dt,
        n_steps=n,
        exogenous={"r": np.ones(n), "d": np.zeros(n)},
        elements=[
            LTIElement("controller", K, (signal_sum("r", ("y", -1.0)),), ("u",), method=method),
            DelayElement("delay", signal_sum("u"), "u_delayed", tau),
            LTIElement("plant", plant, (signal_sum("u_delayed", "d"),), ("y",), method="zoh"),
        ],
        record={"y": "y", "u": "u"},
        units={"y": "m", "u": "rad"},
        divergence_bound=BENCH_BOUND,
    )


def _discrete_matrices(dt: float = DT) -> dict[str, np.ndarray]:
    """Plant (ZOH) and controller (Tustin or as given) matrices, discretised as the compiler does."""
    # companion-form realisation, as the compiler (and delaycomp.blocks.lti.tf_to_ss) make it
    P = scipy.signal.tf2ss(np.asarray(PLANT_NUM), np.asarray(PLANT_DEN))
    Ap, Bp, Cp, _, _ = scipy.signal.cont2discrete(P, dt, method="zoh")
    K, _, _ = fig6_8_controller(dt)
    K = control.ss(K)
    if K.isdtime():
        Ak, Bk, Ck, Dk = K.A, K.B, K.C, K.D
    else:
        Ak, Bk, Ck, Dk, _ = scipy.signal.cont2discrete((K.A, K.B, K.C, K.D), dt,
                                                       method="bilinear")
    return {name: np.ascontiguousarray(m, dtype=float)
            for name, m in zip(("Ap", "Bp", "Cp", "Ak", "Bk", "Ck", "Dk"),
                               (Ap, Bp, Cp, Ak, Bk, Ck, Dk), strict=True)}


# ------------------------------------------------------------------------------------------------
# Baselines
# ------------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def hand_fused_loop(Ap, Bp, Cp, Ak, Bk, Ck, Dk, n_delay, r, d, bound, y_out, u_out):
    """The fig. 6.8 loop written out by hand: SISO plant and controller, whole-sample delay.

    Returns the number of steps completed (stops like the kernel when ``|y|`` or ``|u|``
    leaves the bound).
    """
    n = r.shape[0]
    nxp = Ap.shape[0]
    nxk = Ak.shape[0]
    xp = np.zeros(nxp)
    xk = np.zeros(nxk)
    tp = np.zeros(nxp)
    tk = np.zeros(nxk)
    buf = np.zeros(n_delay)  # u[k - n_delay] sits in slot k % n_delay until step k reads it
    for k in range(n):
        y = 0.0
        for i in range(nxp):
            y += Cp[0, i] * xp[i]
        e = r[k] - y
        u = 0.0
        for i in range(nxk):
            u += Ck[0, i] * xk[i]
        u += Dk[0, 0] * e
        slot = k % n_delay
        u_delayed = buf[slot]
        buf[slot] = u
        up = u_delayed + d[k]
        if not (abs(y) <= bound and abs(u) <= bound):
            return k
        y_out[k] = y
        u_out[k] = u
        for i in range(nxp):
            acc = 0.0
            for j in range(nxp):
                acc += Ap[i, j] * xp[j]
            tp[i] = acc + Bp[i, 0] * up
        for i in range(nxk):
            acc = 0.0
            for j in range(nxk):
                acc += Ak[i, j] * xk[j]
            tk[i] = acc + Bk[i, 0] * e
        xp[:] = tp
        xk[:] = tk
    return n


def numpy_loop(m: dict[str, np.ndarray], n_delay: int, r: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The same loop with numpy matrix-vector products per step (the pre-kernel way)."""
    xp = np.zeros(m["Ap"].shape[0])
    xk = np.zeros(m["Ak"].shape[0])
    buf = np.zeros(n_delay)
    y_out = np.zeros(r.shape[0])
    Ap, Bp, Cp = m["Ap"], m["Bp"][:, 0], m["Cp"][0]
    Ak, Bk, Ck, Dk = m["Ak"], m["Bk"][:, 0], m["Ck"][0], float(m["Dk"][0, 0])
    for k in range(r.shape[0]):
        y = Cp @ xp
        e = r[k] - y
        u = Ck @ xk + Dk * e
        slot = k % n_delay
        up = buf[slot] + d[k]
        buf[slot] = u
        y_out[k] = y
        xp = Ap @ xp + Bp * up
        xk = Ak @ xk + Bk * e
    return y_out


# ------------------------------------------------------------------------------------------------
# Timing
# ------------------------------------------------------------------------------------------------


def _child(builder_ref: str | None) -> None:
    """Fresh-process measurement (``--child``): prints one JSON line."""
    t0 = time.perf_counter()
    builder = _resolve(builder_ref) if builder_ref else fig6_8_diagram
    diagram = builder()
    t1 = time.perf_counter()
    compiled = compile_diagram(diagram)
    first = run_compiled(compiled)
    warm = run_compiled(compiled)
    print(json.dumps({
        "build_s": t1 - t0, "compile_s": compiled.compile_s, "jit_s": first.jit_s,
        "first_run_s": first.run_s, "second_run_s": warm.run_s, "n_steps": first.n_steps,
        "cache_dir": os.environ.get("NUMBA_CACHE_DIR", "(default)"),
    }))


def _resolve(ref: str) -> Callable[[], Diagram]:
    import importlib

    module, _, name = ref.partition(":")
    obj = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj


def _fresh_process(builder_ref: str | None, *, empty_cache: bool) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child"]
    if builder_ref:
        cmd += ["--builder", builder_ref]
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="delaycomp-numba-") as cache:
        if empty_cache:
            env["NUMBA_CACHE_DIR"] = cache
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"bench child failed ({proc.returncode}):\n{proc.stderr}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result["process_wall_s"] = wall
    return result


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_kernel(diagram_builder: Callable[[], Diagram] | None = None, *, repeats: int = 5,
                 numpy_steps: int = 20_000, cold: bool = True) -> dict:
    """Time the kernel on a diagram against the hand-fused and numpy baselines.

    Parameters
    ----------
    diagram_builder : callable, optional
        Returns the :class:`Diagram` to time; default :func:`fig6_8_diagram`. For the cold
        (fresh-process) numbers it must be importable as ``module:qualname``; otherwise they
        are skipped.
    repeats : int
        Warm timings are the best of this many calls.
    numpy_steps : int
        Steps of the numpy loop (its rate is extrapolated).
    cold : bool
        Also run the two fresh-process measurements (empty numba cache; filled cache).

    Returns
    -------
    dict
        ``n_steps``, ``controller``, ``compile_s``, ``warm_run_s``, ``*_steps_per_s`` for
        ``ours``, ``hand_fused``, ``numpy``; ``ratio_vs_hand_fused`` (target ≥ 0.5);
        ``max_rel_diff_vs_hand_fused``; ``cold_empty_cache`` / ``cold_cached`` (dicts with
        ``jit_s``, ``first_run_s`` …) when measured.
    """
    builder = diagram_builder or fig6_8_diagram
    results: dict = {}

    # ---- ours, warm ----------------------------------------------------------------------
    diagram = builder()
    compiled = compile_diagram(diagram)
    first = run_compiled(compiled)  # brings the kernel into this process
    ours_s = _best(lambda: run_compiled(compiled), repeats)
    result = run_compiled(compiled)
    n_ours = result.n_steps
    results.update(
        n_steps=diagram.n_steps, n_steps_run=n_ours, status=result.status,
        compile_s=compiled.compile_s, jit_s_this_process=first.jit_s,
        warm_run_s=min(ours_s, result.run_s), kernel_signatures=len(sim_kernel.step_loop.signatures),
        warnings=list(compiled.warnings),
    )
    # run_s (the kernel call alone) is the fair figure; ours_s adds allocation of the result
    results["ours_steps_per_s"] = n_ours / results["warm_run_s"]
    results["ours_steps_per_s_incl_alloc"] = n_ours / ours_s

    # ---- hand-fused and numpy baselines on the fig. 6.8 matrices ---------------------------
    m = _discrete_matrices(DT)
    _, _, results["controller"] = fig6_8_controller(DT)
    n = round(T_END / DT)
    n_delay = round(TAU / DT)
    r, d = np.ones(n), np.zeros(n)
    y_hf, u_hf = np.zeros(n), np.zeros(n)

    def hand() -> int:
        return hand_fused_loop(m["Ap"], m["Bp"], m["Cp"], m["Ak"], m["Bk"], m["Ck"], m["Dk"],
                               n_delay, r, d, BENCH_BOUND, y_hf, u_hf)

    n_hf = hand()  # compile / load
    hf_s = _best(hand, repeats)
    results["hand_fused_steps_per_s"] = n_hf / hf_s
    results["ratio_vs_hand_fused"] = results["ours_steps_per_s"] / results["hand_fused_steps_per_s"]
    if diagram_builder is None or "y" in result.signals:
        y = result.signals.get("y")
        if y is not None and y.shape[0] == n_hf:
            results["max_rel_diff_vs_hand_fused"] = float(
                np.max(np.abs(y - y_hf[:n_hf])) / max(np.max(np.abs(y_hf[:n_hf])), 1e-300))

    steps = min(numpy_steps, n)
    np_s = _best(lambda: numpy_loop(m, n_delay, r[:steps], d[:steps]), max(1, repeats // 2))
    y_np = numpy_loop(m, n_delay, r[:steps], d[:steps])
    results["numpy_max_rel_diff_vs_hand_fused"] = float(
        np.max(np.abs(y_np - y_hf[:steps])) / max(np.max(np.abs(y_hf[:steps])), 1e-300))
    results["numpy_steps_per_s"] = steps / np_s
    results["numpy_steps_timed"] = steps
    results["ratio_vs_numpy"] = results["ours_steps_per_s"] / results["numpy_steps_per_s"]

    # ---- ours, first call in a fresh process ------------------------------------------------
    if cold:
        ref = None
        if diagram_builder is not None:
            mod = getattr(diagram_builder, "__module__", "__main__")
            qual = getattr(diagram_builder, "__qualname__", "<lambda>")
            ref = None if mod == "__main__" or "<" in qual else f"{mod}:{qual}"
        if diagram_builder is None or ref is not None:
            results["cold_empty_cache"] = _fresh_process(ref, empty_cache=True)
            results["cold_cached"] = _fresh_process(ref, empty_cache=False)
        else:
            results["cold_skipped"] = "diagram_builder is not importable as module:qualname"
    return results


def _report(res: dict) -> str:
    def rate(x: float) -> str:
        return f"{x / 1e6:8.3f} M steps/s" if x >= 1e5 else f"{x / 1e3:8.1f} k steps/s"

    lines = [
        "delaycomp kernel bench — thesis fig. 6.8 loop "
        f"({res['n_steps']} steps, dt = {DT * 1e3:g} ms, tau = {TAU:g} s)",
        f"  controller: {res['controller']}",
        f"  status: {res['status']} after {res['n_steps_run']} steps "
        f"(divergence bound {BENCH_BOUND:g}); compile_diagram {res['compile_s'] * 1e3:.1f} ms",
    ]
    for key, label in (("cold_empty_cache", "fresh process, empty numba cache"),
                       ("cold_cached", "fresh process, numba cache on disk")):
        if key in res:
            c = res[key]
            lines.append(f"  ours, {label}: kernel compile/load {c['jit_s']:.3f} s + first run "
                         f"{c['first_run_s']:.4f} s (second run {c['second_run_s']:.4f} s; "
                         f"process {c['process_wall_s']:.1f} s)")
    lines += [
        f"  ours, warm:        {rate(res['ours_steps_per_s'])}   "
        f"({res['warm_run_s'] * 1e3:.1f} ms per 200 s case)",
        f"  hand-fused numba:  {rate(res['hand_fused_steps_per_s'])}",
        f"  numpy per step:    {rate(res['numpy_steps_per_s'])}   "
        f"(timed {res['numpy_steps_timed']} steps, extrapolated)",
        f"  ours / hand-fused: {res['ratio_vs_hand_fused']:.2f}   (target >= 0.5)",
        f"  ours / numpy:      {res['ratio_vs_numpy']:.0f}x",
    ]
    if "max_rel_diff_vs_hand_fused" in res:
        lines.append(f"  same trajectory: max |y_ours - y_hand| / max |y| = "
                     f"{res['max_rel_diff_vs_hand_fused']:.1e}; numpy vs hand-fused "
                     f"{res['numpy_max_rel_diff_vs_hand_fused']:.1e}")
    for w in res["warnings"]:
        lines.append(f"  compiler warning: {w}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--builder", default=None, help="diagram builder as module:qualname")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-cold", action="store_true", help="skip the fresh-process timings")
    parser.add_argument("--json", action="store_true", help="print the result dict as JSON")
    args = parser.parse_args(argv)
    if args.child:
        _child(args.builder)
        return 0
    builder = _resolve(args.builder) if args.builder else None
    res = bench_kernel(builder, repeats=args.repeats, cold=not args.no_cold)
    print(json.dumps(res, indent=2) if args.json else _report(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
