"""Cost of one step of each step object of :mod:`delaycomp.online` (``make bench``).

Each object is built from a shipped case and fed the r and y_meas the simulator recorded for it
(so its signals are those of a real run), ``steps`` steps per repeat from ``reset()``; printed:
the median over the repeats of µs per step, and from one more pass timed step by step the 99th
percentile and the largest single step. The Plant is timed as ``measure()`` + ``apply(u)``.

The issue's target: the adaptive Smith predictor with n = 242 taps (Fig 6.9: tau_max 12 s at
50 ms, the exact RLS) must fit its 50 ms period with a wide margin — printed as the period over
its worst single step.

Also printed: one bare kernel call on the H∞ controller's loop (``step_loop(k, k + 1, …)`` with
the arguments prebuilt), the part of a step that is numba's dispatch of ~40 arguments.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

try:
    import delaycomp  # noqa: F401
except ImportError:  # run from a checkout without `pip install -e .`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from delaycomp.api import load_scenario, simulate
from delaycomp.loop import build_case, cut_loop
from delaycomp.online import Controller, Plant
from delaycomp.sim import allocate_state, compile_diagram
from delaycomp.sim.kernel import STEP_FULL, step_loop

ROOT = Path(__file__).resolve().parents[1]

#: label → (config, case)
OBJECTS = {
    "H∞ controller alone (fig 6.8, τ = 10 s)": ("fig6_8", "tau10"),
    "classical SP (sp_baselines ideal_sp)": ("sp_baselines", "ideal_sp"),
    "CDOB (sp_baselines cdob_mp)": ("sp_baselines", "cdob_mp"),
    "adaptive SP, n = 242 (fig 6.9)": ("fig6_9", "adaptive_sp"),
    "NMP-DOB at the plant (fig 5.10)": ("fig5_10", "dob"),
    "NMP-DOB + adaptive SP, actuator side (fig 7.6)": ("fig7_6", "dob_adaptive_sp"),
    "online NMP-DOB (online_nmp_dob online)": ("online_nmp_dob", "online"),
}
ADAPTIVE = "adaptive SP, n = 242 (fig 6.9)"
PLANT = ("fig7_6", "dob")
PERIOD_S = 0.05  # the adaptive SP's loop period


def _stats(step, steps: int, repeats: int, reset) -> dict:
    per = []
    for _ in range(repeats):
        reset()
        t0 = time.perf_counter()
        for k in range(steps):
            step(k)
        per.append((time.perf_counter() - t0) / steps * 1e6)
    reset()
    single = np.empty(steps)
    clock = time.perf_counter_ns
    for k in range(steps):
        t0 = clock()
        step(k)
        single[k] = (clock() - t0) / 1e3
    return {"us_per_step": statistics.median(per), "us_p99": float(np.percentile(single, 99)),
            "us_max": float(single.max()), "steps": steps, "repeats": repeats}


def bench(steps: int, repeats: int) -> dict:
    results: dict = {}
    for label, (config, case) in OBJECTS.items():
        src = ROOT / "configs" / f"{config}.yaml"
        run = simulate(src).cases[case]
        r, y = run.signals["r"], run.signals["y_meas"]
        c = Controller.from_scenario(src, case)
        n = min(steps, r.size)
        c.step(r[0], y[0])  # the kernel loaded (numba's cache) before timing
        res = _stats(lambda k, c=c, r=r, y=y: c.step(r[k], y[k]), n, repeats, c.reset)
        results[label] = res
    config, case = PLANT
    p = Plant.from_scenario(ROOT / "configs" / f"{config}.yaml", case)
    u = simulate(ROOT / "configs" / f"{config}.yaml").cases[case].signals["u"]
    n = min(steps, p.horizon or steps, u.size)

    def plant_step(k, p=p):
        p.measure()
        p.apply(u[k])

    results[f"Plant (fig 7.6 {case}, measure + apply)"] = _stats(plant_step, n, repeats, p.reset)
    # a bare kernel call: the dispatch of its arguments on a loop with almost no work
    scenario = load_scenario(ROOT / "configs" / "fig6_8.yaml")
    compiled = compile_diagram(cut_loop(build_case(scenario.cases["tau10"])).controller)
    args = tuple(allocate_state(compiled, steps=1).values())
    results["bare kernel call (H∞ loop)"] = _stats(
        lambda k: step_loop(k, k + 1, STEP_FULL, *args), steps, repeats, lambda: None)
    a = results[ADAPTIVE]
    results["adaptive_sp_budget"] = {
        "period_ms": PERIOD_S * 1e3,
        "period_over_median_step": PERIOD_S * 1e6 / a["us_per_step"],
        "period_over_worst_step": PERIOD_S * 1e6 / a["us_max"]}
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="print the result dict as JSON")
    args = parser.parse_args()
    res = bench(args.steps, args.repeats)
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{'object':52s} {'µs/step':>9s} {'p99 µs':>9s} {'max µs':>9s}")
    for label, r in res.items():
        if "us_per_step" in r:
            print(f"{label:52s} {r['us_per_step']:9.2f} {r['us_p99']:9.2f} {r['us_max']:9.1f}")
    b = res["adaptive_sp_budget"]
    print(f"adaptive SP (n = 242) against its {b['period_ms']:g} ms period: period / median step "
          f"= {b['period_over_median_step']:.0f}×, period / worst step = "
          f"{b['period_over_worst_step']:.0f}×")


if __name__ == "__main__":
    main()
