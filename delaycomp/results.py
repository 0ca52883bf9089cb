"""What a simulation returns: one :class:`CaseResult` per case, gathered in a :class:`SimResult`.

These objects are the hand-over from simulation to the trace writer; figures and reports never
see them — they read the HDF5 file written from them (``delaycomp.traces``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["STANDARD_SIGNALS", "CaseResult", "SimResult"]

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
