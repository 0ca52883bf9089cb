"""Every result type in one place: what the kernel, a case and a scenario run return.

:class:`KernelResult` (one kernel call), :class:`CaseResult` (one simulated and analysed case),
:class:`SimResult` (a whole scenario). These are the hand-over from simulation to the trace
writer; figures and reports never see them — they read the HDF5 file written from them
(:mod:`delaycomp.traces`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["STANDARD_SIGNALS", "CaseResult", "KernelResult", "SimResult"]

#: Signals every case records (trace names), with their meaning.
STANDARD_SIGNALS = {
    "t": "time, s",
    "r": "reference r",
    "u": "control signal u at the controller output",
    "d": "input disturbance d, added to the delayed control signal at the plant input",
    "y": "true output y (after the output delay and the output disturbance)",
    "y_meas": "measured output y + noise, what the controller sees",
    "noise": "measurement noise sigma",
    "tau": "input delay tau_i(t), s",
}


@dataclass(frozen=True, eq=False)
class KernelResult:
    """Result of one simulated case.

    Attributes
    ----------
    t : ndarray
        Time of each recorded step, s (``k·dt``; only the finished prefix when diverged).
    signals : dict[str, ndarray]
        Trace name (keys of :attr:`Diagram.record`) → 1-D array, same length as ``t``.
    status : str
        ``"ok"`` or ``"diverged"``.
    diverged_at : float or None
        Time of the first step at which an element output was non-finite or beyond the
        divergence bound, s; ``None`` when ok.
    compile_s : float
        Wall time of :func:`~delaycomp.sim.compile.compile_diagram`, s.
    run_s : float
        Wall time of the kernel call, s, without ``jit_s``.
    jit_s : float
        Wall time spent compiling the kernel (or loading it from numba's on-disk cache) in this
        call, s; 0 once the process has it.
    warnings : tuple of str
        The compiler's warnings (discretisation destabilising an element or the loop).
    estimates : dict[str, dict[str, ndarray or int]]
        Per RLS element (by name): ``theta_final`` (n,) and ``P_final`` (n, n), the estimate
        and covariance after the last update; ``theta_t`` (m,), the time of each record, s;
        ``theta_history`` (m, n), the posterior θ after the update at that time;
        ``P_trace_history`` (m,), trace P then (records every ``theta_every`` estimator
        samples from t = 0; m = 0 when ``theta_every`` is 0); ``n_samples`` and ``n_updates``,
        the estimator samples run and the updates applied (the others skipped by the dead
        zone, the freeze or a non-positive denominator). On divergence: up to the last
        finished step.
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    status: str
    diverged_at: float | None
    compile_s: float
    run_s: float
    jit_s: float
    warnings: tuple[str, ...]
    estimates: dict[str, dict] = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """Number of steps simulated (recorded)."""
        return int(self.t.shape[0])


@dataclass(frozen=True)
class CaseResult:
    """One simulated case.

    Attributes
    ----------
    name : str
        Case name.
    t : ndarray
        Time, seconds (only the computed prefix when the case diverged).
    signals : dict[str, ndarray]
        Trace name → samples at ``t`` (standard signals plus block signals like ``dob/d_hat``).
    units : dict[str, str]
        Trace name → unit.
    status : str
        ``"ok"`` or ``"diverged"``.
    diverged_at : float or None
        Time of divergence, seconds.
    margins : dict or None
        Loop analysis: ``gm_db, pm_deg, wgc, wpc, dm_s`` (dB, degrees, rad/s, rad/s, s), plus
        ``phase_crossings`` / ``gain_crossings`` as (n, 2) arrays (rad/s, dB or degrees) and
        ``stable`` (bool).
    frequency : dict or None
        ``omega`` (rad/s) and complex ``L`` of the loop's open-loop response (with its delay),
        for Nyquist and Bode figures.
    metrics : dict[str, float]
        IAE, ISE, ITAE, overshoot (%), settling time (s), steady-state error, RMS against the
        reference case (``rms_vs_<case>``).
    warnings : tuple of str
        Build and discretisation warnings.
    timing : dict[str, float]
        ``build_s``, ``compile_s``, ``run_s`` (seconds).
    """

    name: str
    t: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    status: str = "ok"
    diverged_at: float | None = None
    margins: dict[str, Any] | None = None
    frequency: dict[str, np.ndarray] | None = None
    metrics: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    timing: dict[str, float] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)
    #: Every analysed loop, name → {"margins", "frequency", "description"} (``margins`` and
    #: ``frequency`` above repeat the one the scenario's ``analysis.loop`` selects).
    loops: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: Online estimators (RLS elements), name → arrays: ``theta_final`` (n,), ``theta_t`` (m,)
    #: in s, ``theta_history`` (m, n), ``P_trace_history`` (m,).
    estimates: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)


@dataclass(frozen=True)
class SimResult:
    """A whole scenario run: its cases in file order and what is needed to reproduce it.

    Attributes
    ----------
    scenario : str
        Scenario name (the trace folder is ``results/<scenario>/``).
    resolved_yaml : str
        The fully resolved scenario (every case spelled out).
    seed : int
    cases : dict[str, CaseResult]
    figure : dict
        The scenario's figure section (kind, signals, title, colours).
    source : str or None
        The scenario file.
    """

    scenario: str
    resolved_yaml: str
    seed: int
    cases: dict[str, CaseResult]
    figure: dict[str, Any] = field(default_factory=dict)
    source: str | None = None
