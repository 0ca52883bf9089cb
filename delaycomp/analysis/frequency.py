"""Frequency response, Bode and Nyquist data of a SISO loop L(s)·e^{-sτ} (thesis ch. 5.2).

Frequencies in rad/s, magnitudes in dB, phases in degrees, delays in s; a discrete loop is
evaluated on z = e^{jωΔt}. The Nyquist count is the winding number of 1 + L (clockwise-positive:
Z = N + P).

Method: docs/methods/loop_analysis.md
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .open_loop import (
    as_loop,
    check_omega,
    default_grid,
    open_loop_unstable_poles,
    read_only,
    unwrapped_rational_phase,
    winding_number,
)

__all__ = [
    "BATCH_KERNELS",
    "BodeData",
    "NyquistData",
    "batch_frequency_response",
    "bode_data",
    "default_grid",
    "frequency_response",
    "nyquist_data",
]


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------
def frequency_response(sys, omega, *, delay: float = 0.0) -> np.ndarray:
    """Complex frequency response of a SISO loop, with an optional pure delay.

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace or DelaySum
        SISO loop. Continuous: evaluated at s = jω. Discrete (``dt > 0``): at z = e^{jωΔt}.
        A :class:`~delaycomp.analysis.open_loop.DelaySum`: Σ R_k(jω)·e^{-jωτ_k}.
    omega : array_like of float
        Frequencies in rad/s (any shape; negative values give the complex conjugate).
    delay : float, optional
        Loop delay τ in seconds (default 0); the response is multiplied by e^{-jωτ}. For a
        discrete loop τ must be a whole number of samples.

    Returns
    -------
    ndarray of complex
        L(jω)·e^{-jωτ}, same shape as ``omega``; ``inf``/``nan`` (no warning) at a pole.

    Examples
    --------
    >>> import control
    >>> import numpy as np
    >>> from delaycomp.analysis.frequency import frequency_response
    >>> L = control.tf([1.0], [1.0, 1.0])                   # 1/(s + 1)
    >>> H = frequency_response(L, [0.0, 1.0])
    >>> [complex(round(h.real, 6), round(h.imag, 6)) for h in H]
    [(1+0j), (0.5-0.5j)]
    >>> Hd = frequency_response(L, 1.0, delay=0.5)          # e^(−jωτ) turns the phase only
    >>> f"|L| = {abs(Hd):.6f}, arg L = {np.degrees(np.angle(Hd)):.2f} deg"
    '|L| = 0.707107, arg L = -73.65 deg'
    """
    loop = as_loop(sys, delay)
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)):
        raise ValueError("omega contains non-finite frequencies")
    return loop.full(w)



@dataclass(frozen=True, eq=False)
class BodeData:
    """Bode data of a loop on a frequency grid.

    Attributes
    ----------
    omega : ndarray
        Frequencies, rad/s.
    mag_db : ndarray
        20·log10|L(jω)|, dB.
    phase_deg : ndarray
        Unwrapped phase of L(jω)·e^{-jωτ}, degrees. The branch is fixed by the low-frequency
        asymptote (arg K - 90°·m for a loop of type m; a negative static gain starts at
        -180°); the delay contributes exactly -ωτ·180/π.
    """

    omega: np.ndarray
    mag_db: np.ndarray
    phase_deg: np.ndarray


def bode_data(sys, omega=None, *, delay: float = 0.0) -> BodeData:
    """Magnitude (dB) and unwrapped phase (deg) of ``sys``·e^{-sτ}.

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace or DelaySum
        SISO loop (a sum of delayed terms: its own phase is unwrapped).
    omega : array_like of float, optional
        Strictly increasing positive frequencies in rad/s; default :func:`default_grid`.
    delay : float, optional
        Loop delay τ in seconds (default 0).

    Returns
    -------
    BodeData
    """
    loop = as_loop(sys, delay)
    w = loop.grid() if omega is None else check_omega(omega, loop)
    val = loop.rational(w)
    with np.errstate(divide="ignore"):
        mag_db = 20.0 * np.log10(np.abs(val))
    phase = unwrapped_rational_phase(loop, w) - w * loop.delay  # e^{-jωτ} is exactly -ωτ
    return BodeData(omega=read_only(w), mag_db=read_only(mag_db), phase_deg=read_only(np.degrees(phase)))


@dataclass(frozen=True, eq=False)
class NyquistData:
    """Nyquist curve of a loop and its encirclements of -1.

    Attributes
    ----------
    omega : ndarray
        Frequencies of the positive-frequency branch, rad/s.
    re, im : ndarray
        Real and imaginary parts of L(jω)·e^{-jωτ} on ``omega`` (the ω < 0 branch is the
        mirror image im → -im).
    encirclements : int
        N, net *clockwise* encirclements of -1 by the full Nyquist curve (winding number of
        1 + L over the indented contour; see docs/methods/loop_analysis.md).
    open_loop_unstable : int
        P, open-loop poles strictly outside the stability region (Re s > 0 / |z| > 1); poles on
        the boundary count as stable (indentation to the right).
    closed_loop_unstable : int
        Z = N + P, closed-loop poles of 1/(1 + L) in the unstable region.
    marginal : bool
        The curve passes within 1e-9 of -1 (a closed-loop pole on the boundary): the count is
        then not meaningful.
    """

    omega: np.ndarray
    re: np.ndarray
    im: np.ndarray
    encirclements: int
    open_loop_unstable: int
    closed_loop_unstable: int
    marginal: bool

    @property
    def response(self) -> np.ndarray:
        """The complex L(jω)·e^{-jωτ} on ``omega``."""
        return self.re + 1j * self.im

    @property
    def stable(self) -> bool:
        """Closed-loop stability by the Nyquist criterion (Z = 0 and not marginal)."""
        return self.closed_loop_unstable == 0 and not self.marginal


def nyquist_data(sys, omega=None, *, delay: float = 0.0) -> NyquistData:
    """Nyquist curve of ``sys``·e^{-sτ} and the Nyquist-criterion counts.

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace or DelaySum
        SISO loop (continuous or discrete), or a continuous sum of delayed terms.
    omega : array_like of float, optional
        Strictly increasing positive frequencies (rad/s) for the returned curve; default
        :func:`default_grid`. The encirclement count does *not* depend on it (see Notes).
    delay : float, optional
        Loop delay τ in seconds (default 0).

    Returns
    -------
    NyquistData

    Notes
    -----
    The winding number is computed on an internal grid: ``omega`` joined with a 200-point-per-
    decade grid from far below the slowest corner (where |L| > 1e3 for an integrating loop) to
    far above the fastest one (|L| small; the Nyquist frequency for a discrete loop), then
    bisected wherever arg L or arg(1 + L) moves by more than 45° between samples, or, with a
    delay, wherever ωτ moves by more than 45° while |L| > 1/2. Indentations are added
    analytically: around a boundary pole of multiplicity m the curve turns by -m·180° (the
    image of the small right-hand half circle), so the 2π-branch of each jump is the one
    closest to -m·π. By symmetry the ω < 0 half winds like the ω > 0 half.

    With a delay the large arc of the contour maps to 0 only if |L(∞)| < 1 (a strictly proper
    loop, or a biproper one with |D| < 1); a loop with |L(∞)| ≥ 1 and a delay is of neutral
    type and is refused.
    """
    loop = as_loop(sys, delay)
    w = loop.grid() if omega is None else check_omega(omega, loop)
    val = loop.full(w)
    n_cw, marginal = winding_number(loop, w)
    p = open_loop_unstable_poles(loop)
    return NyquistData(omega=read_only(w), re=read_only(val.real.copy()), im=read_only(val.imag.copy()),
                       encirclements=n_cw, open_loop_unstable=p,
                       closed_loop_unstable=n_cw + p, marginal=marginal)


# --------------------------------------------------------------------------------------------
# Batched evaluation (Monte Carlo)
# --------------------------------------------------------------------------------------------
@njit(parallel=False, cache=True, error_model="numpy")
def _horner_even_odd(c, x, re, im_over_w):
    """p(jω) = E(-ω²) + jω·O(-ω²): Horner in x = -ω² over even and odd coefficients.

    Real arithmetic only (half the work of complex Horner at s = jω); the innermost loop runs
    over frequencies so LLVM can vectorise it without fast-math.
    """
    n = c.shape[0] - 1
    nw = x.shape[0]
    for k in range(nw):
        re[k] = 0.0
        im_over_w[k] = 0.0
    for j in range(n + 1):
        cj = c[j]
        if (n - j) % 2 == 0:
            for k in range(nw):
                re[k] = re[k] * x[k] + cj
        else:
            for k in range(nw):
                im_over_w[k] = im_over_w[k] * x[k] + cj


@njit(parallel=False, cache=True, error_model="numpy")
def _batch_jw_kernel(num, den, omega, out):
    nw = omega.shape[0]
    x = np.empty(nw)
    for k in range(nw):
        x[k] = -omega[k] * omega[k]
    nr = np.empty(nw)
    ni = np.empty(nw)
    dr = np.empty(nw)
    di = np.empty(nw)
    n_rows = out.shape[0]
    for p in range(n_rows):
        _horner_even_odd(num[p if num.shape[0] > 1 else 0], x, nr, ni)
        _horner_even_odd(den[p if den.shape[0] > 1 else 0], x, dr, di)
        for k in range(nw):
            a = nr[k]
            b = ni[k] * omega[k]
            c = dr[k]
            d = di[k] * omega[k]
            # (a + jb)/(c + jd), scaled by max(|c|, |d|) against overflow of c² + d²
            s = max(abs(c), abs(d))
            cs = c / s
            ds = d / s
            q = (cs * cs + ds * ds) * s
            out[p, k] = complex((a * cs + b * ds) / q, (b * cs - a * ds) / q)


@njit(parallel=False, cache=True, error_model="numpy")
def _horner_complex(c, zr, zi, re, im):
    """p(z) by complex Horner p <- p·z + c, real and imaginary parts in separate arrays."""
    nw = zr.shape[0]
    for k in range(nw):
        re[k] = 0.0
        im[k] = 0.0
    for j in range(c.shape[0]):
        cj = c[j]
        for k in range(nw):
            t = re[k] * zr[k] - im[k] * zi[k] + cj
            im[k] = re[k] * zi[k] + im[k] * zr[k]
            re[k] = t


@njit(parallel=False, cache=True, error_model="numpy")
def _batch_z_kernel(num, den, theta, out):
    nw = theta.shape[0]
    zr = np.cos(theta)
    zi = np.sin(theta)
    nr = np.empty(nw)
    ni = np.empty(nw)
    dr = np.empty(nw)
    di = np.empty(nw)
    for p in range(out.shape[0]):
        _horner_complex(num[p if num.shape[0] > 1 else 0], zr, zi, nr, ni)
        _horner_complex(den[p if den.shape[0] > 1 else 0], zr, zi, dr, di)
        for k in range(nw):
            a = nr[k]
            b = ni[k]
            c = dr[k]
            d = di[k]
            s = max(abs(c), abs(d))
            cs = c / s
            ds = d / s
            q = (cs * cs + ds * ds) * s
            out[p, k] = complex((a * cs + b * ds) / q, (b * cs - a * ds) / q)


def batch_frequency_response(num, den, omega, *, dt: float | None = None) -> np.ndarray:
    """Frequency responses of many polynomial loops N_i(s)/D_i(s) at once (numba, Horner).

    Parameters
    ----------
    num : array_like, shape (n_plants, deg_num + 1) or (deg_num + 1,)
        Numerator coefficients, highest power first (numpy ``polyval`` order). A single row
        is shared by all plants. Pad with leading zeros to a common degree.
    den : array_like, shape (n_plants, deg_den + 1) or (deg_den + 1,)
        Denominator coefficients, highest power first.
    omega : array_like, shape (n_omega,)
        Frequencies in rad/s.
    dt : float, optional
        Sampling period in seconds for discrete-time loops, evaluated at z = e^{jωΔt}. Default
        ``None``: continuous, s = jω.

    Returns
    -------
    ndarray of complex128, shape (n_plants, n_omega)
        N_i/D_i on the grid; non-finite (no warning, no exception) where D_i = 0.

    Notes
    -----
    Continuous loops are evaluated by real Horner recursions in x = -ω² on the even and odd
    coefficients (p(jω) = E(x) + jω·O(x)); rounding is that of ordinary Horner. The complex
    division is scaled by max(|Re D|, |Im D|) so |D|² cannot overflow.
    """
    num = np.ascontiguousarray(np.atleast_2d(np.asarray(num, dtype=np.float64)))
    den = np.ascontiguousarray(np.atleast_2d(np.asarray(den, dtype=np.float64)))
    w = np.ascontiguousarray(np.asarray(omega, dtype=np.float64))
    if num.ndim != 2 or den.ndim != 2:
        raise ValueError("num and den must be 1-D or 2-D coefficient arrays")
    if w.ndim != 1:
        raise ValueError(f"omega must be 1-D, got shape {w.shape}")
    rows = {num.shape[0], den.shape[0]} - {1}
    if len(rows) > 1:
        raise ValueError(f"num has {num.shape[0]} rows but den has {den.shape[0]}")
    n_rows = rows.pop() if rows else 1
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den)) and np.all(np.isfinite(w))):
        raise ValueError("num, den and omega must be finite")
    out = np.empty((n_rows, w.size), dtype=np.complex128)
    if dt is None:
        _batch_jw_kernel(num, den, w, out)
    else:
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        _batch_z_kernel(num, den, w * dt, out)
    return out


#: The numba kernels behind :func:`batch_frequency_response` (continuous, discrete); their
#: ``signatures`` say whether they are compiled in this process.
BATCH_KERNELS = (_batch_jw_kernel, _batch_z_kernel)
