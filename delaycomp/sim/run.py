"""Running a compiled loop: allocate its state, call the kernel once, gather a
:class:`~delaycomp.results.KernelResult`."""

from __future__ import annotations

import inspect
import math
import time

import numba
import numpy as np

from ..results import KernelResult
from .compile import CompiledLoop
from .kernel import (
    RLS_ALG,
    RLS_CNT_M,
    RLS_CNT_NCOL,
    RLS_CNT_REC,
    RLS_CNT_UPD,
    RLS_FAST,
    RLS_HIST,
    RLS_HROW,
    RLS_LD,
    RLS_N,
    RLS_P,
    RLS_PAR,
    RLS_PAR_LAMBDA,
    RLS_S_C,
    RLS_S_NCOL,
    RLS_S_TR,
    RLS_W,
    SCHED_TA,
    SCHED_TB,
    SCHED_ZSIG,
    STATUS_DIVERGED,
    STATUS_NONFINITE,
    STATUS_OK,
    STEP_FULL,
    ftf_init,
    rls_flush,
    step_loop,
)

__all__ = ["KERNEL_STATE", "aligned_zeros", "allocate_state", "run_compiled"]

#: The parameters of :func:`~delaycomp.sim.kernel.step_loop` after ``k0, k1, phase``: the keys
#: of :func:`allocate_state`, in order.
KERNEL_STATE = tuple(inspect.signature(step_loop.py_func).parameters)[3:]


def run_compiled(compiled: CompiledLoop) -> KernelResult:
    """Simulate a compiled loop from zero initial state.

    Parameters
    ----------
    compiled : CompiledLoop
        Output of :func:`~delaycomp.sim.compile.compile_diagram`; not modified.

    Returns
    -------
    KernelResult
        Divergence is a result (``status="diverged"``), not an exception.
    """
    c = compiled
    state = allocate_state(c)
    args = (np.int64(0), np.int64(c.n_steps), np.int64(STEP_FULL), *state.values())
    # the RLS arrays by short name ("theta", "P", …) for the readers below
    rls = {name[4:]: v for name, v in state.items() if name.startswith("rls_")}
    r = c.rls
    n_rls = r.tab.shape[0]
    sig, xu, out = state["sig"], state["xu"], state["out"]
    t0 = time.perf_counter()
    if not step_loop.signatures:
        # compile (or load from cache) explicitly so run_s is the stepping alone
        step_loop.compile(tuple(numba.typeof(a) for a in args))
    if n_rls and not rls_flush.signatures:
        rls_flush.compile((numba.typeof(rls["P"]), numba.uint64, numba.int64,
                            numba.typeof(rls["h"]), numba.uint64, numba.int64, numba.float64))
    t1 = time.perf_counter()
    status, k_stop, fault = step_loop(*args)
    for j in range(n_rls):  # the last update's downdate of P is still pending
        pending = rls["state"][j, RLS_S_C]
        if pending != 0.0:
            rls_flush(rls["P"], np.uint64(r.tab[j, RLS_P]), np.int64(r.tab[j, RLS_LD]), rls["h"],
                       np.uint64(r.tab[j, RLS_W]), np.int64(r.tab[j, RLS_N]), float(pending))
            rls["state"][j, RLS_S_C] = 0.0
    t2 = time.perf_counter()
    stopped = status != STATUS_OK
    fault_info: dict = {}
    if status == STATUS_DIVERGED:
        fault_info = _tripped(c, sig)
        if not math.isfinite(fault_info.get("diverged_value", 0.0)) and \
                not _overflowed(c, sig, xu, rls, k_stop):
            fault_info["status"] = "failed"
    elif status == STATUS_NONFINITE:
        fault_info = _estimator_fault(c, rls, int(fault))
    # an estimator's update faulted after step k's outputs were recorded: they are kept
    k_done = k_stop + 1 if status == STATUS_NONFINITE and fault < n_rls else k_stop
    return KernelResult(
        t=np.arange(k_done) * c.dt,
        signals={name: out[i, :k_done] for i, name in enumerate(c.record)},
        status=fault_info.pop("status", "diverged") if stopped else "ok",
        diverged_at=k_stop * c.dt if stopped else None,
        compile_s=c.compile_s,
        run_s=t2 - t1,
        jit_s=t1 - t0,
        warnings=c.warnings,
        estimates=_estimates(c, rls),
        **fault_info,
        divergence_bound=c.divergence_bound,
    )


def allocate_state(compiled: CompiledLoop, steps: int | None = None) -> dict:
    """The arguments of :func:`~delaycomp.sim.kernel.step_loop` after its window
    (``k0, k1, phase``), by its parameter names: the loop's tables and its state from zero
    (initial θ, ``P(0)``, empty delay lines and θ records).

    The one place a compiled loop's state is allocated: :func:`run_compiled` and the step
    objects of :mod:`delaycomp.online` both take it from here.

    Parameters
    ----------
    compiled : CompiledLoop
        Not modified: the arrays a run writes are its own (``lti_mat`` and ``sch_idx`` copied
        when a schedule rewrites them).
    steps : int, optional
        ``None``: a whole run, ``exo`` the compiled exogenous signals and ``out`` one column
        per step. Otherwise a window of ``steps`` steps: ``exo`` and ``out`` zeros of that many
        rows and columns, for the caller to fill and read.

    Returns
    -------
    dict
        Parameter name → value, in :func:`step_loop`'s order.
    """
    c = compiled
    n_rec = c.record_idx.shape[0]
    out = np.zeros((n_rec, c.n_steps if steps is None else steps))
    exo = c.exo if steps is None else np.zeros((steps, c.exo.shape[1]))
    r = c.rls
    n_rls = r.tab.shape[0]
    rls = {
        "theta": aligned_zeros(r.w_size),
        "P": aligned_zeros(r.p_size),
        "phi": aligned_zeros(r.w_size),
        "g": aligned_zeros(r.w_size),
        "h": aligned_zeros(r.w_size),  # pending downdate vectors
        "state": np.zeros((n_rls, RLS_S_NCOL)),
        "cnt": np.zeros((n_rls, RLS_CNT_NCOL), np.int64),
        "hist": np.zeros(r.hist_size),
        "hist_tr": np.zeros(r.hist_rows),
        "hist_k": np.zeros(r.hist_rows, np.int64),
    }
    rls["theta"][:] = r.theta0
    for j in range(n_rls):
        n, pb, ld = int(r.tab[j, RLS_N]), int(r.tab[j, RLS_P]), int(r.tab[j, RLS_LD])
        if r.tab[j, RLS_ALG] == RLS_FAST:  # P(0) = p0·diag(λ^i), held as predictors
            ftf_init(rls["P"], np.uint64(pb), np.uint64(ld), np.int64(n),
                     float(r.par[r.tab[j, RLS_PAR] + RLS_PAR_LAMBDA]), float(r.p0[j]),
                     rls["state"], np.int64(j))
            continue
        rls["P"][pb:pb + n * ld:ld + 1] = r.p0[j]  # P(0) = p0 · I
        rls["state"][j, RLS_S_TR] = n * r.p0[j]
    sig = np.zeros(len(c.signal_names))  # the signals of the last step run
    xu = np.zeros(2 * c.lti.n_xu)  # the LTI states: x(k) in block k % 2
    args = (exo, c.order_kind, c.order_idx, c.port_ptr, c.term_sig, c.term_gain,
            c.lti.tab, c.lti.mat.copy() if c.schedules.tab.shape[0] else c.lti.mat,
            c.lti.out, xu,
            c.delay.tab, c.delay.samples, np.zeros(c.delay.buffer_size),
            np.zeros(c.delay.tab.shape[0], np.int64),
            c.static.tab, c.static.par,
            r.tab, r.par, rls["theta"], rls["P"], rls["phi"], rls["g"], rls["h"],
            rls["state"], rls["cnt"],
            r.reg, np.zeros(r.buf_size), np.zeros(r.reg.shape[0], np.int64),
            rls["hist"], rls["hist_tr"], rls["hist_k"],
            # a schedule rewrites its element's matrices: the run's own copy
            c.schedules.tab, c.schedules.mat,
            c.schedules.index.copy() if c.schedules.tab.shape[0] else c.schedules.index,
            sig, c.record_idx, out, c.divergence_bound,
            np.int64(c.n_bounded if c.n_bounded >= 0 else len(c.signal_names)))
    return dict(zip(KERNEL_STATE, args, strict=True))


#: Above this magnitude a product of two values overflows (√ of the largest float): a NaN that
#: follows such a value is an overflow's (inf − inf, 0·inf), not an arithmetic fault.
_OVERFLOW = math.sqrt(float(np.finfo(float).max))


def _overflowed(c: CompiledLoop, sig: np.ndarray, xu: np.ndarray, rls: dict, k: int) -> bool:
    """Whether a NaN among the signals of step ``k`` came from growth (overflow: inf − inf,
    0·inf): a signal of step ``k`` or an LTI state ``x(k)`` infinite or beyond √max, or an
    estimator holding an infinity. Otherwise it appeared among finite, moderate numbers."""
    half = xu.shape[0] // 2
    state = xu[(k & 1) * half:(k & 1) * half + half]  # step k read block k % 2
    return _grown(sig[c.exo.shape[1]:]) or _grown(state) or bool(
        np.isinf(rls["theta"]).any() or np.isinf(rls["P"]).any())


def _grown(values: np.ndarray) -> bool:
    """An infinity, or a finite value beyond √max, among ``values`` (NaN ignored)."""
    return bool(np.isinf(values).any() or (np.abs(values[np.isfinite(values)]) > _OVERFLOW).any())


def _estimator_fault(c: CompiledLoop, rls: dict, fault: int) -> dict:
    """``status``, ``diverged_signal`` and ``diverged_value`` of a ``STATUS_NONFINITE`` stop:
    RLS row ``fault`` (its θ, else its covariance — P, or the fast form's predictors;
    ``diverged`` when θ or it holds an infinity or a value beyond √max: it grew until it
    overflowed; ``failed`` for a NaN among moderate numbers), or the model selection
    ``fault − n_rls`` (ẑ = −θ_b/θ_a undefined or infinite: ``failed``, a singular estimate)."""
    r = c.rls
    n_rls = r.tab.shape[0]
    if fault >= n_rls:
        row = c.schedules.tab[fault - n_rls]
        zsig = c.signal_names[int(row[SCHED_ZSIG])]
        name = next((tr for tr, s in c.record.items() if s == zsig), zsig)
        ta = rls["theta"][int(row[SCHED_TA])]
        tb = rls["theta"][int(row[SCHED_TB])]
        value = -tb / ta if ta != 0.0 else math.nan
        return {"status": "failed", "diverged_signal": name, "diverged_value": float(value)}
    n, pb, wo = int(r.tab[fault, RLS_N]), int(r.tab[fault, RLS_P]), int(r.tab[fault, RLS_W])
    ld = int(r.tab[fault, RLS_LD])
    theta = rls["theta"][wo:wo + n]
    if r.tab[fault, RLS_ALG] == RLS_FAST:
        cov = rls["P"][pb:pb + 3 * ld]
    else:
        cov = rls["P"][pb:pb + n * ld].reshape(n, ld)[:, :n]
    bad_theta = not np.isfinite(theta).all()
    part, values = ("theta", theta) if bad_theta else ("P", cov)
    # the first non-finite entry; inf when the entries are finite (the trace P overflowed)
    value = values[~np.isfinite(values)].flat[0] if not np.isfinite(values).all() else math.inf
    return {"status": "diverged" if _grown(theta) or _grown(cov) else "failed",
            "diverged_signal": f"{r.names[fault]}/{part}", "diverged_value": float(value)}


def _tripped(c: CompiledLoop, sig: np.ndarray) -> dict:
    """``diverged_signal`` and ``diverged_value``: a signal of the diverging step that failed
    the kernel's test — the first recorded one (by its trace name, e.g. ``y`` rather than the
    internal ``y_plant`` it equals), else the first in signal order (the one it stopped on)."""
    n_exo = c.exo.shape[1]
    n_bounded = c.n_bounded if c.n_bounded >= 0 else sig.size
    failed = [i for i in range(n_exo, sig.size)
              if not abs(sig[i]) <= (c.divergence_bound if i < n_bounded else np.inf)
              or not np.isfinite(sig[i])]
    if not failed:
        return {}
    names = {c.signal_names[i]: i for i in failed}
    for trace, signal in c.record.items():
        if signal in names:
            return {"diverged_signal": trace, "diverged_value": float(sig[names[signal]])}
    i = failed[0]
    return {"diverged_signal": c.signal_names[i], "diverged_value": float(sig[i])}


def aligned_zeros(n: int) -> np.ndarray:
    """``np.zeros(n)`` starting on a 64-byte boundary (the RLS sweeps' rows stay aligned: a
    misaligned covariance measured ≈ 25 % slower)."""
    buf = np.zeros(n + 8)
    start = (-buf.ctypes.data % 64) // 8
    return buf[start:start + n]


def _estimates(c: CompiledLoop, rls: dict) -> dict[str, dict]:
    """``KernelResult.estimates`` from the RLS state arrays after a run."""
    r = c.rls
    result = {}
    for j, name in enumerate(r.names):
        n, pb, wo = int(r.tab[j, RLS_N]), int(r.tab[j, RLS_P]), int(r.tab[j, RLS_W])
        ld = int(r.tab[j, RLS_LD])
        rows = int(rls["cnt"][j, RLS_CNT_REC])
        ho, hr = int(r.tab[j, RLS_HIST]), int(r.tab[j, RLS_HROW])
        result[name] = {
            "theta_final": rls["theta"][wo:wo + n].copy(),
            # the fast form holds no P
            "P_final": (np.full((n, n), np.nan) if r.tab[j, RLS_ALG] == RLS_FAST
                        else rls["P"][pb:pb + n * ld].reshape(n, ld)[:, :n].copy()),
            "theta_t": rls["hist_k"][hr:hr + rows] * c.dt,
            "theta_history": rls["hist"][ho:ho + rows * n].reshape(rows, n).copy(),
            "P_trace_history": rls["hist_tr"][hr:hr + rows].copy(),
            "n_samples": int(rls["cnt"][j, RLS_CNT_M]),
            "n_updates": int(rls["cnt"][j, RLS_CNT_UPD]),
        }
    return result
