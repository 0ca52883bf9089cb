"""Speed of the batched frequency-domain sweep (``make bench``), and of time sweeps on workers.

The problem (thesis Fig 5.4 at scale): the nominal H∞ loop L = P_i·K for 10 000 plants whose
nonzero coefficients are perturbed by ±10 % (uniform), on 2000 log-spaced frequencies from 1e-3
to 1e4 rad/s. Timed in one run:

* **ours** — :mod:`delaycomp.sweeps.frequency`: every P_i(jω) by one numba Horner kernel
  (``batch_frequency_response``) times K(jω) evaluated once (the responses, i.e. the Nyquist
  curves), then ``batch_margins`` (crossings on the grid, refined by a local parabola);
  closed-loop stability of all samples from one batched ``numpy.linalg.eigvals`` is timed
  separately. Target: responses + margins of 10 000 plants under 1 s.
* **python-control, per plant** — ``control.frequency_response`` and
  ``control.stability_margins`` of each ``series(K, P_i)``, on a subset, extrapolated to
  10 000 plants.

Accuracy is printed beside the times: the batched margins against
:func:`delaycomp.analysis.margins.loop_margins` (exact crossings, brentq) and against
python-control on the subset.

With ``--workers`` (default on) a time-domain sweep of configs/fig5_9.yaml (case
``controller``, 100 s at 10 ms) is run in-process and on every core, and the speed-up printed
(the machine is shared: the number is reported, not gated).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:
    import delaycomp  # noqa: F401
except ImportError:  # run from a checkout without `pip install -e .`
    sys.path.insert(0, str(ROOT))

__all__ = ["bench_frequency", "bench_workers", "main"]


def _plan(n: int, n_omega: int):
    from delaycomp.sweeps.study import load_sweep

    _sc, plan = load_sweep(ROOT / "configs" / "fig5_4.yaml", n=n,
                           overrides=[f"analysis.n_omega={n_omega}"])
    return plan


def bench_frequency(n: int = 10_000, n_omega: int = 2000, subset: int = 40,
                    repeat: int = 3) -> dict:
    """Time ours against python-control per plant; return the numbers (s, dB, deg)."""
    import control

    from delaycomp.analysis.frequency import batch_frequency_response, frequency_response
    from delaycomp.analysis.margins import batch_margins, loop_margins
    from delaycomp.blocks.lti import tf_to_ss
    from delaycomp.loop import build_case
    from delaycomp.sweeps.frequency import (
        analysis_grid,
        closed_loop_stable,
        loop_factor,
        sample_coefficients,
    )
    from delaycomp.sweeps.samples import case_from_spec

    t0 = time.perf_counter()
    plan = _plan(n, n_omega)
    t_plan = time.perf_counter() - t0
    cp = plan.cases[0]
    nominal = case_from_spec(cp.name, cp.spec)
    built = build_case(nominal)
    omega = analysis_grid(nominal.analysis)
    factor = loop_factor(cp, built, omega)
    num, den = sample_coefficients(plan, cp)
    # warm the numba kernels (compile or load from cache) outside the timing
    Fw = frequency_response(factor.system, omega)
    batch_margins(batch_frequency_response(num[:2], den[:2], omega) * Fw, omega)

    best = {"responses_s": np.inf, "margins_s": np.inf, "stability_s": np.inf}
    for _ in range(repeat):
        ta = time.perf_counter()
        Fw = frequency_response(factor.system, omega)
        H = batch_frequency_response(num, den, omega)
        H *= Fw
        tb = time.perf_counter()
        bm = batch_margins(H, omega)
        tc = time.perf_counter()
        stable = closed_loop_stable(num, den, factor)
        td = time.perf_counter()
        best["responses_s"] = min(best["responses_s"], tb - ta)
        best["margins_s"] = min(best["margins_s"], tc - tb)
        best["stability_s"] = min(best["stability_s"], td - tc)
    del H

    # python-control, per plant, on a subset
    # (as transfer functions: python-control's fastest per-plant path; K converted once)
    K = control.tf(factor.system)
    idx = np.linspace(0, n - 1, subset).astype(int)
    loops = [control.tf(num[i], den[i]) * K for i in idx]
    ta = time.perf_counter()
    for L in loops:
        control.frequency_response(L, omega)
    tb = time.perf_counter()
    pc = [control.stability_margins(L) for L in loops]
    tc = time.perf_counter()
    exact = [loop_margins(control.series(factor.system, tf_to_ss(num[i], den[i])))
             for i in idx]
    te = time.perf_counter()
    gm_ours, pm_ours = bm.gm_db[idx], bm.pm_deg[idx]
    gm_exact = np.array([m.gm_db for m in exact])
    pm_exact = np.array([m.pm_deg for m in exact])
    gm_pc = np.array([20 * np.log10(m[0]) for m in pc])
    pm_pc = np.array([m[1] for m in pc])
    scale = n / subset
    return {
        "n_plants": n, "n_omega": n_omega, "subset": subset, "plan_s": t_plan, **best,
        "ours_nyquist_margins_s": best["responses_s"] + best["margins_s"],
        "python_control_responses_s": (tb - ta) * scale,
        "python_control_margins_s": (tc - tb) * scale,
        "loop_margins_s": (te - tc) * scale,
        "unstable_share": float(1.0 - stable.mean()),
        "max_dgm_vs_loop_margins_db": float(np.max(np.abs(gm_ours - gm_exact))),
        "max_dpm_vs_loop_margins_deg": float(np.max(np.abs(pm_ours - pm_exact))),
        "max_dgm_vs_python_control_db": float(np.max(np.abs(gm_ours - gm_pc))),
        "max_dpm_vs_python_control_deg": float(np.max(np.abs(pm_ours - pm_pc))),
    }


def bench_workers(n: int = 2000) -> dict:
    """A time sweep in-process and on all cores: wall times and speed-up."""
    from delaycomp.api import run_sweep
    from delaycomp.sweeps.execute import default_workers

    cfg = ROOT / "configs" / "fig5_9.yaml"
    over = ["sweep.cases=[controller]", "sweep.record.every=10"]
    cores = default_workers()
    out = {"n_samples": n, "cores": cores}
    with tempfile.TemporaryDirectory() as tmp:
        run_sweep(cfg, n=4, workers=1, overrides=over, out_dir=Path(tmp) / "warm", plot=False)
        for w in sorted({1, cores}):
            t0 = time.perf_counter()
            res = run_sweep(cfg, n=n, workers=w, overrides=over, out_dir=Path(tmp) / f"w{w}",
                            plot=False)
            out[f"wall_s_{w}"] = time.perf_counter() - t0
            out[f"samples_s_{w}"] = res.timing["samples_s"]
    out["speedup"] = out["wall_s_1"] / out[f"wall_s_{cores}"]
    out["speedup_samples_only"] = out["samples_s_1"] / out[f"samples_s_{cores}"]
    return out


def _report(f: dict, w: dict | None) -> str:
    speedup = ((f["python_control_responses_s"] + f["python_control_margins_s"])
               / f["ours_nyquist_margins_s"])
    lines = [
        f"frequency sweep: {f['n_plants']} plants × {f['n_omega']} frequencies (fig 5.4 loop)",
        f"  ours: responses {f['responses_s']:.3f} s + margins {f['margins_s']:.3f} s = "
        f"{f['ours_nyquist_margins_s']:.3f} s (target < 1 s); closed-loop stability "
        f"(batched eigenvalues) {f['stability_s']:.3f} s; plan (sampling) {f['plan_s']:.2f} s",
        f"  python-control per plant (×{f['n_plants'] // f['subset']} from {f['subset']}): "
        f"responses {f['python_control_responses_s']:.1f} s, stability_margins "
        f"{f['python_control_margins_s']:.1f} s; loop_margins {f['loop_margins_s']:.1f} s",
        f"  speed-up: {speedup:.0f}× (responses + margins)",
        f"  accuracy: |ΔGM| ≤ {f['max_dgm_vs_loop_margins_db']:.1e} dB, |ΔPM| ≤ "
        f"{f['max_dpm_vs_loop_margins_deg']:.1e}° against loop_margins; "
        f"{f['max_dgm_vs_python_control_db']:.1e} dB / {f['max_dpm_vs_python_control_deg']:.1e}° "
        f"against python-control",
        f"  unstable share of the 10 000: {100 * f['unstable_share']:.2f} %",
    ]
    if w:
        cores = w["cores"]
        wall = w[f"wall_s_{cores}"]
        lines += [
            f"time sweep: {w['n_samples']} samples of fig 5.9 (100 s at 10 ms) on {cores} cores",
            f"  1 worker {w['wall_s_1']:.2f} s, {cores} workers {wall:.2f} s: speed-up "
            f"{w['speedup']:.2f}× ({w['speedup_samples_only']:.2f}× without the plan and "
            "nominal run)",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=10_000, help="perturbed plants")
    parser.add_argument("--omega", type=int, default=2000, help="frequencies")
    parser.add_argument("--subset", type=int, default=40, help="plants timed per plant")
    parser.add_argument("--no-workers", action="store_true", help="skip the time sweep")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)
    f = bench_frequency(args.n, args.omega, args.subset)
    w = None if args.no_workers else bench_workers()
    print(json.dumps({"frequency": f, "workers": w}, indent=2) if args.json else _report(f, w))
    return 0


if __name__ == "__main__":
    sys.exit(main())
