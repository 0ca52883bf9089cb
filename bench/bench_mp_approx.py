"""Speed and optimum of the MP approximation (:mod:`delaycomp.design.mp_approx`).

For every factor ``N_P`` below: the **cold** design time (a fresh, empty design cache per run,
so nothing is reused) and the **warm** re-design time (``warm_start=`` the cold design, for
the factor with every root ×1.02), medians of ``--runs`` runs (warm: 3× as many, at least
15); the cost reached beside the cost and time of the trust-constr solver of commit 9bbfda7
(measured once on this machine, one process at a time); the magnitude drift at the band edge;
and the warm result's cost relative to a cold design of the moved factor.

``--scale`` measures what the thesis's weight ``exp(−10ω)`` costs the scale invariance: for a
single real zero ``z`` from 3 to 40 rad/s, the cost of the (s − 12.449088) design rescaled to
``z`` (:func:`~delaycomp.design.mp_approx.rescale_approximation`) against the re-optimised
design, and the time of a warm re-design from the rescaled one.

Run ``python bench/bench_mp_approx.py`` (add ``--scale``, ``--runs N``, ``--json FILE``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

try:
    import delaycomp  # noqa: F401
except ImportError:  # run from a checkout without `pip install -e .`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from delaycomp.design.mp_approx import mp_approximation, rescale_approximation

__all__ = ["CASES", "bench_case", "bench_scale", "main"]

Z = 12.449088  # eq. 5-8
CLI = {"min_leading": 0.1, "min_damping": 0.75}   # `delaycomp design mp-approx` defaults

#: name -> (roots of N_P, options, reference cost, reference time in s): the reference is the
#: trust-constr solver at commit 9bbfda7 (8 starts, maxiter 500), measured on this machine
#: (AMD EPYC, OpenBLAS), one process at a time.
CASES: dict[str, tuple[list[complex], dict[str, Any], float | None, float | None]] = {
    "s - 12.449088": ([Z], {}, 2.463476626425095e-05, 13.0),
    "s - 12.449088, |n2|>=0.1, zeta>=0.75": ([Z], CLI, 0.19770854161595725, 10.3),
    "s - 12.449088, n2=-0.183, zeta>=0.75": ([Z], {"fixed": {"n2": -0.183},
                                                   "min_damping": 0.75},
                                             0.6217354122891408, 10.1),
    "s - 3": ([3.0], {}, 2.8877162090759043e-05, 12.0),
    "(s - 25)(s - 40)": ([25.0, 40.0], {}, 0.11116777596513107, 10.1),
    "s^2 - 2s + 10": ([1 + 3j, 1 - 3j], {}, 0.00013313413728535797, 15.9),
    "(s^2 - 6s + 25)(s - 5)(s - 20)": ([3 + 4j, 3 - 4j, 5.0, 20.0], {}, 7.264708557655286,
                                       13.4),
    "s^2 - 2s + 10, 3/2, |n3|>=0.1, zeta>=0.75": ([1 + 3j, 1 - 3j],
                                                  {"num_degree": 3, "den_degree": 2, **CLI},
                                                  9.431450963e-05, 19.8),
    "(s - 25)(s - 40), 3/2, |n3|>=0.1, zeta>=0.75": ([25.0, 40.0],
                                                     {"num_degree": 3, "den_degree": 2, **CLI},
                                                     0.1535942943, 15.4),
    "(s^2 - 6s + 25)(s - 5)(s - 20), 5/4, |n5|>=0.1, zeta>=0.75": (
        [3 + 4j, 3 - 4j, 5.0, 20.0], {"num_degree": 5, "den_degree": 4, **CLI}, 0.9878488536,
        25.5),
}


def _n_p(roots: list[complex], scale: float = 1.0) -> tuple[float, ...]:
    return tuple(float(c) for c in np.real(np.poly(np.asarray(roots) * scale)))


def _median_time(fn: Callable[[], Any], runs: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bench_case(name: str, runs: int) -> dict[str, Any]:
    """Cold and warm times (median of ``runs``), costs and drift for one case of CASES."""
    roots, opts, ref_cost, ref_time = CASES[name]
    n_p = _n_p(roots)

    def cold() -> Any:
        with tempfile.TemporaryDirectory() as tmp:  # an empty design cache every run
            return mp_approximation(n_p, cache_dir=tmp, **opts)

    t_cold, a = _median_time(cold, runs)
    moved = _n_p(roots, 1.02)
    t_warm, b = _median_time(lambda: mp_approximation(moved, warm_start=a, cache_dir=False,
                                                      **opts), max(3 * runs, 15))
    b_cold = mp_approximation(moved, cache_dir=False, **opts)
    return {
        "case": name, "cold_s": t_cold, "warm_s": t_warm, "cost": a.cost,
        "reference_cost": ref_cost, "reference_time_s": ref_time,
        "converged": a.success, "satisfied": a.checks.satisfied,
        "warm_cost": b.cost, "warm_cold_cost": b_cold.cost,
        "drift_db": a.checks.max_magnitude_error_db,
        "drift_edge_db": a.checks.magnitude_error_db_at_edge,
        "num": list(a.num), "den": list(a.den),
    }


def bench_scale(opts: dict[str, Any], zs: np.ndarray) -> list[dict[str, Any]]:
    """Rescaled (s − 12.449088) design vs the re-optimised one for every ``z``."""
    base = mp_approximation((1.0, -Z), cache_dir=False, **opts)
    rows = []
    for z in zs:
        n_p = (1.0, -float(z))
        resc = rescale_approximation(base, n_p)
        t_opt, opt = _median_time(lambda n_p=n_p: mp_approximation(n_p, cache_dir=False,
                                                                   **opts), 1)
        t_warm, warm = _median_time(lambda n_p=n_p, resc=resc: mp_approximation(
            n_p, warm_start=resc, cache_dir=False, **opts), 5)
        rows.append({"z": float(z), "rescaled_cost": resc.cost, "optimum_cost": opt.cost,
                     "ratio": resc.cost / opt.cost, "rescaled_satisfied": resc.checks.satisfied,
                     "warm_cost": warm.cost, "warm_s": t_warm, "cold_s": t_opt})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per timing (median)")
    ap.add_argument("--scale", action="store_true", help="also the scale-invariance study")
    ap.add_argument("--cases", default=None, help="comma-separated substrings of case names")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers as JSON")
    args = ap.parse_args(argv)
    mp_approximation((1.0, -1.0), starts=1, cache_dir=False)  # imports, first allocations
    names = [n for n in CASES if args.cases is None
             or any(c.strip() in n for c in args.cases.split(","))]
    out: dict[str, Any] = {"cases": []}
    print(f"{'factor, options':58s} {'cold':>8s} {'warm':>7s}  {'cost':>12s} "
          f"{'9bbfda7':>12s} {'time':>6s}  {'edge':>7s}  warm vs cold at ×1.02")
    for name in names:
        r = bench_case(name, args.runs)
        out["cases"].append(r)
        ref = "—" if r["reference_cost"] is None else f"{r['reference_cost']:.7g}"
        ref_t = "—" if r["reference_time_s"] is None else f"{r['reference_time_s']:.1f}s"
        rel = (r["warm_cost"] - r["warm_cold_cost"]) / r["warm_cold_cost"]
        print(f"{name:58s} {1e3 * r['cold_s']:6.0f}ms {1e3 * r['warm_s']:5.1f}ms  "
              f"{r['cost']:12.7g} {ref:>12s} {ref_t:>6s}  {r['drift_edge_db']:+6.2f}dB  {rel:+.1e}"
              + ("" if r["converged"] and r["satisfied"] else "  (not converged)"))
    if args.scale:
        zs = np.geomspace(3.0, 40.0, 12)
        for label, opts in (("default weights, causal optimum", {}),
                            ("|n2| >= 0.1, zeta >= 0.75", CLI),
                            ("n2 = -0.183, zeta >= 0.75", {"fixed": {"n2": -0.183},
                                                            "min_damping": 0.75})):
            rows = bench_scale(opts, zs)
            out.setdefault("scale", {})[label] = rows
            print(f"\nscale invariance, {label}: rescaled from z = {Z} vs re-optimised")
            print(f"{'z':>8s} {'rescaled':>12s} {'optimum':>12s} {'ratio':>8s} "
                  f"{'warm':>7s} {'cold':>7s}")
            for r in rows:
                print(f"{r['z']:8.3f} {r['rescaled_cost']:12.6g} {r['optimum_cost']:12.6g} "
                      f"{r['ratio']:8.4f} {1e3 * r['warm_s']:5.1f}ms {1e3 * r['cold_s']:5.0f}ms")
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
