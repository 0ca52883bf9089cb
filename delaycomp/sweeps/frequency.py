"""Frequency-domain sweeps, batched: Nyquist curves, margins and stability of every sample.

A loop ``L = P·F·e^(−sτ)`` with ``F`` fixed by the nominal design is evaluated for all samples
at once; any other loop sample by sample.

Method: docs/methods/sweeps_method.md
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..results import Margins

__all__ = [
    "FrequencyCaseResult",
    "LoopFactor",
    "closed_loop_stable",
    "loop_factor",
    "run_frequency_case",
    "sample_coefficients",
]

#: Rows evaluated per block: bounds memory at ~block × n_omega × 16 bytes per array.
_BLOCK = 2048
#: Relative agreement the factorisation L = P·F must show on the nominal loop.
_FACTOR_RTOL = 1e-6
#: Closed-loop poles must lie left of −this·max(1, |p|) (as loop_margins decides stability).
_BOUNDARY_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class LoopFactor:
    """``F`` in ``L = P·F·e^(−sτ)``: a continuous SISO state space (A, B, C, D)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float
    description: str

    @property
    def system(self):
        """As a ``control.StateSpace``."""
        import control

        return control.ss(self.A, self.B, self.C, np.array([[self.D]]))


@dataclass(frozen=True, eq=False)
class FrequencyCaseResult:
    """One case of a frequency sweep (arrays over samples, shape (n,) unless stated).

    Attributes
    ----------
    omega : ndarray (m,)
        Frequency grid, rad/s (the case's ``analysis`` grid).
    stored_index : ndarray of int (k,)
        Samples whose L(jω) is stored (the first ``store_responses``).
    L : ndarray of complex (k, m)
        Their responses, delay included.
    margins : Margins
        Every sample's margins (arrays; ``inf``/``nan`` where there is no crossing, NaN and not
        stable where the sample failed), closed-loop stability included.
    status, reason : ndarray of str
        ``ok`` or ``error`` and why.
    num, den : ndarray (n, k)
        Each sample's plant coefficients.
    method : str
        ``batched`` or ``per-sample``; ``stability``: ``eigenvalues`` or ``nyquist``.
    timing : dict
        Seconds spent on responses, margins, stability.
    """

    omega: np.ndarray
    stored_index: np.ndarray
    L: np.ndarray
    margins: Margins
    status: np.ndarray
    reason: np.ndarray
    num: np.ndarray
    den: np.ndarray
    method: str
    stability: str
    factor: str
    timing: dict[str, float]


def analysis_grid(analysis) -> np.ndarray:
    """The log grid of an ``analysis`` section (the same one ``run`` uses), rad/s."""
    return np.logspace(np.log10(analysis.omega_min), np.log10(analysis.omega_max),
                       analysis.n_omega)


def loop_factor(cp, built, omega: np.ndarray) -> LoopFactor | None:
    """``F`` with ``L = P·F·e^(−sτ)`` for case ``cp``'s analysed loop, or None.

    Parameters
    ----------
    cp : CasePlan
    built : BuiltLoop
        The nominal (frozen) case, built.
    omega : ndarray
        Grid whose range the factorisation is checked over.
    """
    from ..analysis.frequency import frequency_response

    spec = built.loops[cp.loop]
    if spec.factor is None:  # the block that added the loop says whether it is P·F
        return None
    F = spec.factor
    A, B, C, D = (np.asarray(F.A, float), np.asarray(F.B, float), np.asarray(F.C, float),
                  float(np.asarray(F.D, float).ravel()[0]))
    what = spec.factor_description
    factor = LoopFactor(A, B, C, D, what)
    w = np.geomspace(omega[0], omega[-1], 25)
    P = _plant_response(cp.plant_num, cp.plant_den, w)
    want = frequency_response(spec.system, w, delay=spec.delay)
    got = P * frequency_response(factor.system, w) * np.exp(-1j * w * spec.delay)
    ok = np.isfinite(want) & np.isfinite(got)
    if not ok.all() or not np.all(np.abs(got - want) <= _FACTOR_RTOL * np.abs(want)):
        return None
    return factor


def _plant_response(num, den, w) -> np.ndarray:
    from ..analysis.frequency import batch_frequency_response

    return batch_frequency_response(np.asarray(num, float), np.asarray(den, float), w)[0]


def sample_coefficients(plan, cp) -> tuple[np.ndarray, np.ndarray]:
    """Every sample's plant (num, den), shape (n, k): the nominal with the swept coefficients."""
    n = plan.n
    num = np.tile(np.asarray(cp.plant_num, float), (n, 1))
    den = np.tile(np.asarray(cp.plant_den, float), (n, 1))
    for k, p in enumerate(plan.parameters):
        if p.kind != "coefficient" or not p.applies_to(cp.name):
            continue
        arr = num if p.path[0] == "num" else den
        j = int(p.path[1])
        if j >= arr.shape[1]:
            continue
        col = plan.values[:, k]
        arr[:, j] = arr[:, j] * (1.0 + col) if p.relative else col
    return num, den


def _delays(plan, cp, built) -> np.ndarray | None:
    """Per-sample loop delay (s), or None when a swept parameter is not batchable."""
    spec = built.loops[cp.loop]
    base = np.full(plan.n, float(spec.delay))
    for k, p in enumerate(plan.parameters):
        if not p.applies_to(cp.name) or p.kind == "uncertainty":
            continue
        if p.kind == "coefficient":
            continue
        if p.path not in (("delay", "tau"), ("output_delay", "tau")):
            return None  # changes something the factor does not know about
        if not built.loops[cp.loop].case_delay:
            continue  # e.g. a DOB's inner loop: delay-free (the DOB sits inside the delay)
        if cp.constant_taus.get(p.path[0]) is None:
            return None
        nominal = float(cp.spec[p.path[0]]["tau"])
        col = plan.values[:, k]
        base = base + ((nominal * col) if p.relative else (col - nominal))
    return base


def closed_loop_stable(num: np.ndarray, den: np.ndarray, factor: LoopFactor) -> np.ndarray:
    """Stability of 1/(1 + P_i·F) for every row of (num, den), from batched eigenvalues.

    Parameters
    ----------
    num, den : ndarray, shape (n, k_num), (n, k_den)
        Plant coefficients, descending powers of s; ``den[:, 0]`` nonzero, proper plants.
    factor : LoopFactor

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    num = np.atleast_2d(np.asarray(num, float))
    den = np.atleast_2d(np.asarray(den, float))
    n, kd = den.shape
    order = kd - 1
    lead = den[:, :1]
    a = den[:, 1:] / lead
    b = np.zeros((n, kd))
    b[:, kd - num.shape[1]:] = num / lead
    d_p = b[:, 0]
    c_p = b[:, 1:] - d_p[:, None] * a  # controller canonical form, as scipy's tf2ss
    nf = factor.A.shape[0]
    size = nf + order
    A = np.zeros((n, size, size))
    A[:, :nf, :nf] = factor.A
    if order:
        A[:, nf, :nf] = factor.C[0]  # B_P·C_F, B_P = e_1
        A[:, nf, nf:] = -a
        idx = np.arange(order - 1)
        A[:, nf + 1 + idx, nf + idx] = 1.0
    B = np.zeros((n, size))
    B[:, :nf] = factor.B[:, 0]
    if order:
        B[:, nf] = factor.D  # B_P·D_F
    C = np.zeros((n, size))
    C[:, :nf] = d_p[:, None] * factor.C[0]
    C[:, nf:] = c_p
    D = d_p * factor.D
    A -= B[:, :, None] * C[:, None, :] / (1.0 + D)[:, None, None]
    if size == 0:
        return np.ones(n, dtype=bool)
    lam = np.linalg.eigvals(A)
    limit = -_BOUNDARY_RTOL * np.maximum(1.0, np.abs(lam))
    return np.all(lam.real < limit, axis=1)


def _stable_with_delay(num, den, factor: LoopFactor, delays) -> np.ndarray:
    import control

    from ..analysis.margins import loop_margins
    from ..blocks.lti import tf_to_ss

    out = np.zeros(num.shape[0], dtype=bool)
    for i in range(num.shape[0]):
        L = control.series(factor.system, tf_to_ss(num[i], den[i]))
        out[i] = loop_margins(L, delay=float(delays[i])).stable
    return out


def run_frequency_case(plan, cp, *, cache_dir: str | None = None,
                       progress=None) -> tuple[FrequencyCaseResult, Any]:
    """Every sample of case ``cp``: responses, margins, stability.

    Returns
    -------
    result : FrequencyCaseResult
    built : BuiltLoop
        The nominal (frozen) case, built (for the nominal loop's exact analysis).
    """
    from ..analysis.frequency import batch_frequency_response, frequency_response
    from ..analysis.margins import batch_margins
    from ..loop import build_case
    from .samples import case_from_spec, frequency_sample

    nominal = case_from_spec(cp.name, cp.spec)
    built = build_case(nominal, cache_dir=cache_dir)
    omega = analysis_grid(nominal.analysis)
    n, m = plan.n, omega.size
    k_store = min(n, plan.config.store_responses)
    factor = loop_factor(cp, built, omega)
    delays = _delays(plan, cp, built) if factor is not None else None
    batched = factor is not None and delays is not None
    res: dict[str, Any] = {key: np.full(n, np.nan) for key in
                           ("gm_db", "pm_deg", "wgc", "wpc", "dm_s")}
    res["n_phase_crossings"] = np.zeros(n, np.int64)
    res["n_gain_crossings"] = np.zeros(n, np.int64)
    stable = np.zeros(n, dtype=bool)
    status = np.full(n, "ok", dtype=object)
    reason = np.full(n, "", dtype=object)
    L_store = np.full((k_store, m), complex(np.nan, np.nan))
    timing = {"responses_s": 0.0, "margins_s": 0.0, "stability_s": 0.0}

    if batched:
        num, den = sample_coefficients(plan, cp)
        Fw = frequency_response(factor.system, omega)
        for lo in range(0, n, _BLOCK):
            hi = min(n, lo + _BLOCK)
            t0 = time.perf_counter()
            H = batch_frequency_response(num[lo:hi], den[lo:hi], omega)
            H *= Fw
            d = delays[lo:hi]
            if np.any(d != 0.0):
                H *= np.exp(-1j * d[:, None] * omega[None, :])
            t1 = time.perf_counter()
            bm = batch_margins(H, omega)
            t2 = time.perf_counter()
            timing["responses_s"] += t1 - t0
            timing["margins_s"] += t2 - t1
            _put_margins(res, bm, lo, hi)
            bad = ~np.all(np.isfinite(H), axis=1)
            status[lo:hi][bad] = "error"
            reason[lo:hi][bad] = "non-finite loop response on the grid (a pole on the jω axis?)"
            if lo < k_store:
                L_store[lo:min(hi, k_store)] = H[:min(hi, k_store) - lo]
            if progress is not None:
                progress(hi, n)
        t0 = time.perf_counter()
        if np.all(delays == 0.0):
            for lo in range(0, n, _BLOCK):
                hi = min(n, lo + _BLOCK)
                stable[lo:hi] = closed_loop_stable(num[lo:hi], den[lo:hi], factor)
            how = "eigenvalues"
        else:
            stable[:] = _stable_with_delay(num, den, factor, delays)
            how = "nyquist"
        timing["stability_s"] = time.perf_counter() - t0
        method, fdesc = "batched", factor.description
    else:
        kn, kd = len(cp.plant_num), len(cp.plant_den)
        num, den = np.zeros((n, kn)), np.zeros((n, kd))
        for lo in range(0, n, _BLOCK):
            hi = min(n, lo + _BLOCK)
            t0 = time.perf_counter()
            H = np.empty((hi - lo, m), dtype=complex)
            for i in range(lo, hi):
                s = frequency_sample(plan, cp, i, omega)
                H[i - lo] = s["L"]
                stable[i], status[i], reason[i] = s["stable"], s["status"], s["reason"]
                num[i, :s["num"].size] = s["num"][-kn:]
                den[i, :s["den"].size] = s["den"][-kd:]
            t1 = time.perf_counter()
            bm = batch_margins(np.where(np.isfinite(H), H, 0.0), omega)
            timing["responses_s"] += t1 - t0
            timing["margins_s"] += time.perf_counter() - t1
            _put_margins(res, bm, lo, hi)
            if lo < k_store:
                L_store[lo:min(hi, k_store)] = H[:min(hi, k_store) - lo]
            if progress is not None:
                progress(hi, n)
        method, how, fdesc = "per-sample", "nyquist", "none (loop built per sample)"
    for key in ("gm_db", "pm_deg", "wgc", "wpc", "dm_s"):
        res[key][status != "ok"] = math.nan
    stable[status != "ok"] = False
    margins = Margins(**res, stable=stable, phase_crossings=None, gain_crossings=None)
    return FrequencyCaseResult(
        omega=omega, stored_index=np.arange(k_store), L=L_store, margins=margins,
        status=status.astype(str), reason=reason.astype(str), num=num, den=den,
        method=method, stability=how, factor=fdesc, timing=timing), built


def _put_margins(res: dict, bm, lo: int, hi: int) -> None:
    for key in ("gm_db", "pm_deg", "wgc", "wpc", "dm_s", "n_phase_crossings",
                "n_gain_crossings"):
        res[key][lo:hi] = getattr(bm, key)
