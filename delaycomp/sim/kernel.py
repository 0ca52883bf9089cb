"""The simulation kernel: one numba-compiled interpreter over a compiled loop.

:func:`step_loop` runs a whole case in one call; per step: the outputs in feedthrough order
(LTI, delay, static, RLS, delay bank), the divergence test, the records, then the state updates
(RLS: eq. 4-12, 4-14, 4-15; the delay bank's fits).

Method: docs/methods/simulation_kernel.md
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "BANK_ACC",
    "BANK_ACC_STRIDE",
    "BANK_BUF",
    "BANK_CNT_CUR",
    "BANK_CNT_HEAD",
    "BANK_CNT_NCOL",
    "BANK_CONF",
    "BANK_GAIN",
    "BANK_GAIN_FITTED",
    "BANK_GAIN_NOMINAL",
    "BANK_HELD",
    "BANK_LEN",
    "BANK_N",
    "BANK_NCOL",
    "BANK_PAR",
    "BANK_PAR_DT",
    "BANK_PAR_E0",
    "BANK_PAR_HOLD",
    "BANK_PAR_HYST",
    "BANK_PAR_LAMBDA",
    "BANK_PAR_NCOL",
    "BANK_PAR_S0",
    "BANK_SEP",
    "BANK_SPAN",
    "BANK_STEP",
    "BANK_S_CONF",
    "BANK_S_HELD",
    "BANK_S_NCOL",
    "BANK_S_S",
    "BANK_S_YY",
    "BANK_TARGET",
    "BANK_TAU",
    "BANK_X",
    "BANK_YD",
    "DELAY_BUF",
    "DELAY_FT",
    "DELAY_LEN",
    "DELAY_NCOL",
    "DELAY_OUT",
    "DELAY_PORT",
    "DELAY_S",
    "DELAY_STRIDE",
    "KIND_DELAY",
    "KIND_DELAY_BANK",
    "KIND_LTI",
    "KIND_RLS",
    "KIND_RLS_ERROR",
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
    "REG_BUF",
    "REG_LATE",
    "REG_LEN",
    "REG_N",
    "REG_NCOL",
    "REG_PHI",
    "REG_PORT",
    "REG_READ",
    "RLS_ALG",
    "RLS_CNT_M",
    "RLS_CNT_NCOL",
    "RLS_CNT_REC",
    "RLS_CNT_UPD",
    "RLS_ERR",
    "RLS_ERR_PORT",
    "RLS_EVERY",
    "RLS_EXACT",
    "RLS_FAST",
    "RLS_HEVERY",
    "RLS_HIST",
    "RLS_HMAX",
    "RLS_HROW",
    "RLS_LAG0",
    "RLS_LAMO",
    "RLS_LD",
    "RLS_N",
    "RLS_NCOL",
    "RLS_NREG",
    "RLS_P",
    "RLS_PAR",
    "RLS_PAR_CAP",
    "RLS_PAR_DEAD",
    "RLS_PAR_FREEZE",
    "RLS_PAR_LAMBDA",
    "RLS_PAR_LMIN",
    "RLS_PAR_NCOL",
    "RLS_PAR_P0",
    "RLS_PAR_SIGMA0",
    "RLS_PAR_T",
    "RLS_REG",
    "RLS_S_ALPHA",
    "RLS_S_BETA",
    "RLS_S_C",
    "RLS_S_GAMMA",
    "RLS_S_LAM",
    "RLS_S_NCOL",
    "RLS_S_TR",
    "RLS_TARGET",
    "RLS_TAU",
    "RLS_TAUC",
    "RLS_TAU_N",
    "RLS_W",
    "RLS_YHAT",
    "SCHED_DST",
    "SCHED_IDX",
    "SCHED_MAT",
    "SCHED_NCOL",
    "SCHED_SIZE",
    "SCHED_TA",
    "SCHED_TB",
    "SCHED_ZSIG",
    "STATIC_KIND",
    "STATIC_NCOL",
    "STATIC_OUT",
    "STATIC_PAR",
    "STATIC_PORT",
    "STATIC_SATURATION",
    "STATIC_SUM",
    "STATUS_DIVERGED",
    "STATUS_NONFINITE",
    "STATUS_OK",
    "STEP_FULL",
    "STEP_OUTPUTS",
    "ftf_init",
    "rls_flush",
    "step_loop",
]

# Element kinds (order_kind). A new family takes the next code.
KIND_LTI = 0
KIND_DELAY = 1
KIND_STATIC = 2
KIND_RLS = 3        # an RLS estimator: delay lines, prediction y_hat, tau_hat (row of rls_tab)
KIND_RLS_ERROR = 4  # its error output, ordered after the target's producers (same row)
KIND_DELAY_BANK = 5  # an online delay estimator over a grid of candidate delays (bank_tab row)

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

# Columns of the RLS table: rate, number of parameters n, ports and output signals (target,
# y_hat, error port = target − y_hat, error), taps of regressor 0 read by tau_hat (0: no tau_hat
# output) and their lag, offsets (P: n rows of stride LD in rls_P; W: n values in
# theta/phi/g/h; blocks and LD padded to 8 doubles, so every row starts 64-byte aligned), the
# element's regressor rows, its parameters in rls_par, its θ-history block (values offset, first
# row, every, rows).
# RLS_TAUC: the signal of tau_hat's confidence (−1: none), from the same taps (_taps_confidence).
# RLS_ALG: the covariance form, RLS_EXACT (P, eq. 4-14) or RLS_FAST (the stabilised fast
# transversal filter, _ftf_update: its block in rls_P holds the vectors a, b, k̃, rows of stride
# LD, and its delay line holds one sample more, x(m−n)).
(RLS_EVERY, RLS_N, RLS_TARGET, RLS_YHAT, RLS_ERR_PORT, RLS_ERR, RLS_TAU, RLS_TAU_N, RLS_LAG0,
 RLS_P, RLS_LD, RLS_W, RLS_REG, RLS_NREG, RLS_PAR, RLS_HIST, RLS_HROW, RLS_HEVERY, RLS_HMAX,
 RLS_ALG, RLS_TAUC, RLS_LAMO, RLS_NCOL) = range(23)
RLS_EXACT = 0
RLS_FAST = 1
# Per-element parameters in rls_par: λ, trace cap (inf: none), dead zone, freeze threshold
# (inf: none), estimator period T = every·dt (s), p0 (the fast form's re-initialisation), Σ₀ of
# the variable forgetting law (0: the constant λ) and its lower clamp λ_min.
(RLS_PAR_LAMBDA, RLS_PAR_CAP, RLS_PAR_DEAD, RLS_PAR_FREEZE, RLS_PAR_T, RLS_PAR_P0,
 RLS_PAR_SIGMA0, RLS_PAR_LMIN, RLS_PAR_NCOL) = range(9)
# Float state per element (rls_state): the pending downdate's scale c (0: none) and trace P
# (NaN for the fast form, which holds no P); the fast form's forward and backward prediction
# error energies α, β and its conversion factor γ; the λ of the last update (λ in: the
# constant one).
RLS_S_C, RLS_S_TR, RLS_S_ALPHA, RLS_S_BETA, RLS_S_GAMMA, RLS_S_LAM, RLS_S_NCOL = range(7)
# RLS_LAMO (table column): the signal of λ (−1: none), the λ of the last update, held.
# Stabilisation gains of the fast form (Slock & Kailath 1991): the backward a priori error is
# known twice, filtered (x(m−n) − bᵀφ) and from the gain (λβ k̃_{n+1,n}); each use takes
# K·filtered + (1 − K)·from-gain, which feeds their difference (round-off) back stably.
FTF_K1, FTF_K2, FTF_K3 = 1.5, 2.5, 1.0
# Integer state per element (rls_cnt): estimator samples done, θ records, updates applied.
RLS_CNT_M, RLS_CNT_REC, RLS_CNT_UPD, RLS_CNT_NCOL = range(4)
# Columns of the regressor (delay line) table: port, taps, ring length, ring offset (the ring is
# stored twice, 2·len values, so that the newest len samples are always one contiguous window,
# newest first), offset of tap 0 in that window, late flag (push in the update phase: lag >= 1),
# offset of the taps in the element's φ.
REG_PORT, REG_N, REG_LEN, REG_BUF, REG_READ, REG_LATE, REG_PHI, REG_NCOL = range(8)

# Columns of the LTI-schedule table (a time-varying LTI element, e.g. a scheduled plant): offset
# of the element's ``[A B]``/``[C D]`` block in ``lti_mat`` (the destination), its size, offset
# of its models' blocks in ``sch_mat`` (model m at SCHED_MAT + m·SCHED_SIZE), offset of its
# per-step model index in ``sch_idx`` (n_steps values).
# A row with SCHED_MODE 1 chooses its model at run time from an estimated zero (the online
# NMP-DOB, delaycomp.loop.ZeroSelection): offsets in rls_theta of θ_a and θ_b, re-design period
# and first step, signal of ẑ, offset in sch_mat of its parameters (z_ref, ln ratio, m_ref,
# last model), and (SCHED_GAIN 1) the offset of [C D] in the block, scaled on each re-design by
# 1/k̂, k̂ = −θ_b/z_ref (the identified gain); its sch_idx row records the model of each step.
# SCHED_BUMPLESS 1: on a change the element's state (SCHED_XU, SCHED_NX) is moved, least-norm,
# so that its first output C_1·x is what the old model gave (output continuity).
(SCHED_DST, SCHED_SIZE, SCHED_MAT, SCHED_IDX, SCHED_MODE, SCHED_TA, SCHED_TB, SCHED_EVERY,
 SCHED_START, SCHED_ZSIG, SCHED_PAR, SCHED_GAIN, SCHED_CD, SCHED_BUMPLESS, SCHED_XU, SCHED_NX,
 SCHED_NCOL) = range(17)

# Columns of the delay-bank table (DelayBankElement, thesis Fig 3.4): ports of the input x and
# the target y; output signals (x delayed by the estimate, τ̂ in s, confidence, hold flag);
# number of candidates, their spacing (steps) and the runner-up separation (grid steps); ring
# buffer of x (offset, length); offset of the candidates' accumulators in bank_acc
# (BANK_ACC_STRIDE values each: Σλ Δx², Σλ Δx·Δy, Σλ Δx·Δx_next — the next candidate's
# regressor — and the residual J); offset of the parameters in bank_par.
# BANK_GAIN: the candidates' gain, BANK_GAIN_FITTED (g_i > 0 fitted) or BANK_GAIN_NOMINAL
# (g = 1: the nominal model's own gain, so an exponential tail still tells the delays apart).
# BANK_SPAN: the increments' span, loop steps (Δx(k) = x(k) − x(k − span)); the target's samples
# are kept in a second ring of the same length right after x's (offset BANK_BUF + BANK_LEN).
(BANK_X, BANK_TARGET, BANK_YD, BANK_TAU, BANK_CONF, BANK_HELD, BANK_N, BANK_STEP, BANK_SEP,
 BANK_BUF, BANK_LEN, BANK_ACC, BANK_PAR, BANK_GAIN, BANK_SPAN, BANK_NCOL) = range(16)
BANK_GAIN_FITTED = 0
BANK_GAIN_NOMINAL = 1
BANK_ACC_STRIDE = 4
# Parameters: λ, hysteresis h, excitation scale E0, hold threshold, initial delay (samples),
# the loop step dt (s).
(BANK_PAR_LAMBDA, BANK_PAR_HYST, BANK_PAR_E0, BANK_PAR_HOLD, BANK_PAR_S0, BANK_PAR_DT,
 BANK_PAR_NCOL) = range(7)
# Float state: Σλ Δy², the estimate in samples, confidence, held.
BANK_S_YY, BANK_S_S, BANK_S_CONF, BANK_S_HELD, BANK_S_NCOL = range(5)
# Integer state: ring slot of the current sample, the chosen candidate (−1: none yet).
BANK_CNT_HEAD, BANK_CNT_CUR, BANK_CNT_NCOL = range(3)

STATUS_OK = 0
STATUS_DIVERGED = 1  # a loop signal left the bound or was not finite (an output of step k)
# a value outside the loop signals was not finite: an estimator's θ or covariance after its
# update of step k (fault = the RLS row), or the ẑ of a model selection at step k (fault =
# n_rls + the schedule row), or a delay bank's accumulators (fault = n_rls + n_sch + its row).
# run.py names it and tells overflow (diverged) from NaN (failed).
STATUS_NONFINITE = 2

# What step_loop runs of its window: whole steps, or (a plant side that must report y(k) before
# it knows u(k)) the output phase of step k0 alone — exogenous signals, outputs, divergence
# test, records; no update, so running step k0 again (STEP_FULL) with its inputs complete gives
# the same step as one full run (the LTI, delay and static outputs are pure functions of the
# state and the inputs; an RLS element's or a model selection's are not: docs/methods/online.md)
STEP_FULL = 0
STEP_OUTPUTS = 1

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
def _push(rg_tab, rg_buf, rg_head, r, v):  # pragma: no cover - compiled
    """Push sample ``v`` into delay line ``r``: written twice, the window start moves back."""
    length = rg_tab[r, REG_LEN]
    head = rg_head[r] - 1
    if head < 0:
        head = length - 1
    bo = rg_tab[r, REG_BUF]
    rg_buf[bo + head] = v
    rg_buf[bo + head + length] = v
    rg_head[r] = head


@numba.njit(cache=True)
def _taps_delay(theta, wo, n, lag0, T):  # pragma: no cover - compiled
    """``delay_from_taps`` (:mod:`delaycomp.estimation.rls`) of ``theta[wo : wo+n]``, s."""
    best = -1.0
    i_star = 0
    for i in range(n):
        a = abs(theta[wo + i])
        if a > best:  # the first maximum, as numpy.argmax
            best = a
            i_star = i
    sign = 1.0 if theta[wo + i_star] >= 0.0 else -1.0
    num = 0.0
    den = 0.0
    lo = i_star - 1 if i_star > 0 else 0
    hi = i_star + 2 if i_star + 2 <= n else n
    for i in range(lo, hi):
        w = sign * theta[wo + i]
        if w > 0.0:  # neighbours of the opposite sign do not count
            num += w * i
            den += w
    centroid = num / den if den > 0.0 else float(i_star)
    return (lag0 + centroid) * T


@numba.njit(cache=True)
def _taps_confidence(theta, wo, n):  # pragma: no cover - compiled
    """Confidence of :func:`_taps_delay`'s estimate, 0 … 1: ``1 − |θ_r|/|θ_i*|``, the dominant
    tap against the runner-up lag (the largest ``|θ_r|`` two or more taps from ``i*``: its
    neighbours share a fractional delay's weight); 0 when every tap is 0."""
    best = -1.0
    i_star = 0
    for i in range(n):
        a = abs(theta[wo + i])
        if a > best:
            best = a
            i_star = i
    runner = 0.0
    for i in range(n):
        if (i - i_star >= 2 or i_star - i >= 2) and abs(theta[wo + i]) > runner:
            runner = abs(theta[wo + i])
    return 1.0 - runner / best if best > 0.0 else 0.0


@numba.njit(cache=True)
def _rls_update(P, pb, ld, theta, phi, g, h, wo, n, lam, cap, e, state, j):  # pragma: no cover
    """One RLS update of element ``j`` with regressor ``phi[wo:wo+n]`` and prior error ``e``.

    ``P[pb + i·ld + q]`` (``i, q < n``; row-major, row stride ``ld >= n``, symmetric) holds the
    covariance up to the downdate left pending by the previous update (scale
    ``c = state[j, RLS_S_C]``, 0 when none; vector ``h[wo:wo+n]``). One sweep over ``P`` applies it, ``P ← c (P − h hᵀ)``, and accumulates
    ``g = P φ`` (eq. 4-15) from the new rows, four rows per sweep of ``g``: row ``i`` of the
    symmetric P is its column ``i``, so ``g += φ_i P[i, :]`` is a contiguous axpy that
    vectorises (a dot-product reduction would not, without fastmath). Then ``d = λ + φᵀg``,
    ``θ += (g/d) e`` (eq. 4-12), and the downdate of eq. 4-14 for this update,
    ``P ← c (P − h hᵀ)`` with ``h = g/√d`` (``h hᵀ = g gᵀ/d = L gᵀ``) and ``c = 1/λ`` — or
    ``trace_cap / trace`` when the new trace, known from the diagonal, would exceed the cap —
    is left pending for the next sweep (or :func:`rls_flush` after the run). ``h_i h_j =
    h_j h_i`` exactly, so P stays bit-for-bit symmetric with no symmetrisation sweep. The
    values are those of an immediate update; only the write of P is deferred.

    Returns 1 when θ and P were updated, 0 when the denominator was not positive (the update
    is skipped; the covariance is unchanged, its pending downdate now applied), −1 when the
    denominator, the new θ or the new trace P is not finite (a numerical fault: the run stops).
    """
    nn = _u(n)
    st = _u(ld)
    for i in range(nn):
        g[wo + i] = 0.0
    c = state[j, RLS_S_C]
    i = _u(0)
    if c != 0.0:
        # the previous update's eq. 4-14, P ← c (P − h hᵀ), and g += φ_i P[i, :] on the way
        while i + _u(4) <= nn:
            r0 = pb + i * st
            r1 = r0 + st
            r2 = r1 + st
            r3 = r2 + st
            a = wo + i
            h0, h1, h2, h3 = h[a], h[a + _u(1)], h[a + _u(2)], h[a + _u(3)]
            p0, p1, p2, p3 = phi[a], phi[a + _u(1)], phi[a + _u(2)], phi[a + _u(3)]
            for q in range(nn):
                hq = h[wo + q]
                v0 = c * (P[r0 + q] - h0 * hq)
                v1 = c * (P[r1 + q] - h1 * hq)
                v2 = c * (P[r2 + q] - h2 * hq)
                v3 = c * (P[r3 + q] - h3 * hq)
                P[r0 + q] = v0
                P[r1 + q] = v1
                P[r2 + q] = v2
                P[r3 + q] = v3
                g[wo + q] += (p0 * v0 + p1 * v1) + (p2 * v2 + p3 * v3)
            i += _u(4)
        while i < nn:
            r0 = pb + i * st
            h0 = h[wo + i]
            p0 = phi[wo + i]
            for q in range(nn):
                v0 = c * (P[r0 + q] - h0 * h[wo + q])
                P[r0 + q] = v0
                g[wo + q] += p0 * v0
            i += _u(1)
        state[j, RLS_S_C] = 0.0
    else:
        while i + _u(4) <= nn:  # g = P φ: the same sums as above
            r0 = pb + i * st
            r1 = r0 + st
            r2 = r1 + st
            r3 = r2 + st
            a = wo + i
            p0, p1, p2, p3 = phi[a], phi[a + _u(1)], phi[a + _u(2)], phi[a + _u(3)]
            for q in range(nn):
                g[wo + q] += (p0 * P[r0 + q] + p1 * P[r1 + q]) + (p2 * P[r2 + q] + p3 * P[r3 + q])
            i += _u(4)
        while i < nn:
            r0 = pb + i * st
            p0 = phi[wo + i]
            for q in range(nn):
                g[wo + q] += p0 * P[r0 + q]
            i += _u(1)
    d = lam  # eq. 4-15: λ + φᵀ P φ
    for i in range(nn):
        d += phi[wo + i] * g[wo + i]
    if not abs(d) < math.inf:
        return -1  # P (or φ) holds an inf/NaN: g = Pφ picks up every entry (0·inf is NaN)
    if not d > 0.0:
        return 0
    s = 1.0 / math.sqrt(d)
    tr = 0.0
    tsum = 0.0  # finite iff every new θ_i is (an overflow of the sum is one too)
    for i in range(nn):
        gi = g[wo + i]
        ti = theta[wo + i] + gi / d * e  # eq. 4-15: gain with forgetting factor; eq. 4-12
        theta[wo + i] = ti
        tsum += ti
        hi = gi * s
        h[wo + i] = hi
        tr += P[pb + i * (st + _u(1))] - hi * hi
    if not (abs(tsum) < math.inf and abs(tr) < math.inf):
        return -1
    c = 1.0 / lam  # eq. 4-14
    if tr * c > cap and tr > 0.0:
        c = cap / tr  # wind-up: scale P down to the trace cap
    state[j, RLS_S_C] = c  # pending: applied by the next update's sweep
    state[j, RLS_S_TR] = c * tr
    return 1


@numba.njit(cache=True)
def _variable_forgetting(P, pb, ld, phi, h, wo, n, c, e, sigma0, lam_min):  # pragma: no cover
    """RLSWVF (thesis ch. 4.4): the forgetting factor of the coming update by the law of
    Fortescue, Kershenbaum & Ydstie (1981), ``λ = 1 − (1 − φᵀK) e²/Σ₀`` with
    ``K = Pφ/(1 + φᵀPφ)``, i.e. ``1 − e²/(Σ₀ (1 + φᵀPφ))``, clamped to ``[lam_min, 1]``.

    ``P`` as :func:`_rls_update` holds it: up to the pending downdate ``c (P − h hᵀ)`` (``c``
    0 when none), so ``φᵀPφ = c (φᵀ P φ − (hᵀφ)²)``. One extra O(n²) pass, for this law only:
    the constant-λ update is left exactly as it is. A non-finite P gives ``lam_min`` (the
    update then reports the fault)."""
    nn = _u(n)
    st = _u(ld)
    q = 0.0
    for i in range(nn):
        r0 = pb + i * st
        acc = 0.0
        for k in range(nn):
            acc += P[r0 + k] * phi[wo + k]
        q += phi[wo + i] * acc
    if c != 0.0:
        hp = 0.0
        for i in range(nn):
            hp += h[wo + i] * phi[wo + i]
        q = c * (q - hp * hp)
    den = sigma0 * (1.0 + q)
    if not den > 0.0:  # 1 + φᵀPφ lost to round-off, or an underflow: forget the most
        return lam_min
    lam = 1.0 - e * e / den
    if not lam >= lam_min:  # also a NaN from a non-finite P or an overflowing e²
        return lam_min
    return 1.0 if lam > 1.0 else lam


@numba.njit(cache=True)
def ftf_init(V, pb, ld, n, lam, p0, state, j):  # pragma: no cover - compiled
    """The fast form's state for ``P(0) = p0·diag(1, λ, …, λ^(n−1))`` (no data yet).

    ``a = b = k̃ = 0``, ``γ = 1``; ``α = 1/p0`` and ``β = λ^(−n)/p0`` are the diagonal ends of
    the augmented ``R_{n+1}(0) = diag(1, λ⁻¹, …, λ⁻ⁿ)/p0``, the only diagonal prior whose
    leading and trailing n × n blocks are ``R(0)`` and ``R(−1) = R(0)/λ`` (the shift structure
    of the prewindowed FIR).
    """
    for i in range(3 * ld):
        V[pb + i] = 0.0
    state[j, RLS_S_ALPHA] = 1.0 / p0
    state[j, RLS_S_BETA] = lam ** (-n) / p0
    state[j, RLS_S_GAMMA] = 1.0
    state[j, RLS_S_TR] = math.nan


@numba.njit(cache=True)
def _ftf_update(V, pb, ld, theta, x, xo, wo, n, lam, p0, e, state, j):  # pragma: no cover
    """One update of element ``j`` by the stabilised fast transversal filter, O(n).

    ``x[xo : xo+n+1] = [x(m), …, x(m−n)]``: the regressor ``φ(m)`` then the sample leaving it,
    so ``φ(m−1) = x[xo+1 : xo+n+1]``. ``V[pb:]`` holds the forward predictor ``a``, the
    backward predictor ``b`` and the a priori gain ``k̃ = P(m−1)φ(m)/λ``, rows ``ld`` apart;
    ``state[j]`` holds ``α, β, γ``. The transversal θ is updated as the exact form does,
    ``θ += γ k̃ e`` (``γ k̃ = P(m−1)φ/(λ + φᵀPφ)``, eq. 4-15, 4-12). Equations as in
    docs/methods/rls.md, "The fast form" (F1 … F9).

    Returns 1 when θ was updated; 0 when the recursion broke down (γ, α or β left their range:
    round-off, or an input that overflowed), in which case the predictors are re-initialised
    (:func:`ftf_init`, θ kept) and θ is not updated; −1 when the new θ is not finite (a
    numerical fault: the run stops).
    """
    nn = _u(n)
    st = _u(ld)
    ao = pb
    bo = pb + st
    ko = bo + st
    alpha = state[j, RLS_S_ALPHA]
    beta = state[j, RLS_S_BETA]
    gam = state[j, RLS_S_GAMMA]
    ef = x[xo]  # F1: forward a priori error e_f = x(m) − aᵀφ(m−1)
    for i in range(nn):
        ef -= V[ao + i] * x[xo + _u(1) + i]
    mu = ef / (lam * alpha)
    ginv = 1.0 / gam + ef * mu  # F2: 1/γ_{n+1}(m) = 1/γ(m−1) + e_f²/(λα)
    gk = gam * ef
    # F3: k̃_{n+1} = [μ; k̃ − μ a] and F4: a ← a + γ(m−1) k̃(m−1) e_f, one pass (old a, k̃)
    carry = mu
    for i in range(nn):
        ki = V[ko + i]
        ai = V[ao + i]
        V[ko + i] = carry
        V[ao + i] = ai + gk * ki
        carry = ki - ai * mu
    c_last = carry  # k̃_{n+1}'s last element
    alpha = lam * alpha + ef * ef * gam  # F5: α(m) = λα + e_f²γ(m−1)
    # F6: the backward a priori error, filtered and from the gain, mixed (error feedback)
    eb_f = x[xo + nn]
    for i in range(nn):
        eb_f -= V[bo + i] * x[xo + i]
    eb_s = lam * beta * c_last
    eb1 = FTF_K1 * eb_f + (1.0 - FTF_K1) * eb_s
    eb2 = FTF_K2 * eb_f + (1.0 - FTF_K2) * eb_s
    eb3 = FTF_K3 * eb_f + (1.0 - FTF_K3) * eb_s
    gam2 = 1.0 / (ginv - c_last * eb3)  # F7: 1/γ(m) = 1/γ_{n+1} − e_b k̃_{n+1,n}
    beta = lam * beta + eb2 * eb2 * gam2  # F8: β(m) = λβ + e_b²γ(m)
    # F9: k̃(m) = k̃_{n+1}[:n] + k̃_{n+1,n} b, b ← b + γ(m) e_b k̃(m), and 1/γ = 1 + k̃ᵀφ
    g2e = gam2 * eb1
    s = 1.0
    for i in range(nn):
        ki = V[ko + i] + c_last * V[bo + i]
        V[ko + i] = ki
        V[bo + i] += g2e * ki
        s += ki * x[xo + i]
    if not (s >= 1.0 - 1e-9 and s < math.inf and alpha > 0.0 and alpha < math.inf
            and beta > 0.0 and beta < math.inf):
        ftf_init(V, pb, ld, n, lam, p0, state, j)  # breakdown: start the predictors afresh
        return 0
    gam = 1.0 / s  # γ(m) from its definition (the stabilised form's third γ)
    state[j, RLS_S_ALPHA] = alpha
    state[j, RLS_S_BETA] = beta
    state[j, RLS_S_GAMMA] = gam
    if not (abs(e) < math.inf):
        return 0
    ge = gam * e
    tsum = 0.0
    for i in range(nn):
        ti = theta[wo + i] + ge * V[ko + i]  # eq. 4-15, 4-12: θ += P(m−1)φ e/(λ + φᵀPφ)
        theta[wo + i] = ti
        tsum += ti
    if not abs(tsum) < math.inf:
        return -1  # θ overflowed or is NaN: a numerical fault, the run stops
    return 1


@numba.njit(cache=True)
def rls_flush(P, pb, ld, h, wo, n, c):  # pragma: no cover - compiled
    """Apply a pending downdate ``P ← c (P − h hᵀ)`` (after the last step of a run)."""
    nn = _u(n)
    st = _u(ld)
    for i in range(nn):
        r0 = pb + i * st
        h0 = h[wo + i]
        for q in range(nn):
            P[r0 + q] = c * (P[r0 + q] - h0 * h[wo + q])


@numba.njit(cache=True)
def _rls_output(kind, j, k, port_ptr, term_sig, term_gain, sig, rls_tab, rls_par, rls_theta,
                rls_phi, rg_tab, rg_buf, rg_head):  # pragma: no cover - compiled
    """Output phase of RLS element ``j`` at step ``k``: its estimator node or its error node."""
    every = rls_tab[j, RLS_EVERY]
    if every != 1 and k % every != 0:
        return  # between estimator samples the outputs hold
    if kind != KIND_RLS:  # KIND_RLS_ERROR: error = target − y_hat, after the target's producers
        sig[rls_tab[j, RLS_ERR]] = _gather(rls_tab[j, RLS_ERR_PORT], port_ptr, term_sig,
                                           term_gain, sig)
        return
    wo = _u(rls_tab[j, RLS_W])
    r0 = rls_tab[j, RLS_REG]
    for r in range(r0, r0 + rls_tab[j, RLS_NREG]):
        if rg_tab[r, REG_LATE] == 0:  # tap 0 is sample k: push it first
            _push(rg_tab, rg_buf, rg_head, r,
                  _gather(rg_tab[r, REG_PORT], port_ptr, term_sig, term_gain, sig))
        src = _u(rg_tab[r, REG_BUF] + rg_head[r] + rg_tab[r, REG_READ])
        dst = wo + _u(rg_tab[r, REG_PHI])
        for i in range(_u(rg_tab[r, REG_N])):
            rls_phi[dst + i] = rg_buf[src + i]
    acc = 0.0  # prior prediction φ(m)ᵀ θ(m−1)
    for i in range(_u(rls_tab[j, RLS_N])):
        acc += rls_phi[wo + i] * rls_theta[wo + i]
    sig[rls_tab[j, RLS_YHAT]] = acc
    if rls_tab[j, RLS_TAU_N] > 0:
        sig[rls_tab[j, RLS_TAU]] = _taps_delay(
            rls_theta, rls_tab[j, RLS_W], rls_tab[j, RLS_TAU_N], rls_tab[j, RLS_LAG0],
            rls_par[rls_tab[j, RLS_PAR] + RLS_PAR_T])
        if rls_tab[j, RLS_TAUC] >= 0:
            sig[rls_tab[j, RLS_TAUC]] = _taps_confidence(rls_theta, rls_tab[j, RLS_W],
                                                         rls_tab[j, RLS_TAU_N])


@numba.njit(cache=True)
def _rls_after_step(j, k, port_ptr, term_sig, term_gain, sig, rls_tab, rls_par, rls_theta,
                    rls_P, rls_phi, rls_g, rls_h, rls_state, rls_cnt, rg_tab, rg_buf, rg_head,
                    rls_hist, rls_hist_tr, rls_hist_k):  # pragma: no cover - compiled
    """Update phase of RLS element ``j`` at step ``k`` (every output of the step is final).

    Returns False when the update left θ or the covariance non-finite (nothing recorded)."""
    every = rls_tab[j, RLS_EVERY]
    if every != 1 and k % every != 0:
        return True
    # the same sum as the error output: target terms, then − y_hat
    e = _gather(rls_tab[j, RLS_TARGET], port_ptr, term_sig, term_gain, sig) \
        - sig[rls_tab[j, RLS_YHAT]]
    po = rls_tab[j, RLS_PAR]
    dead = rls_par[po + RLS_PAR_DEAD]
    ae = abs(e)
    if rls_tab[j, RLS_ALG] == RLS_FAST:  # no dead zone nor freeze (validated): every sample
        rg = rls_tab[j, RLS_REG]
        done = _ftf_update(
            rls_P, _u(rls_tab[j, RLS_P]), rls_tab[j, RLS_LD], rls_theta, rg_buf,
            _u(rg_tab[rg, REG_BUF] + rg_head[rg] + rg_tab[rg, REG_READ]),
            _u(rls_tab[j, RLS_W]), rls_tab[j, RLS_N], rls_par[po + RLS_PAR_LAMBDA],
            rls_par[po + RLS_PAR_P0], e, rls_state, j)
    elif not (dead > 0.0 and ae <= dead) and not ae > rls_par[po + RLS_PAR_FREEZE]:
        lam = rls_par[po + RLS_PAR_LAMBDA]
        if rls_par[po + RLS_PAR_SIGMA0] > 0.0:  # RLSWVF: λ of this update from the law
            lam = _variable_forgetting(
                rls_P, _u(rls_tab[j, RLS_P]), rls_tab[j, RLS_LD], rls_phi, rls_h,
                _u(rls_tab[j, RLS_W]), rls_tab[j, RLS_N], rls_state[j, RLS_S_C], e,
                rls_par[po + RLS_PAR_SIGMA0], rls_par[po + RLS_PAR_LMIN])
            rls_state[j, RLS_S_LAM] = lam
        done = _rls_update(
            rls_P, _u(rls_tab[j, RLS_P]), rls_tab[j, RLS_LD], rls_theta, rls_phi, rls_g,
            rls_h, _u(rls_tab[j, RLS_W]), rls_tab[j, RLS_N], lam,
            rls_par[po + RLS_PAR_CAP], e, rls_state, j)
    else:
        done = 0
    if done < 0:
        return False
    rls_cnt[j, RLS_CNT_UPD] += done
    if rls_tab[j, RLS_LAMO] >= 0:  # λ of the last update, seen from the next step on
        sig[rls_tab[j, RLS_LAMO]] = rls_state[j, RLS_S_LAM]
    r0 = rls_tab[j, RLS_REG]
    for r in range(r0, r0 + rls_tab[j, RLS_NREG]):
        if rg_tab[r, REG_LATE] != 0:  # lagged taps: sample k enters after the update
            _push(rg_tab, rg_buf, rg_head, r,
                  _gather(rg_tab[r, REG_PORT], port_ptr, term_sig, term_gain, sig))
    m = rls_cnt[j, RLS_CNT_M]
    every_rec = rls_tab[j, RLS_HEVERY]
    if every_rec > 0 and m % every_rec == 0:  # record the posterior θ(m)
        row = rls_cnt[j, RLS_CNT_REC]
        n = rls_tab[j, RLS_N]
        ho = rls_tab[j, RLS_HIST] + row * n
        wo = rls_tab[j, RLS_W]
        for i in range(n):
            rls_hist[ho + i] = rls_theta[wo + i]
        rls_hist_tr[rls_tab[j, RLS_HROW] + row] = rls_state[j, RLS_S_TR]
        rls_hist_k[rls_tab[j, RLS_HROW] + row] = k
        rls_cnt[j, RLS_CNT_REC] = row + 1
    rls_cnt[j, RLS_CNT_M] = m + 1
    return True


@numba.njit(cache=True)
def _bank_output(j, k, port_ptr, term_sig, term_gain, sig, bank_tab, bank_par, bank_buf,
                 bank_state, bank_cnt):  # pragma: no cover - compiled
    """Output phase of delay bank ``j`` at step ``k``: push ``x(k)``, then ``x(k − s)`` with
    the estimate ``s`` (samples) of the previous update, linear between neighbouring samples
    as a delay element reads (never the future), and ``τ̂ = s·dt``, confidence, held."""
    bo = bank_tab[j, BANK_BUF]
    length = bank_tab[j, BANK_LEN]
    head = bank_cnt[j, BANK_CNT_HEAD]  # ring slot of sample k
    bank_buf[bo + head] = _gather(bank_tab[j, BANK_X], port_ptr, term_sig, term_gain, sig)
    s = bank_state[j, BANK_S_S]
    pos = k - s
    if pos < 0.0:
        v = 0.0  # before t = τ̂: the input's initial value
    else:
        i0 = int(pos)
        frac = pos - i0
        slot = head - (k - i0)
        if slot < 0:
            slot += length
        v = bank_buf[bo + slot]
        if frac > 0.0:  # then i0 + 1 <= k
            slot += 1
            if slot == length:
                slot = 0
            v += frac * (bank_buf[bo + slot] - v)
    sig[bank_tab[j, BANK_YD]] = v
    sig[bank_tab[j, BANK_TAU]] = s * bank_par[bank_tab[j, BANK_PAR] + BANK_PAR_DT]
    sig[bank_tab[j, BANK_CONF]] = bank_state[j, BANK_S_CONF]
    sig[bank_tab[j, BANK_HELD]] = bank_state[j, BANK_S_HELD]


@numba.njit(cache=True)
def _bank_pair(acc, ca, na, upper, syy, nominal):  # pragma: no cover - compiled
    """The two-tap fit ``Δy ≈ a·Δx_c + b·Δx_nb`` of a bank's chosen candidate (accumulators at
    ``ca``) and a neighbour (at ``na``; ``upper``: the next one, whose cross sum is held by
    ``c``): ``(f, residual)``, ``f = b/(a + b)`` in [0, 1] — exact for a delay read by linear
    interpolation between the two — and the fit's weighted residual. ``nominal``: ``a + b = 1``,
    one parameter. An ill-conditioned pair gives ``f = 0`` and the one-tap residual of c."""
    saa = acc[ca]
    sbb = acc[na]
    sab = acc[ca + 2] if upper else acc[na + 2]
    say = acc[ca + 1]
    sby = acc[na + 1]
    if nominal:
        # Δy − Δx_c ≈ f·(Δx_nb − Δx_c)
        den = saa + sbb - 2.0 * sab
        if not den > 1e-12 * (saa + sbb):
            return 0.0, acc[ca + 3]
        f = (sby - say - sab + saa) / den
        f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
        # Σλ (Δy − Δx_c − f (Δx_nb − Δx_c))²
        res = (syy - 2.0 * say + saa) - 2.0 * f * (sby - say - sab + saa) + f * f * den
        return f, res
    det = saa * sbb - sab * sab
    if not (det > 1e-12 * saa * sbb and det > 0.0):
        return 0.0, acc[ca + 3]
    ga = (sbb * say - sab * sby) / det
    gb = (saa * sby - sab * say) / det
    if not ga + gb > 0.0:
        return 0.0, acc[ca + 3]
    f = gb / (ga + gb)
    if f < 0.0 or f > 1.0:  # the delay is not between the two: the one-tap fit of c
        return (0.0 if f < 0.0 else 1.0), acc[ca + 3] if f < 0.0 else acc[na + 3]
    return f, syy - ga * say - gb * sby


@numba.njit(cache=True)
def _bank_update(j, port_ptr, term_sig, term_gain, sig, bank_tab, bank_par, bank_buf, bank_acc,
                 bank_state, bank_cnt):  # pragma: no cover - compiled
    """Update phase of delay bank ``j`` (every output of the step is final), O(n_grid).

    Increments over ``span`` steps, ``Δx(k) = x(k) − x(k − span)`` (and Δy alike). Per
    candidate ``d_i = i·step``: the weighted sums of ``Δx(k − d_i)²``, ``Δx(k − d_i)·Δy(k)``
    and ``Δx(k − d_i)·Δx(k − d_{i+1})`` (λ), and the residual of the one-gain least-squares
    fit, ``J_i = Σλ Δy² − (Σλ Δx·Δy)²/Σλ Δx²`` (``Σλ Δy²`` when the fit's gain is not
    positive). The chosen candidate ``c`` moves to the smallest ``J`` only when it is below
    ``(1 − h)·J_c`` (hysteresis); the confidence is ``(1 − J_c/J_runner-up)·E/(E + E0)``
    (runner-up: the smallest ``J`` more than ``separation`` grid steps away; ``E = Σλ Δx²``
    at ``c``); the refined delay ``d_c + f·(d_nb − d_c)``, ``f`` from the two-tap fit
    (:func:`_bank_pair`) on ``c`` and the neighbour whose fit leaves the smaller residual, is
    taken when the confidence reaches the threshold; otherwise the estimate holds.

    Returns False when ``Σλ Δy²`` is not finite (a numerical fault: the run stops)."""
    po = bank_tab[j, BANK_PAR]
    lam = bank_par[po + BANK_PAR_LAMBDA]
    bo = bank_tab[j, BANK_BUF]
    length = bank_tab[j, BANK_LEN]
    head = bank_cnt[j, BANK_CNT_HEAD]
    span = bank_tab[j, BANK_SPAN]
    y = _gather(bank_tab[j, BANK_TARGET], port_ptr, term_sig, term_gain, sig)
    yo = bo + length  # the target's ring
    bank_buf[yo + head] = y
    back = head - span
    if back < 0:
        back += length
    dy = y - bank_buf[yo + back]  # Δy(k) = y(k) − y(k − span)
    syy = lam * bank_state[j, BANK_S_YY] + dy * dy
    bank_state[j, BANK_S_YY] = syy
    if not abs(syy) < math.inf:
        return False
    n = bank_tab[j, BANK_N]
    step = bank_tab[j, BANK_STEP]
    ao = bank_tab[j, BANK_ACC]
    nominal = bank_tab[j, BANK_GAIN] == BANK_GAIN_NOMINAL
    best = math.inf
    i_best = 0
    phi_prev = 0.0
    for i in range(n):
        slot = head - i * step  # sample k − d_i (a slot never written holds 0: before t = 0)
        if slot < 0:
            slot += length
        prev = slot - span
        if prev < 0:
            prev += length
        phi = bank_buf[bo + slot] - bank_buf[bo + prev]
        a = ao + i * BANK_ACC_STRIDE
        sxx = lam * bank_acc[a] + phi * phi
        sxy = lam * bank_acc[a + 1] + phi * dy
        bank_acc[a] = sxx
        bank_acc[a + 1] = sxy
        if i > 0:  # the previous candidate's cross sum with this regressor
            bank_acc[a - BANK_ACC_STRIDE + 2] = lam * bank_acc[a - BANK_ACC_STRIDE + 2] \
                + phi_prev * phi
        phi_prev = phi
        res = syy
        if nominal:  # g = 1: Σλ (Δy − Δx)²
            res = syy - 2.0 * sxy + sxx
            if res < 0.0:
                res = 0.0
        elif sxx > 0.0 and sxy > 0.0:  # a positive gain g = Σxy/Σxx fits
            res = syy - sxy * sxy / sxx
            if res < 0.0:  # round-off of a perfect fit
                res = 0.0
        bank_acc[a + 3] = res
        if res < best:  # the first minimum
            best = res
            i_best = i
    cur = bank_cnt[j, BANK_CNT_CUR]
    if cur < 0 or best < (1.0 - bank_par[po + BANK_PAR_HYST]) \
            * bank_acc[ao + cur * BANK_ACC_STRIDE + 3]:
        cur = i_best  # hysteresis: switch only on a clear improvement
        bank_cnt[j, BANK_CNT_CUR] = cur
    ca = ao + cur * BANK_ACC_STRIDE
    j_cur = bank_acc[ca + 3]
    sep = bank_tab[j, BANK_SEP]
    runner = math.inf
    for i in range(n):
        if (i - cur > sep or cur - i > sep) and bank_acc[ao + i * BANK_ACC_STRIDE + 3] < runner:
            runner = bank_acc[ao + i * BANK_ACC_STRIDE + 3]
    if runner > 0.0:
        contrast = 1.0 - j_cur / runner  # 1 when no candidate is that far away (runner = inf)
        if contrast < 0.0:
            contrast = 0.0
    else:
        contrast = 0.0  # a far candidate fits perfectly too (at rest: nothing fits anything)
    energy = bank_acc[ca]
    den = energy + bank_par[po + BANK_PAR_E0]
    conf = contrast * energy / den if den > 0.0 else 0.0  # E0 > 0 (compile): a guard only
    bank_state[j, BANK_S_CONF] = conf
    if conf >= bank_par[po + BANK_PAR_HOLD]:
        # refine between c and the neighbour whose two-tap fit leaves the smaller residual
        s_best = float(cur * step)
        r_best = math.inf
        for nb in (cur - 1, cur + 1):
            if 0 <= nb < n:
                f, res = _bank_pair(bank_acc, ao + cur * BANK_ACC_STRIDE,
                                    ao + nb * BANK_ACC_STRIDE, nb > cur, syy, nominal)
                if res < r_best:
                    r_best = res
                    s_best = (cur + f * (nb - cur)) * step
        bank_state[j, BANK_S_S] = s_best
        bank_state[j, BANK_S_HELD] = 0.0
    else:
        bank_state[j, BANK_S_HELD] = 1.0  # hold the last confident estimate
    head += 1
    bank_cnt[j, BANK_CNT_HEAD] = 0 if head == length else head
    return True


@numba.njit(cache=True)
def _select_model(s, k, sch_tab, sch_mat, sch_idx, rls_theta, lti_mat, sig, xu, cb,
                  nb):  # pragma: no cover - compiled
    """Schedule row ``s`` at step ``k``: ẑ = −θ_b/θ_a into its signal and, on a re-design
    step, the grid model nearest to ẑ (log scale) into ``lti_mat`` if it differs.

    Returns False, changing nothing, when ẑ is not finite (θ_a = 0, or the ratio overflows)."""
    io = sch_tab[s, SCHED_IDX]
    po = sch_tab[s, SCHED_PAR]
    ta = rls_theta[sch_tab[s, SCHED_TA]]
    z = -rls_theta[sch_tab[s, SCHED_TB]] / ta if ta != 0.0 else math.nan
    if not abs(z) < math.inf:
        return False
    sig[sch_tab[s, SCHED_ZSIG]] = z
    m = sch_idx[io] if k == 0 else sch_idx[io + k - 1]
    start = sch_tab[s, SCHED_START]
    new = m
    redesign = k >= start and (k - start) % sch_tab[s, SCHED_EVERY] == 0 and z > 0.0
    if redesign:
        x = sch_mat[po + 2] + math.log(z / sch_mat[po]) / sch_mat[po + 1]
        if x < 0.0:
            x = 0.0
        elif x > sch_mat[po + 3]:
            x = sch_mat[po + 3]
        new = np.int64(math.floor(x + 0.5))
    sch_idx[io + k] = new
    size = sch_tab[s, SCHED_SIZE]
    src = sch_tab[s, SCHED_MAT] + new * size
    dst = sch_tab[s, SCHED_DST]
    cd = sch_tab[s, SCHED_CD]
    g = 1.0
    if redesign and sch_tab[s, SCHED_GAIN] != 0:
        g = -sch_mat[po] / rls_theta[sch_tab[s, SCHED_TB]]  # 1/k̂
        if not (g > 0.0 and math.isfinite(g)):
            g = 1.0
    elif new == m:
        return True
    nx = sch_tab[s, SCHED_NX]
    xo = cb + _u(sch_tab[s, SCHED_XU])
    xp = nb + _u(sch_tab[s, SCHED_XU])  # the previous step's block: its input u(k − 1)
    w = cd // nx if nx > 0 else 0       # nx + nu
    y_old = 0.0
    for i in range(w):  # first output, old model, at x(k) and u(k − 1) ≈ u(k)
        y_old += lti_mat[dst + cd + i] * (xu[xo + i] if i < nx else xu[xp + i])
    for c in range(cd):
        lti_mat[dst + c] = sch_mat[src + c]
    for c in range(cd, size):
        lti_mat[dst + c] = g * sch_mat[src + c]
    if sch_tab[s, SCHED_BUMPLESS] != 0 and nx > 0:
        y_new = 0.0
        cc = 0.0
        for i in range(w):
            ci = lti_mat[dst + cd + i]
            if i < nx:
                y_new += ci * xu[xo + i]
                cc += ci * ci
            else:
                y_new += ci * xu[xp + i]
        if cc > 0.0 and y_new != y_old:
            step = (y_old - y_new) / cc  # least-norm x change with C_1·x unchanged
            for i in range(nx):
                xu[xo + i] += step * lti_mat[dst + cd + i]
    return True


@numba.njit(cache=True)
def step_loop(k0, k1, phase, exo, order_kind, order_idx, port_ptr, term_sig, term_gain,
              lti_tab, lti_mat, lti_out, xu,
              dl_tab, dl_samples, dl_buf, dl_head,
              st_tab, st_par,
              rls_tab, rls_par, rls_theta, rls_P, rls_phi, rls_g, rls_h, rls_state, rls_cnt,
              rg_tab, rg_buf, rg_head, rls_hist, rls_hist_tr, rls_hist_k,
              sch_tab, sch_mat, sch_idx,
              sig, rec, out, bound, n_bounded,
              bank_tab, bank_par, bank_buf, bank_acc, bank_state,
              bank_cnt):  # pragma: no cover - compiled
    """Run steps ``k0 .. k1-1`` of a compiled loop; mutates the state arrays, ``sig`` and ``out``.

    The state arrays carry everything between calls, so consecutive windows (``0 .. k1``, then
    ``k1 .. k2``) run the same steps as one call ``0 .. k2`` (the step objects of
    :mod:`delaycomp.online` call it one step at a time).

    Parameters
    ----------
    k0, k1 : int
        The window: steps ``k0 <= k < k1`` (a whole run: ``0, n_steps``).
    phase : int
        ``STEP_FULL``; or ``STEP_OUTPUTS``: step ``k0``'s output phase only (up to and with its
        records), no update, returns ``k0``.
    exo : float64[k1 - k0, n_exo]
        Exogenous signals of the window's steps, row ``k − k0`` (signal indices
        ``0 .. n_exo-1``).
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
    rls_tab, rls_par : int64[n_rls, RLS_NCOL], float64[n_rls * RLS_PAR_NCOL]
        RLS tables and parameters (see :class:`~delaycomp.sim.compile.RLSTables`).
    rls_theta, rls_P : float64[:], float64[:]
        θ (initial θ0 in) and covariances (``p0·I`` in; ``n`` rows of stride ``RLS_LD``) — for
        a fast element (``RLS_ALG``) its ``a, b, k̃`` instead (3 rows, :func:`ftf_init` in).
    rls_phi, rls_g, rls_h : float64[:]
        Per element its regressor, ``P φ`` and pending downdate vector (same offsets as θ).
    rls_state, rls_cnt : float64[n_rls, RLS_S_NCOL], int64[n_rls, RLS_CNT_NCOL]
        Pending downdate scale and trace P (``[0, n·p0]`` in; a fast element: ``[0, NaN]`` and
        its ``α, β, γ``, :func:`ftf_init`); estimator samples, θ records
        and updates done (zeros in). A downdate may be pending on return: see
        :func:`rls_flush`.
    rg_tab, rg_buf, rg_head : int64[n_reg, REG_NCOL], float64[:], int64[n_reg]
        Delay lines of the regressors (zeros in).
    rls_hist, rls_hist_tr, rls_hist_k : float64[:], float64[:], int64[:]
        θ history (rows of n), trace P and step index of each record.
    sch_tab, sch_mat, sch_idx : int64[n_sch, SCHED_NCOL], float64[:], int64[:]
        LTI schedules (see :class:`~delaycomp.sim.compile.ScheduleTables`): on a step whose
        model differs from the previous step's, the element's ``[A B]``/``[C D]`` block in
        ``lti_mat`` is overwritten with that model's (``lti_mat`` is then the run's own copy).
    sig : float64[n_sig]
        Signal vector (zeros in).
    rec : uint64[n_rec]
        Signal index per recorded trace.
    out : float64[n_rec, k1 - k0]
        Recorded traces, column ``k − k0``.
    bound : float
        Divergence bound on ``|signal|`` of the loop signals ``n_exo … n_bounded − 1``.
    n_bounded : int
        Signals from here on are estimator outputs in their own units (an RLS ``tau_hat``):
        only a non-finite value stops the run there.
    bank_tab, bank_par, bank_buf, bank_acc : int64[n_bank, BANK_NCOL], float64[:],
        float64[:], float64[:]
        Delay banks (see :class:`~delaycomp.sim.compile.BankTables`): tables, parameters,
        ring buffers and the candidates' accumulators (zeros in).
    bank_state, bank_cnt : float64[n_bank, BANK_S_NCOL], int64[n_bank, BANK_CNT_NCOL]
        Per bank ``Σλ Δy²``, previous target, estimate (samples; the initial delay in),
        confidence, held; ring slot and chosen candidate (``[0, −1]`` in).

    Returns
    -------
    status : int
        ``STATUS_OK``, ``STATUS_DIVERGED`` or ``STATUS_NONFINITE``.
    k : int
        ``k1`` when ok (``k0`` for ``STEP_OUTPUTS``); otherwise the step at which the run
        stopped. Recorded: steps ``k0 … k−1``, and step ``k`` too when an estimator's update
        faulted (its outputs were finite and recorded before the update).
    fault : int
        −1 (ok, or a signal stopped the run: ``sig`` holds step ``k``'s); for
        ``STATUS_NONFINITE`` the RLS row whose update faulted, or ``n_rls`` + the schedule row
        whose ẑ was not finite, or ``n_rls + n_sch`` + the delay bank whose sums were not.
    """
    n_exo = exo.shape[1]
    n_el = order_kind.shape[0]
    n_lti = lti_tab.shape[0]
    n_dl = dl_tab.shape[0]
    n_rls = rls_tab.shape[0]
    n_sig = sig.shape[0]
    n_rec = rec.shape[0]
    n_sch = sch_tab.shape[0]
    n_bank = bank_tab.shape[0]
    half = _u(xu.shape[0] // 2)
    for k in range(k0, k1):
        w = k - k0  # the step's row of exo and column of out
        # a scheduled LTI element takes the model of step k (its state is carried as it is:
        # same realisation, docs/methods/time_varying_plant.md); lti_mat holds step 0's already
        for s in range(n_sch):
            if sch_tab[s, SCHED_MODE] != 0:
                continue  # chosen at run time, below
            io = sch_tab[s, SCHED_IDX]
            m = sch_idx[io + k]
            if k > 0 and m != sch_idx[io + k - 1]:
                size = sch_tab[s, SCHED_SIZE]
                src = sch_tab[s, SCHED_MAT] + m * size
                dst = sch_tab[s, SCHED_DST]
                for c in range(size):
                    lti_mat[dst + c] = sch_mat[src + c]
        # xu holds two copies of every element's [x; u]: step k reads block k % 2 and writes the
        # next state into the other, so no scratch copy (and no store-forwarding stall)
        cb = _u(k & 1) * half
        nb = half - cb
        for i in range(n_exo):
            sig[i] = exo[w, i]
        for s in range(n_sch):
            if sch_tab[s, SCHED_MODE] != 0 and not _select_model(
                    s, k, sch_tab, sch_mat, sch_idx, rls_theta, lti_mat, sig, xu, cb, nb):
                return STATUS_NONFINITE, k, n_rls + s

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
            elif kind == KIND_DELAY_BANK:
                _bank_output(j, k, port_ptr, term_sig, term_gain, sig, bank_tab, bank_par,
                             bank_buf, bank_state, bank_cnt)
            elif kind >= KIND_RLS:  # KIND_RLS, KIND_RLS_ERROR
                _rls_output(kind, j, k, port_ptr, term_sig, term_gain, sig, rls_tab, rls_par,
                            rls_theta, rls_phi, rg_tab, rg_buf, rg_head)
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
        for i in range(n_exo, n_bounded):  # exogenous: open loop, checked finite before
            if not abs(sig[i]) <= bound:
                return STATUS_DIVERGED, k, -1
        for i in range(n_bounded, n_sig):  # a delay estimate in s: only inf/NaN stops the run
            if not math.isfinite(sig[i]):
                return STATUS_DIVERGED, k, -1
        for i in range(n_rec):
            out[i, w] = sig[rec[i]]
        if phase == STEP_OUTPUTS:
            return STATUS_OK, k, -1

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
        for j in range(n_rls):
            if not _rls_after_step(j, k, port_ptr, term_sig, term_gain, sig, rls_tab, rls_par,
                                   rls_theta, rls_P, rls_phi, rls_g, rls_h, rls_state, rls_cnt,
                                   rg_tab, rg_buf, rg_head, rls_hist, rls_hist_tr, rls_hist_k):
                return STATUS_NONFINITE, k, j  # step k's outputs are recorded and finite
        for j in range(n_bank):
            if not _bank_update(j, port_ptr, term_sig, term_gain, sig, bank_tab, bank_par,
                                bank_buf, bank_acc, bank_state, bank_cnt):
                return STATUS_NONFINITE, k, n_rls + n_sch + j
    return STATUS_OK, k1, -1
