"""Gain, phase and delay margins of a SISO loop L(s)·e^{-sτ} (thesis ch. 5.2, Fig. 5.3-5.8).

:func:`loop_margins` lists every crossover of one loop; :func:`batch_margins` gives the margins
of many loops from their responses on a common grid (Monte Carlo studies).

Method: docs/methods/loop_analysis.md
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
from numba import njit

from ..results import Margins
from .open_loop import (
    BOUNDARY_RTOL,
    OpenLoop,
    SumLoop,
    as_loop,
    check_omega,
    loop_poles,
    open_loop_unstable_poles,
    phase_grid,
    winding_number,
    wrap_phase,
)

__all__ = ["Margins", "batch_margins", "loop_margins"]

_DB_PER_NEPER = 20.0 / math.log(10.0)
#: A sample within this many radians (or nepers) of a crossing level only *touches* it.
_TOUCH_TOL = 1e-12


def _pm_of_phase(phase_rad: float) -> float:
    """PM (deg) from the loop phase at a gain crossover: (arg L mod 360°) - 180°."""
    return float(np.remainder(math.degrees(phase_rad), 360.0) - 180.0)


def _strict_sign(x: np.ndarray, tol: float) -> np.ndarray:
    """Sign of ``x`` with |x| <= tol (and nan) mapped to 0 (a touch, not a side)."""
    s = np.sign(x)
    s[~(np.abs(x) > tol)] = 0.0
    return s


def _brackets(sgn: np.ndarray) -> list[tuple[int, int]]:
    """Index pairs (i, j), consecutive among the non-zero signs, where the sign flips."""
    idx = np.flatnonzero(sgn != 0)
    flips = np.flatnonzero(sgn[idx[1:]] != sgn[idx[:-1]])
    return [(int(idx[f]), int(idx[f + 1])) for f in flips]


def loop_margins(L, *, delay: float = 0.0, omega=None, max_crossings: int = 100) -> Margins:
    """Gain, phase and delay margins of ``L``·e^{-sτ}, with every crossover listed.

    Parameters
    ----------
    L : control.TransferFunction, control.StateSpace or DelaySum
        SISO loop transfer function, continuous or discrete (``dt > 0``; evaluated on
        z = e^{jωΔt}, frequencies up to π/Δt); or a continuous sum of delayed terms
        Σ R_k(s)·e^(−sτ_k) (:class:`~delaycomp.analysis.open_loop.DelaySum`: a Smith
        predictor with a wrong model delay).
    delay : float, optional
        Loop delay τ in seconds (default 0). For a discrete loop, a whole number of samples.
    omega : array_like of float, optional
        Strictly increasing positive search grid in rad/s. Default :func:`default_grid`, which
        contains every gain crossover. Crossings are searched between ``omega[0]`` and
        ``omega[-1]``; ω = 0 (and ω = π/Δt for a discrete loop) are checked analytically.
    max_crossings : int, optional
        Cap on the number of phase (and of gain) crossings kept, lowest frequencies first
        (default 100). A delay makes the phase fall without bound, so there are infinitely
        many phase crossings; the grid's upper end and this cap bound them.

    Returns
    -------
    Margins
        With ``stable`` and ``unstable_poles`` (Z, the closed-loop poles in the unstable
        region), and for an unstable loop its rightmost closed-loop pole ``max_real_pole`` ±
        j·``max_real_pole_freq``.

    Notes
    -----
    The grid is first bisected wherever the phase of L moves by more than 45° between
    samples (light damping); the delay phase -ωτ is added analytically, so it never needs
    unwrapping. A crossing is bracketed by a sign change of ln|L| (gain) or of
    arg L + 180° - 360°·n (phase) between samples and solved by vectorised bisection in ln ω
    on the exact response, to ~1e-14 relative in ω. Samples lying on a level (within 1e-12) only
    touch it: a phase that sits at -180° (L = k/s²) has no crossover; nor is the 180° phase
    jump at an undamped pole on the boundary (±jω₀) a crossover. A sum of delayed terms has no
    delay phase to add analytically: its own phase is unwrapped on a grid bisected to 45° steps.

    Closed-loop stability: from the poles of 1/(1 + L) for a rational loop (Z = the poles with
    Re s > 0, or |z| > 1); with a delay from the Nyquist count Z = N + P, and the RHP roots of
    1 + L(s)·e^(−sτ) are then located (Padé and grid starting points, Newton on the exact
    expression) and kept only if there are exactly Z of them.

    Examples
    --------
    >>> import control
    >>> from delaycomp.analysis.margins import loop_margins
    >>> L = control.tf([2.0], [1.0, 3.0, 3.0, 1.0])         # 2/(s + 1)³
    >>> m = loop_margins(L)                                 # GM = 20·log10(8/2) at √3 rad/s
    >>> round(m.gm_db, 2), round(m.wpc, 4), round(m.pm_deg, 1), m.stable
    (12.04, 1.7321, 67.6, True)
    >>> round(m.dm_s, 3)                                    # delay margin, s
    1.539
    >>> loop_margins(L, delay=0.5).stable, loop_margins(L, delay=2.0).stable
    (True, False)
    """
    loop = as_loop(L, delay)
    max_crossings = int(max_crossings)
    if max_crossings < 1:
        raise ValueError(f"max_crossings must be >= 1, got {max_crossings}")
    w0 = loop.grid() if omega is None else check_omega(omega, loop)
    w, v, ph_rat = phase_grid(loop, w0)
    keep = (w >= w0[0]) & (w <= w0[-1])
    w, v, ph_rat = w[keep], v[keep], ph_rat[keep]
    tau = loop.delay
    u = np.log(w)

    def phase_at(x: np.ndarray) -> np.ndarray:
        """Continuous phase (rad) at x rad/s: unwrapped from the grid sample at or below x."""
        i = np.clip(np.searchsorted(w, x, side="right") - 1, 0, w.size - 1)
        return ph_rat[i] + wrap_phase(np.angle(loop.rational(x)) - ph_rat[i]) - x * tau

    gain_truncated = phase_truncated = False  # each kind has its own cap
    # undamped poles on the boundary (±jω₀, z = e^{±jω₀Δt}, z = -1): the curve runs through
    # infinity there and its phase jumps by 180°, which is no crossover of the finite curve
    pole_w = np.sort(np.array([wp for wp, _ in loop.boundary_poles()], dtype=float))

    def across_pole(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Per bracket (w[a], w[b]): does a boundary pole lie in it (ends included)?"""
        return (np.searchsorted(pole_w, w[a], side="left")
                < np.searchsorted(pole_w, w[b], side="right"))

    # --- gain crossovers: sign changes of ln|L| --------------------------------------------
    with np.errstate(divide="ignore"):
        lm = np.log(np.abs(v))
    br = np.array(_brackets(_strict_sign(lm, _TOUCH_TOL)), dtype=int).reshape(-1, 2)
    gi, gj = br[:, 0], br[:, 1]
    ok = np.isfinite(lm[gi]) & np.isfinite(lm[gj]) & ~across_pole(gi, gj)
    gi, gj = gi[ok], gj[ok]
    if gi.size > max_crossings:
        gain_truncated = True
        gi, gj = gi[:max_crossings], gj[:max_crossings]
    wc = np.exp(_bisect(lambda x: np.log(np.abs(loop.rational(np.exp(x)))), u[gi], u[gj]))
    gains = [(float(a), _pm_of_phase(float(b))) for a, b in zip(wc, phase_at(wc), strict=True)]
    # --- phase crossovers: arg L + π = 2π·n ------------------------------------------------
    q = (ph_rat - w * tau + math.pi) / (2.0 * math.pi)
    near = np.round(q)
    touching = ~(np.abs(q - near) > _TOUCH_TOL)
    idx = np.flatnonzero(~touching)
    phases: list[tuple[float, float]] = []
    origin_cross = _boundary_crossing(loop, 0.0)
    if origin_cross is not None:
        phases.append(origin_cross)
    # every level n strictly between q[a] and q[b] of consecutive non-touching samples, in
    # the order the curve passes them (brackets by frequency, levels along the bracket)
    pa, pb = idx[:-1], idx[1:]
    first = np.floor(np.minimum(q[pa], q[pb])) + 1.0
    count = np.ceil(np.maximum(q[pa], q[pb])) - first
    keep = (count > 0) & ~across_pole(pa, pb)
    pa, pb, first, count = pa[keep], pb[keep], first[keep], count[keep].astype(np.int64)
    room = max_crossings - len(phases)
    total = int(count.sum())
    if total > room:
        phase_truncated = True
    n_take = min(total, room)
    rep = np.repeat(np.arange(pa.size), count)[:n_take]
    k = np.arange(rep.size) - np.repeat(np.cumsum(count) - count, count)[:n_take]
    falling = q[pb[rep]] < q[pa[rep]]
    level = np.where(falling, first[rep] + count[rep] - 1 - k, first[rep] + k)
    target = 2.0 * math.pi * level - math.pi
    wp = np.exp(_bisect(lambda x: phase_at(np.exp(x)) - target, u[pa[rep]], u[pb[rep]]))
    mags = np.abs(loop.rational(wp))
    phases += [(float(a), _gm_db(float(m))) for a, m in zip(wp, mags, strict=True)]
    if loop.discrete and not phase_truncated:
        nyq = _boundary_crossing(loop, loop.nyquist_frequency)
        if nyq is not None:
            if len(phases) == max_crossings:
                phase_truncated = True
            else:
                phases.append(nyq)
    # --- summary ---------------------------------------------------------------------------
    if phases:
        k = int(np.argmin([abs(g) for _, g in phases]))
        wpc, gm_db = phases[k]
    else:
        wpc, gm_db = math.nan, math.inf
    if gains:
        k = int(np.argmin([abs(p) for _, p in gains]))
        wgc, pm_deg = gains[k]
        dm = min(math.radians(p % 360.0) / wc for wc, p in gains)
    else:
        wgc, pm_deg, dm = math.nan, math.inf, math.inf
    stable, n_unstable, pole = _closed_loop(loop)
    return Margins(gm_db=float(gm_db), pm_deg=float(pm_deg), wgc=float(wgc), wpc=float(wpc),
                   dm_s=float(dm), stable=stable,
                   phase_crossings=tuple((float(a), float(b)) for a, b in phases),
                   gain_crossings=tuple((float(a), float(b)) for a, b in gains),
                   truncated=gain_truncated or phase_truncated,
                   delay_s=float(loop.spin_delay if isinstance(loop, SumLoop) else loop.delay),
                   max_real_pole=float(pole.real), max_real_pole_freq=float(abs(pole.imag)),
                   unstable_poles=n_unstable)


def _bisect(f, lo, hi, *, xtol: float = 1e-14, rtol: float = 1e-15,
            maxiter: int = 200) -> np.ndarray:
    """Roots of the vectorised ``f`` in the brackets [lo_k, hi_k], all at once, by bisection.

    ``f`` must change sign over each bracket (the callers bracket sign changes found on the
    grid). Converges to |hi - lo| <= xtol + rtol·|x| in every bracket, as ``brentq`` with the
    same tolerances would; one call of ``f`` per halving for all brackets together, which is
    what makes a delayed loop's hundred phase crossings cheap.
    """
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    if lo.size == 0:
        return lo
    flo = f(lo)
    for _ in range(maxiter):
        mid = 0.5 * (lo + hi)
        if np.all(np.abs(hi - lo) <= xtol + rtol * np.abs(mid)):
            break
        fm = f(mid)
        same = np.sign(fm) == np.sign(flo)
        lo = np.where(same, mid, lo)
        flo = np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


def _gm_db(mag: float) -> float:
    if mag == 0.0:
        return math.inf
    return -20.0 * math.log10(mag)


def _boundary_crossing(loop: OpenLoop, w: float) -> tuple[float, float] | None:
    """A phase crossover exactly at ω = 0 or ω = π/Δt, where L is real.

    There the Nyquist curve meets its own mirror image, so a finite negative real value of
    L is a genuine crossing of the negative real axis (python-control reports it too, e.g.
    GM = 1/2 at ω = 0 for L = -2/(s + 1)).
    """
    x0 = complex(loop.point(w))
    if loop.net_multiplicity_at(x0) != 0:
        return None  # a pole (L infinite) or a zero (L = 0) there
    val = complex(loop.full(np.array([w]))[0])
    if not (math.isfinite(val.real) and val.real < 0.0) or abs(val.imag) > 1e-9 * abs(val):
        return None
    return (float(w), _gm_db(abs(val)))


_NO_POLE = complex(math.nan, math.nan)


def _closed_loop(loop: OpenLoop | SumLoop) -> tuple[bool, int, complex]:
    """Closed-loop stability of 1/(1 + L), Z (closed-loop poles in the unstable region) and the
    rightmost closed-loop pole (NaN where it is not known: a discrete loop, a stable loop with a
    delay, or RHP roots of a delayed loop that could not all be located)."""
    if not loop.is_rational:
        # not rational: Nyquist criterion Z = N + P on the winding number
        n_cw, marginal = winding_number(loop, loop.grid())
        z = n_cw + open_loop_unstable_poles(loop)
        pole = _NO_POLE
        if z > 0 and not marginal:
            roots = _rhp_roots(loop)
            if _count_with_conjugates(roots) == z:
                pole = complex(roots[int(np.argmax(roots.real))])
        return z == 0 and not marginal, int(z), pole
    poles = loop_poles(ct.feedback(loop.rational_with_delay(), 1))
    if poles.size == 0:
        return True, 0, _NO_POLE
    mag = np.maximum(1.0, np.abs(poles))
    if loop.discrete:
        n_out = int(np.sum(np.abs(poles) > 1.0 + BOUNDARY_RTOL))
        return bool(np.all(np.abs(poles) < 1.0 - BOUNDARY_RTOL)), n_out, _NO_POLE
    n_rhp = int(np.sum(poles.real > BOUNDARY_RTOL * mag))
    right = complex(poles[int(np.argmax(poles.real))])
    return bool(np.all(poles.real < -BOUNDARY_RTOL * mag)), n_rhp, right


def _count_with_conjugates(roots: np.ndarray) -> int:
    """Roots listed in the upper half-plane, counted with their mirror images."""
    return int(sum(2 if r.imag > 1e-9 * max(1.0, abs(r)) else 1 for r in roots))


#: Padé order bounds for the starting points of the delayed loop's root search.
_PADE_MIN, _PADE_MAX = 3, 10


def _rhp_roots(loop: OpenLoop | SumLoop) -> np.ndarray:
    """The roots of 1 + Σ R_k(s)·e^(−sτ_k) with Re s > 0 (upper half-plane only, distinct).

    In the right half-plane |e^(−sτ)| <= 1, so a root needs Σ|R_k(s)| >= 1: it lies where the
    loop is loud, at |s| up to about the last frequency ρ where Σ|R_k(jω)| >= 1. Starting
    points: the closed-loop poles with every delay replaced by its Padé approximant of order
    ~ρ·τ (3…10), and a grid over [0, 1.5ρ] × [0, 1.5ρ]; each is polished by Newton's method on
    the exact expression and kept once |1 + L| <= 1e-10·(1 + Σ|terms|).
    """
    parts = loop.terms()

    def f(x):
        return 1.0 + sum(p.rational_at(x) * np.exp(-x * tau) for p, tau in parts)

    def scale(x):
        return 1.0 + sum(np.abs(p.rational_at(x) * np.exp(-x * tau)) for p, tau in parts)

    w = loop.grid()
    env = sum(np.abs(p.rational(w)) for p, _ in parts)
    loud = w[env >= 1.0]
    rho = float(loud.max()) if loud.size else float(w[0])
    tau_max = max(tau for _, tau in parts)
    seeds: list[complex] = []
    n = int(np.clip(math.ceil(rho * tau_max) + 2, _PADE_MIN, _PADE_MAX))
    try:
        total = None
        for p, tau in parts:
            sys = ct.ss(p.sys)
            if tau > 0.0:
                sys = ct.series(ct.ss(ct.tf(*ct.pade(tau, n))), sys)
            total = sys if total is None else ct.parallel(total, sys)
        seeds.extend(loop_poles(ct.feedback(total, 1)))
    except (ValueError, np.linalg.LinAlgError, ArithmeticError):
        pass  # the grid starting points remain
    re = np.linspace(0.02, 1.5, 8) * rho
    im = np.linspace(0.0, 1.5, 16) * rho
    seeds.extend((re[:, None] + 1j * im[None, :]).ravel())
    z = np.asarray(seeds, complex)
    z = z[np.isfinite(z)]
    z = np.where(z.imag < 0.0, np.conj(z), z)
    reach = 0.5 * (rho + np.abs(z))
    with np.errstate(all="ignore"):
        for _ in range(80):
            h = 1e-7 * (1.0 + np.abs(z))
            df = (f(z + h) - f(z - h)) / (2.0 * h)
            step = f(z) / df
            size = np.abs(step)
            step = np.where(size > reach, step * reach / size, step)  # no jumps across the plane
            z = z - step
            z = np.where(z.imag < 0.0, np.conj(z), z)
            z = np.where(np.isfinite(z), z, 0.0)
        good = (np.abs(f(z)) <= 1e-10 * scale(z)) & (z.real > BOUNDARY_RTOL * np.maximum(
            1.0, np.abs(z)))
    found: list[complex] = []
    for r in z[good]:
        if not any(abs(r - q) <= 1e-6 * max(1.0, abs(r)) for q in found):
            found.append(complex(r.real, abs(r.imag)))
    return np.asarray(found, complex)


# --------------------------------------------------------------------------------------------
# Batched margins (Monte Carlo)
# --------------------------------------------------------------------------------------------
@njit(parallel=False, cache=True, error_model="numpy")
def _lagrange3(x, x0, x1, x2, y0, y1, y2):
    """Value and slope at ``x`` of the parabola through (x0, y0), (x1, y1), (x2, y2)."""
    d0 = (x0 - x1) * (x0 - x2)
    d1 = (x1 - x0) * (x1 - x2)
    d2 = (x2 - x0) * (x2 - x1)
    val = (y0 * (x - x1) * (x - x2) / d0 + y1 * (x - x0) * (x - x2) / d1
           + y2 * (x - x0) * (x - x1) / d2)
    der = (y0 * ((x - x1) + (x - x2)) / d0 + y1 * ((x - x0) + (x - x2)) / d1
           + y2 * ((x - x0) + (x - x1)) / d2)
    return val, der


@njit(parallel=False, cache=True, error_model="numpy")
def _locate(H, u, p, k, t_lin, f_a, f_b, g_a, g_b, psa, want_phase):
    """Crossing in [u_k, u_{k+1}] of f (= 0), and the other quantity g there.

    f, g are ln|L| and ψ = arg(-L) (``want_phase`` False: f = ln|L|, g = ψ; True: swapped).
    Starts from the linear estimate ``t_lin`` and corrects it with the parabola through a
    third sample (k-1 or k+2, whichever is nearer the crossing): Newton on the parabola,
    error O(h³) instead of the O(h²) of linear interpolation. Falls back to linear if the
    third sample is missing or not finite.
    """
    nw = u.shape[0]
    ua = u[k]
    ub = u[k + 1]
    x_lin = ua + t_lin * (ub - ua)
    g_lin = g_a + t_lin * (g_b - g_a)
    c = k - 1 if (t_lin < 0.5 and k >= 1) or k + 2 >= nw else k + 2
    if c < 0 or c >= nw:
        return x_lin, g_lin
    cr = H[p, c].real
    ci = H[p, c].imag
    ar = H[p, k].real
    ai = H[p, k].imag
    m2c = cr * cr + ci * ci
    if not (math.isfinite(cr) and math.isfinite(ci)) or m2c == 0.0:
        return x_lin, g_lin
    lc = 0.5 * math.log(m2c)
    psc = psa + math.atan2(ar * ci - ai * cr, ar * cr + ai * ci)
    f_c = psc if want_phase else lc
    g_c = lc if want_phase else psc
    uc = u[c]
    x = x_lin
    for _ in range(4):
        val, der = _lagrange3(x, ua, ub, uc, f_a, f_b, f_c)
        if der == 0.0 or not math.isfinite(der):
            break
        x = x - val / der
    if not (ua <= x <= ub):  # the parabola misbehaved: keep the linear estimate
        return x_lin, g_lin
    g, _ = _lagrange3(x, ua, ub, uc, g_a, g_b, g_c)
    return x, g


@njit(parallel=False, cache=True, error_model="numpy")
def _batch_margins_kernel(H, u, gm, pm, wgc, wpc, dm, npc, ngc):
    n_rows, nw = H.shape
    two_pi = 2.0 * math.pi
    for p in range(n_rows):
        best_gm = math.inf
        best_pm = math.inf
        best_dm = math.inf
        w_gm = math.nan
        w_pm = math.nan
        c_pc = 0
        c_gc = 0
        ar = H[p, 0].real
        ai = H[p, 0].imag
        for k in range(nw - 1):
            br = H[p, k + 1].real
            bi = H[p, k + 1].imag
            if not (math.isfinite(ar) and math.isfinite(ai) and math.isfinite(br)
                    and math.isfinite(bi)):
                ar = br
                ai = bi
                continue
            m2a = ar * ar + ai * ai
            m2b = br * br + bi * bi
            gain_x = (m2a >= 1.0) != (m2b >= 1.0) and m2a > 0.0 and m2b > 0.0
            # the negative real axis can only be crossed where Im L changes sign
            phase_x = ai * bi <= 0.0 and (ar < 0.0 or br < 0.0) and m2a > 0.0 and m2b > 0.0
            if gain_x or phase_x:
                la = 0.5 * math.log(m2a)
                lb = 0.5 * math.log(m2b)
                # ψ = arg(-L), continuous across the interval: ψ_b = ψ_a + arg(L_b / L_a);
                # ψ = 0 on the negative real axis, PM = ψ wrapped to [-180°, 180°)
                psa = math.atan2(-ai, -ar)
                psb = psa + math.atan2(ar * bi - ai * br, ar * br + ai * bi)
                if gain_x:
                    x, ps = _locate(H, u, p, k, la / (la - lb), la, lb, psa, psb, psa, False)
                    w = math.exp(x)
                    pmk = ((ps + math.pi) % two_pi) - math.pi
                    pmk_deg = math.degrees(pmk)
                    c_gc += 1
                    if abs(pmk_deg) < abs(best_pm):
                        best_pm = pmk_deg
                        w_pm = w
                    d = (pmk % two_pi) / w
                    if d < best_dm:
                        best_dm = d
                if phase_x and (psa < 0.0) != (psb < 0.0):
                    x, lg = _locate(H, u, p, k, psa / (psa - psb), psa, psb, la, lb, psa, True)
                    g = -_DB_PER_NEPER * lg
                    c_pc += 1
                    if abs(g) < abs(best_gm):
                        best_gm = g
                        w_gm = math.exp(x)
            ar = br
            ai = bi
        gm[p] = best_gm
        pm[p] = best_pm
        wgc[p] = w_pm
        wpc[p] = w_gm
        dm[p] = best_dm
        npc[p] = c_pc
        ngc[p] = c_gc


def batch_margins(H, omega) -> Margins:
    """Gain/phase/delay margins of many loops from their responses on a common grid.

    Parameters
    ----------
    H : array_like of complex, shape (n_plants, n_omega) or (n_omega,)
        Loop responses L_i(jω_k) (e.g. from
        :func:`~delaycomp.analysis.frequency.batch_frequency_response`, times e^{-jωτ} for a
        delay).
    omega : array_like of float, shape (n_omega,)
        Strictly increasing positive frequencies, rad/s (a log grid is best).

    Returns
    -------
    Margins
        One entry per row of ``H`` in every field (arrays); ``stable`` is None and the
        crossings are counted (``n_phase_crossings``, ``n_gain_crossings``), not listed.

    Notes
    -----
    A gain crossover is a change of side of |L| = 1 between samples k and k+1, a phase
    crossover a sign change of ψ = arg(-L), tracked continuously across the interval as
    ψ_a + arg(L_b/L_a). No global unwrap is needed, so a delay factor in ``H`` is fine as long
    as the phase moves by less than 180° between samples.

    Each crossing is first placed by linear interpolation in ln ω of ln|L| (gain) or ψ
    (phase), then corrected with the parabola through a third neighbouring sample; the other
    quantity is read off the same parabola (its measured accuracy against :func:`loop_margins`:
    docs/methods/loop_analysis.md). Selection rules (smallest |GM|, smallest |PM|, minimum DM)
    are those of :func:`loop_margins`; ω = 0 / π/Δt boundary crossings are not looked for, and
    closed-loop stability is not computed (it needs the poles or the loop's structure).

    Examples
    --------
    >>> import numpy as np
    >>> from delaycomp.analysis.frequency import batch_frequency_response
    >>> from delaycomp.analysis.margins import batch_margins
    >>> w = np.logspace(-2, 2, 2000)
    >>> H = batch_frequency_response([[2.0], [4.0]], [1.0, 3.0, 3.0, 1.0], w)  # k/(s + 1)³
    >>> m = batch_margins(H, w)
    >>> np.round(m.gm_db, 2).tolist(), np.round(m.pm_deg, 1).tolist()
    ([12.04, 6.02], [67.6, 27.1])
    """
    H = np.asarray(H)
    if H.ndim == 1:
        H = H[None, :]
    if H.ndim != 2:
        raise ValueError(f"H must be 2-D (n_plants, n_omega), got shape {H.shape}")
    H = np.ascontiguousarray(H, dtype=np.complex128)
    w = check_omega(omega)
    if w.size != H.shape[1]:
        raise ValueError(f"omega has {w.size} points but H has {H.shape[1]} columns")
    n = H.shape[0]
    gm = np.empty(n)
    pm = np.empty(n)
    wgc = np.empty(n)
    wpc = np.empty(n)
    dm = np.empty(n)
    npc = np.empty(n, dtype=np.int64)
    ngc = np.empty(n, dtype=np.int64)
    _batch_margins_kernel(H, np.log(w), gm, pm, wgc, wpc, dm, npc, ngc)
    for a in (gm, pm, wgc, wpc, dm, npc, ngc):
        a.setflags(write=False)
    return Margins(gm_db=gm, pm_deg=pm, wgc=wgc, wpc=wpc, dm_s=dm, stable=None,
                   phase_crossings=None, gain_crossings=None, n_phase_crossings=npc,
                   n_gain_crossings=ngc)
