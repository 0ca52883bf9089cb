"""Simulate a scenario: every case built, compiled, run in the kernel, analysed.

>>> from delaycomp import load_scenario, simulate
>>> result = simulate(load_scenario("configs/fig6_8.yaml"))
>>> result.cases["tau10"].status
'diverged'

A case that diverges is a result (status ``diverged``, time kept); the other cases still run.
"""

from __future__ import annotations

import time

import control
import numpy as np

from .analysis.frequency import frequency_response
from .analysis.margins import loop_margins
from .analysis.metrics import rms, step_metrics
from .errors import DesignError, SimulationError, TopologyError
from .loop import build_case
from .results import CaseResult, Margins, SimResult
from .sim import compile_diagram, run_compiled

__all__ = ["loop_analysis", "simulate", "simulate_case"]


def loop_analysis(L, delay: float, analysis, *, margins: bool = True) -> tuple[Margins | None,
                                                                              dict]:
    """Margins and frequency response of the open loop L(s)·e^(−sτ) (continuous model).

    Returns ``(margins, frequency)``: :class:`~delaycomp.results.Margins` (None when not asked
    for) and ``{"omega": rad/s, "L": complex}`` on the case's analysis grid.
    """
    omega = np.logspace(np.log10(analysis.omega_min), np.log10(analysis.omega_max),
                        analysis.n_omega)
    if not margins:
        # not a loop (e.g. Fig 5.5's improper polynomials): evaluate num/den directly
        tf = control.tf(L)
        s = 1j * omega
        resp = (np.polyval(np.ravel(tf.num[0][0]), s) / np.polyval(np.ravel(tf.den[0][0]), s)
                * np.exp(-s * delay))
        return None, {"omega": omega, "L": resp}
    frequency = {"omega": omega, "L": frequency_response(L, omega, delay=delay)}
    return loop_margins(L, delay=delay), frequency


def simulate_case(case, *, cache_dir: str | None = None, band: float = 0.02) -> CaseResult:
    """Build, compile and run one case; analyse its loop; no metrics against other cases yet."""
    t0 = time.perf_counter()
    built = build_case(case, cache_dir=cache_dir)
    t1 = time.perf_counter()
    compiled = compile_diagram(built.diagram)
    t2 = time.perf_counter()
    kr = run_compiled(compiled)
    t3 = time.perf_counter()
    margins = frequency = None
    loops: dict = {}
    if case.analysis.margins:
        if case.analysis.loop not in built.loops:
            raise TopologyError(f"analysis.loop: no loop named {case.analysis.loop!r} in this "
                                f"case; analysed loops: {', '.join(built.loops)}")
        for name, spec in built.loops.items():
            m, fr = loop_analysis(spec.system, spec.delay, case.analysis, margins=spec.margins)
            loops[name] = {"margins": m, "frequency": fr, "description": spec.description}
        margins = loops[case.analysis.loop]["margins"]
        frequency = loops[case.analysis.loop]["frequency"]
    signals = dict(kr.signals)
    metrics = step_metrics(kr.t, signals["y"], signals["r"], band=band)
    y = signals["y"]
    metrics["peak"] = float(np.max(y)) if y.size else float("nan")
    warnings = tuple(built.warnings) + tuple(kr.warnings)
    return CaseResult(
        name=case.name, t=kr.t, signals=signals, units=dict(built.diagram.units),
        status=kr.status, diverged_at=kr.diverged_at, margins=margins, frequency=frequency,
        metrics=metrics, warnings=warnings,
        timing={"build_s": t1 - t0, "compile_s": t2 - t1, "jit_s": kr.jit_s, "run_s": kr.run_s,
                "wall_s": t3 - t0},
        attrs={"dt": case.time.dt, "t_end": case.time.t_end, "n_steps": case.time.n_steps,
               "analysed_loop": case.analysis.loop, "design": built.design},
        loops=loops if len(loops) > 1 else {},
        estimates={name: {k: np.asarray(v) for k, v in est.items()}
                   for name, est in (getattr(kr, "estimates", None) or {}).items()},
    )


def _rms_against(results: dict[str, CaseResult], ref: str) -> None:
    ref_res = results[ref]
    for res in results.values():
        if res.name == ref:
            continue
        n = min(res.t.size, ref_res.t.size)
        value = rms(res.signals["y"][:n], ref_res.signals["y"][:n]) if n else float("nan")
        res.metrics[f"rms_vs_{ref}"] = float(value)


def simulate(scenario, *, cache_dir: str | None = None, progress=None) -> SimResult:
    """Simulate every case of a validated :class:`~delaycomp.scenario.Scenario`.

    Parameters
    ----------
    scenario : Scenario
        From :func:`delaycomp.load_scenario`.
    cache_dir : str, optional
        Where design results (H∞ controllers) are cached.
    progress : callable, optional
        ``progress(case_name, case_result)`` after each case.
    """
    results: dict[str, CaseResult] = {}
    for name, case in scenario.cases.items():
        try:
            res = simulate_case(case, cache_dir=cache_dir, band=scenario.metrics.band)
        except (TopologyError, DesignError, SimulationError) as err:
            # a build-time error knows its block, not its file or case: add both
            raise type(err)(f"{scenario.file or scenario.name}: case '{name}': {err}") from None
        results[name] = res
        if progress is not None:
            progress(name, res)
    ref = scenario.metrics.reference_case
    if ref is not None:
        _rms_against(results, ref)
    figure = scenario.figure.to_json()
    return SimResult(scenario=scenario.name, resolved_yaml=scenario.resolved_yaml(),
                     seed=scenario.seed, cases=results, figure=figure,
                     source=str(scenario.file) if scenario.file else None)
