"""The simulation kernel: one numba-compiled interpreter over a compiled loop.

:func:`step_loop` runs a whole case in one call. Per step ``k`` (time ``k·dt``):

1. the exogenous signals of step ``k`` are copied into the signal vector ``sig``;
2. **outputs**, elements in the compiled (feedthrough) order, one branch per kind:

   * LTI (on its rate, ``k % every == 0``; otherwise its outputs hold): ``y = C x + D u``, with
     ``u`` gathered from ``sig`` when ``D ≠ 0`` (its producers ran earlier in the order);
   * DELAY: a delay with feedthrough (some ``tau < dt``) first writes its input sample ``k``
     into its ring buffer; then ``out = in(k − s[k])``, ``s[k] = tau[k]/dt`` samples, linear
     between the two neighbouring stored samples, 0 before the first sample (``k − s < 0``);
     the read never reaches past sample ``k``;
   * STATIC: ``out = f(in)`` (saturation; or the weighted sum itself, which is what a
     stateless LTI element such as a summing gain compiles to);

3. divergence: if any element output has ``not |v| <= bound`` (catches inf and NaN), stop with
   status 1 at ``k`` — the recorded prefix is steps ``0 .. k-1``. Exogenous signals are not
   tested: they are open loop (a reference of 2000 with a bound of 1000 is not a divergence,
   nor is a recorded delay schedule) and the compiler has checked them finite;
4. the recorded signals are stored in column ``k`` of ``out``;
5. **updates**: delays without feedthrough push their input sample ``k``; LTI elements on their
   rate gather the inputs not yet final (D's zero columns) and step ``x⁺ = A x + B u``.

The sequence of branches is the same every step, so branch prediction is perfect, and the loop
does only what a hand-fused loop does: one small dot product per row of each element's own
``[A B]`` / ``[C D]``, no allocation, no integer division (ring slots are counters). fastmath
stays off: it lets LLVM assume finite values and fold the divergence test away.

Adding an element family (e.g. the RLS estimator): give it a ``KIND_*`` code, an integer table
with named columns and flat float stores for its parameters and state, one ``elif`` branch in
the output phase and one loop in the update phase (on its own rate, like LTI ``every``); pass
the arrays to :func:`step_loop` and allocate its state in :func:`run_compiled`. The other kinds
stay as they are.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np

if TYPE_CHECKING:  # compile imports this module for its constants; no import cycle at run time
    from delaycomp.sim.compile import CompiledLoop

__all__ = [
    "DELAY_BUF",
    "DELAY_FT",
    "DELAY_LEN",
    "DELAY_NCOL",
    "DELAY_OUT",
    "DELAY_PORT",
    "DELAY_S",
    "DELAY_STRIDE",
    "KIND_DELAY",
    "KIND_LTI",
    "KIND_STATIC",
    "LTI_AB",
    "LTI_CD",
    "LTI_EVERY",
    "LTI_FT",
    "LTI_LATE",
    "LTI_NCOL",
    "LTI_NU",
    "LTI_NX",
    "LTI_NY",
    "LTI_OUT",
    "LTI_PORT",
    "LTI_XU",
    "STATIC_KIND",
    "STATIC_NCOL",
    "STATIC_OUT",
    "STATIC_PAR",
    "STATIC_PORT",
    "STATIC_SATURATION",
    "STATIC_SUM",
    "STATUS_DIVERGED",
    "STATUS_OK",
    "KernelResult",
    "run_compiled",
    "step_loop",
]

# Element kinds (order_kind). A new family takes the next code (the RLS estimator: 3).
KIND_LTI = 0
KIND_DELAY = 1
KIND_STATIC = 2

# Columns of the LTI table: rate, sizes, offsets into xu / mat / ports / outputs, flags.
# Each element owns ``xu[LTI_XU : LTI_XU + nx + nu]`` = its state followed by its input, and
# ``mat`` holds its ``[A B]`` (nx × (nx+nu)) and ``[C D]`` (ny × (nx+nu)) row-major: one dot
# product per row covers both the state and the input part.
(LTI_EVERY, LTI_NX, LTI_NU, LTI_NY, LTI_XU, LTI_AB, LTI_CD, LTI_PORT, LTI_OUT, LTI_FT,
 LTI_LATE, LTI_NCOL) = range(12)
# Columns of the delay table: input port, output signal, ring buffer offset and length, schedule
# offset and stride (1: one tau per step; 0: a constant, one value), feedthrough flag.
DELAY_PORT, DELAY_OUT, DELAY_BUF, DELAY_LEN, DELAY_S, DELAY_STRIDE, DELAY_FT, DELAY_NCOL = range(8)
# Columns of the static table and the static kind codes.
STATIC_KIND, STATIC_PORT, STATIC_OUT, STATIC_PAR, STATIC_NCOL = range(5)
STATIC_SATURATION = 0
STATIC_SUM = 1  # out = the port's weighted sum (a stateless LTI element, folded at compile time)

STATUS_OK = 0
STATUS_DIVERGED = 1

# Offsets and sizes are turned into unsigned integers before indexing: numba's wraparound of
# negative indices is then dropped (an index built from a table value cannot be proven >= 0),
# which otherwise doubles the instructions of the inner products.
_u = np.uint64


@numba.njit(cache=True)
def _gather(p, port_ptr, term_sig, term_gain, sig):  # pragma: no cover - compiled
    """Value of port ``p``: its weighted sum of signals."""
    acc = 0.0
    for t in range(port_ptr[p], port_ptr[p + 1]):
        acc += term_gain[t] * sig[term_sig[t]]
    return acc


@numba.njit(cache=True)
def step_loop(exo, order_kind, order_idx, port_ptr, term_sig, term_gain,
              lti_tab, lti_mat, lti_out, xu,
              dl_tab, dl_samples, dl_buf, dl_head,
              st_tab, st_par,
              sig, rec, out, bound):  # pragma: no cover - compiled
    """Run all steps of a compiled loop; mutates ``xu``, ``dl_buf``, ``dl_head``, ``sig``, ``out``.

    Parameters
    ----------
    exo : float64[n_steps, n_exo]
        Exogenous signals per step (signal indices ``0 .. n_exo-1``).
    order_kind, order_idx : int64[n_el]
        Evaluation order: kind code and row in that kind's table.
    port_ptr, term_sig, term_gain : uint64[n_ports+1], uint64[n_terms], float64[n_terms]
        Input ports in CSR form.
    lti_tab, lti_mat, lti_out : int64[n_lti, LTI_NCOL], float64[:], uint64[:]
        LTI tables (see :class:`~delaycomp.sim.compile.LTITables`).
    xu : float64[2 * n_xu]
        Two blocks of ``n_xu``; in each, per LTI element its state then its input. Step ``k``
        reads block ``k % 2`` and writes the next state into the other (initial state in
        block 0).
    dl_tab, dl_samples, dl_buf, dl_head : int64[n_delay, DELAY_NCOL], float64[:], float64[:],
        int64[n_delay]
        Delay tables, schedules in samples (``tau/dt``), ring buffers (zeros in), ring slot of
        the current sample (zeros in).
    st_tab, st_par : int64[n_static, STATIC_NCOL], float64[:]
        Static tables and parameters.
    sig : float64[n_sig]
        Signal vector (zeros in).
    rec : uint64[n_rec]
        Signal index per recorded trace.
    out : float64[n_rec, n_steps]
        Recorded traces.
    bound : float
        Divergence bound on ``|signal|`` of every element output.

    Returns
    -------
    status : int
        ``STATUS_OK`` or ``STATUS_DIVERGED``.
    k : int
        Steps completed (``n_steps`` when ok; the diverging step otherwise).
    """
    n_steps = exo.shape[0]
    n_exo = exo.shape[1]
    n_el = order_kind.shape[0]
    n_lti = lti_tab.shape[0]
    n_dl = dl_tab.shape[0]
    n_sig = sig.shape[0]
    n_rec = rec.shape[0]
    half = _u(xu.shape[0] // 2)
    for k in range(n_steps):
        # xu holds two copies of every element's [x; u]: step k reads block k % 2 and writes the
        # next state into the other, so no scratch copy (and no store-forwarding stall)
        cb = _u(k & 1) * half
        nb = half - cb
        for i in range(n_exo):
            sig[i] = exo[k, i]

        # ---- outputs, in feedthrough order -------------------------------------------------
        for e in range(n_el):
            kind = order_kind[e]
            j = order_idx[e]
            if kind == KIND_LTI:
                every = lti_tab[j, LTI_EVERY]
                if every != 1 and k % every != 0:
                    continue  # between its samples a slower element holds its outputs
                nx = _u(lti_tab[j, LTI_NX])
                nu = _u(lti_tab[j, LTI_NU])
                xo = cb + _u(lti_tab[j, LTI_XU])
                width = nx + nu
                n = nx
                if lti_tab[j, LTI_FT] != 0:
                    po = lti_tab[j, LTI_PORT]
                    for m in range(nu):
                        xu[xo + nx + m] = _gather(po + np.int64(m), port_ptr, term_sig,
                                                  term_gain, sig)
                    n = width  # y = [C D] [x; u]
                cd = _u(lti_tab[j, LTI_CD])
                oo = _u(lti_tab[j, LTI_OUT])
                for r in range(_u(lti_tab[j, LTI_NY])):
                    acc = 0.0
                    row = cd + r * width
                    for c in range(n):
                        acc += lti_mat[row + c] * xu[xo + c]
                    sig[lti_out[oo + r]] = acc
            elif kind == KIND_DELAY:
                bo = dl_tab[j, DELAY_BUF]
                length = dl_tab[j, DELAY_LEN]
                head = dl_head[j]  # ring slot of sample k
                if dl_tab[j, DELAY_FT] != 0:
                    # tau < dt reads sample k: write it before reading
                    dl_buf[bo + head] = _gather(dl_tab[j, DELAY_PORT], port_ptr, term_sig,
                                                term_gain, sig)
                pos = k - dl_samples[dl_tab[j, DELAY_S] + k * dl_tab[j, DELAY_STRIDE]]
                if pos < 0.0:
                    v = 0.0  # before t = tau: the input's initial value
                else:
                    i0 = int(pos)  # floor, pos >= 0
                    frac = pos - i0
                    slot = head - (k - i0)
                    if slot < 0:
                        slot += length
                    v = dl_buf[bo + slot]
                    if frac > 0.0:  # then i0 + 1 <= k: never a sample from the future
                        slot += 1
                        if slot == length:
                            slot = 0
                        v += frac * (dl_buf[bo + slot] - v)
                sig[dl_tab[j, DELAY_OUT]] = v
            else:  # KIND_STATIC
                v = _gather(st_tab[j, STATIC_PORT], port_ptr, term_sig, term_gain, sig)
                if st_tab[j, STATIC_KIND] == STATIC_SATURATION:
                    po = st_tab[j, STATIC_PAR]
                    # comparisons, not min/max: a NaN must pass through to the divergence test
                    if v < st_par[po]:
                        v = st_par[po]
                    elif v > st_par[po + 1]:
                        v = st_par[po + 1]
                sig[st_tab[j, STATIC_OUT]] = v

        # ---- divergence, then record ---------------------------------------------------------
        for i in range(n_exo, n_sig):  # exogenous signals are open loop, checked finite before
            if not abs(sig[i]) <= bound:
                return STATUS_DIVERGED, k
        for i in range(n_rec):
            out[i, k] = sig[rec[i]]

        # ---- updates: every signal of step k is final now --------------------------------------
        for j in range(n_dl):
            head = dl_head[j]
            if dl_tab[j, DELAY_FT] == 0:
                dl_buf[dl_tab[j, DELAY_BUF] + head] = _gather(
                    dl_tab[j, DELAY_PORT], port_ptr, term_sig, term_gain, sig)
            head += 1  # a counter, not k % length: no integer division per step
            dl_head[j] = 0 if head == dl_tab[j, DELAY_LEN] else head
        for j in range(n_lti):
            nx = _u(lti_tab[j, LTI_NX])
            xo = cb + _u(lti_tab[j, LTI_XU])
            xn = nb + _u(lti_tab[j, LTI_XU])
            every = lti_tab[j, LTI_EVERY]
            if every != 1 and k % every != 0:
                for r in range(nx):  # hold the state: carry it into the other block
                    xu[xn + r] = xu[xo + r]
                continue
            nu = _u(lti_tab[j, LTI_NU])
            width = nx + nu
            if lti_tab[j, LTI_LATE] != 0:
                po = lti_tab[j, LTI_PORT]
                for m in range(nu):
                    xu[xo + nx + m] = _gather(po + np.int64(m), port_ptr, term_sig, term_gain,
                                              sig)
            ab = _u(lti_tab[j, LTI_AB])
            for r in range(nx):
                acc = 0.0
                row = ab + r * width
                for c in range(width):  # x⁺ = [A B] [x; u]
                    acc += lti_mat[row + c] * xu[xo + c]
                xu[xn + r] = acc
    return STATUS_OK, n_steps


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
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    status: str
    diverged_at: float | None
    compile_s: float
    run_s: float
    jit_s: float
    warnings: tuple[str, ...]

    @property
    def n_steps(self) -> int:
        """Number of steps simulated (recorded)."""
        return int(self.t.shape[0])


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
    n_rec = c.record_idx.shape[0]
    out = np.zeros((n_rec, c.n_steps))
    args = (c.exo, c.order_kind, c.order_idx, c.port_ptr, c.term_sig, c.term_gain,
            c.lti.tab, c.lti.mat, c.lti.out, np.zeros(2 * c.lti.n_xu),
            c.delay.tab, c.delay.samples, np.zeros(c.delay.buffer_size),
            np.zeros(c.delay.tab.shape[0], np.int64),
            c.static.tab, c.static.par,
            np.zeros(len(c.signal_names)), c.record_idx, out, c.divergence_bound)
    t0 = time.perf_counter()
    if not step_loop.signatures:
        # compile (or load from cache) explicitly so run_s is the stepping alone
        step_loop.compile(tuple(numba.typeof(a) for a in args))
    t1 = time.perf_counter()
    status, k_done = step_loop(*args)
    t2 = time.perf_counter()
    diverged = status == STATUS_DIVERGED
    return KernelResult(
        t=np.arange(k_done) * c.dt,
        signals={name: out[i, :k_done] for i, name in enumerate(c.record)},
        status="diverged" if diverged else "ok",
        diverged_at=k_done * c.dt if diverged else None,
        compile_s=c.compile_s,
        run_s=t2 - t1,
        jit_s=t1 - t0,
        warnings=c.warnings,
    )
