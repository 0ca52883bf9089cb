"""Frequency response, Bode and Nyquist data of a SISO loop L(s)·e^{-sτ} (thesis ch. 5.2).

The thesis judges every design by the Nyquist diagram and the gain/phase margins of the loop
transfer function (Fig. 5.3, 5.4, 5.7, 5.8). This module evaluates that loop on a frequency grid:

* :func:`frequency_response` -- complex L(jω) (or L(e^{jωΔt}) for a discrete loop), times the
  delay factor e^{-jωτ};
* :func:`default_grid` -- a logarithmic grid that covers every pole and zero by two decades;
* :func:`bode_data` -- magnitude (dB) and *unwrapped* phase (deg);
* :func:`nyquist_data` -- the Nyquist curve and the number of encirclements of -1;
* :func:`batch_frequency_response` -- Horner evaluation of many polynomial loops at once
  (numba kernel) for the Monte Carlo studies of Fig. 5.4 / 5.8.

Conventions: frequencies in rad/s, magnitudes in dB (20·log10), phases in degrees, delays in
seconds. A discrete-time loop (``sys.dt > 0``) is evaluated on the unit circle z = e^{jωΔt}, so
its frequency axis ends at the Nyquist frequency π/Δt; its delay must be a whole number of
samples, so that e^{-jωτ} = z^{-k} stays rational.

Encirclement count
------------------
:func:`nyquist_data` counts the encirclements *geometrically*, as the winding number of 1 + L
along the standard Nyquist contour; it does not use the closed-loop poles, so it also works with
a delay. Poles on the stability boundary (integrators s = 0, z = 1, undamped poles ±jω₀, z = -1)
are bypassed by the standard indentation *to the right* (outside the unit circle for a
discrete loop), i.e. they count as stable open-loop poles. The count is clockwise-positive, so
that the Nyquist criterion reads Z = N + P, exactly as python-control's
``nyquist_response(...).count``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from numba import njit

__all__ = [
    "BodeData",
    "NyquistData",
    "batch_frequency_response",
    "bode_data",
    "default_grid",
    "frequency_response",
    "nyquist_data",
]

#: Poles/zeros closer than this (relative to max(1, |p|)) to the stability boundary (the jω axis,
#: the unit circle) or to s = 0 are treated as lying on it.
_BOUNDARY_RTOL = 1e-9
#: After refinement, the phase moves by less than this between neighbouring samples (rad).
_MAX_PHASE_STEP = math.pi / 4
#: Bisection rounds and total points of the adaptive refinement.
_MAX_REFINE_ROUNDS = 48
_MAX_REFINE_POINTS = 2_000_000
#: |L| that makes an indentation arc "large" (its image is a near-circle of this radius).
_BIG_GAIN = 1e3
#: Decades by which grids extend beyond the extreme poles/zeros.
_DECADES = 2.0


# --------------------------------------------------------------------------------------------
# Validated loop
# --------------------------------------------------------------------------------------------
class _Loop:
    """A validated SISO loop ``L·e^{-sτ}`` with vectorised evaluation.

    Internal to :mod:`delaycomp.analysis` (also used by :mod:`.margins`).

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO, proper, continuous (``dt == 0`` or ``None``) or discrete with a numeric ``dt``.
    delay : float
        Loop delay τ in seconds, ``>= 0``; for a discrete loop a whole number of samples.
    """

    def __init__(self, sys, delay: float):
        if not isinstance(sys, ct.LTI) or isinstance(sys, ct.FrequencyResponseData):
            raise TypeError(f"expected a control.TransferFunction or StateSpace, got "
                            f"{type(sys).__name__}")
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise ValueError(f"the loop must be SISO, got {sys.noutputs}x{sys.ninputs}")
        delay = float(delay)
        if not math.isfinite(delay) or delay < 0.0:
            raise ValueError(f"delay must be a finite number of seconds >= 0, got {delay!r}")
        self.sys = sys
        self.delay = delay
        if sys.isdtime(strict=True):
            if sys.dt is True:
                raise ValueError("a discrete-time loop needs a numeric sampling period dt")
            self.dt = float(sys.dt)
            k = delay / self.dt
            if abs(k - round(k)) > 1e-9 * max(1.0, k):
                raise ValueError(f"the delay of a discrete-time loop must be a whole number of "
                                 f"samples: delay={delay} s is {k:.6g} x dt={self.dt} s")
            self.delay_samples = round(k)
        else:
            self.dt = 0.0
            self.delay_samples = 0
        if isinstance(sys, ct.TransferFunction):
            num = np.trim_zeros(np.atleast_1d(np.asarray(sys.num_array[0, 0], float)), "f")
            den = np.trim_zeros(np.atleast_1d(np.asarray(sys.den_array[0, 0], float)), "f")
            if num.size > den.size:
                raise ValueError("the loop transfer function is improper (numerator degree > "
                                 "denominator degree)")
            self._d = float(num[0] / den[0]) if num.size == den.size else 0.0
            gain = float(num[0] / den[0]) if num.size else 0.0
        else:
            self._d = float(np.asarray(sys.D, float).ravel()[0])
            gain = None
        self.poles = np.atleast_1d(np.asarray(sys.poles(), complex))
        self.zeros = np.atleast_1d(np.asarray(sys.zeros(), complex))
        # L is evaluated in factored form k·Π(x - z_i)/Π(x - p_i), from the same roots that
        # give P and the boundary poles. polyval on TF coefficients cancels catastrophically
        # near clustered roots (a discrete loop with several poles near z = 1: den(1) ~ 1e-12
        # from coefficients ~ 30), and python-control's state-space evaluation was as noisy
        # near a pole 5e-7 off the unit circle; both corrupted the winding number. The
        # factored form keeps full relative accuracy there.
        if gain is None:
            gain = self._markov_gain(sys)
        self._gain = gain
        # pair each zero with a pole of similar size so partial products stay in range
        self._fz = self.zeros[np.argsort(np.abs(self.zeros))]
        self._fp = self.poles[np.argsort(np.abs(self.poles))]
        self._factor = self._factored_form_agrees()

    def _markov_gain(self, sys) -> float:
        """High-frequency gain k of a state-space loop: D, or C·A^{r-1}·B for relative degree r.

        r = (number of poles) - (number of zeros), so k matches the computed zeros.
        """
        r = self.poles.size - self.zeros.size
        if r <= 0:
            return float(np.asarray(sys.D, float).ravel()[0])
        a, b, c = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C))
        v = b
        for _ in range(r - 1):
            v = a @ v
        return float((c @ v).ravel()[0])

    def _factored_form_agrees(self) -> bool:
        """Check k·Π(x - z)/Π(x - p) against python-control at two generic points.

        A mismatch (zeros at infinity mis-detected, a non-finite root) makes the loop fall
        back to python-control's own evaluation.
        """
        scale = 1.0 + float(np.max(np.abs(np.concatenate([self.poles, self.zeros]))
                                   if self.poles.size + self.zeros.size else 0.0))
        if self.discrete:
            xs = np.exp(1j * np.array([0.3183, 2.2361]))
        else:
            xs = np.array([0.6180 + 1.4142j, 0.1 + 0.7321j]) * scale
        with np.errstate(all="ignore"):
            mine = self._factored(xs)
            ref = np.asarray(self.sys(xs, squeeze=True, warn_infinite=False), complex)
        ok = np.all(np.isfinite(mine)) and np.all(np.isfinite(ref))
        return bool(ok and np.all(np.abs(mine - ref) <= 1e-6 * np.maximum(np.abs(ref), 1e-300)))

    # -- evaluation --------------------------------------------------------------------------
    @property
    def discrete(self) -> bool:
        return self.dt > 0.0

    @property
    def nyquist_frequency(self) -> float:
        """π/Δt for a discrete loop, ``inf`` for a continuous one (rad/s)."""
        return math.pi / self.dt if self.discrete else math.inf

    def point(self, omega):
        """The complex frequency variable: s = jω, or z = e^{jωΔt}."""
        omega = np.asarray(omega, float)
        return np.exp(1j * omega * self.dt) if self.discrete else 1j * omega

    def rational(self, omega) -> np.ndarray:
        """The delay-free part L(jω) (or L(e^{jωΔt})); inf/nan at a pole, never a warning."""
        x = self.point(omega)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self._factor:
                return self._factored(x)
            # squeeze=True also drops a length-1 frequency axis: restore the input's shape
            return np.asarray(self.sys(x.ravel(), squeeze=True, warn_infinite=False),
                              complex).reshape(x.shape)

    def full(self, omega) -> np.ndarray:
        """L(jω)·e^{-jωτ}. For a discrete loop e^{-jωτ} = z^{-k} with k = τ/Δt exactly."""
        omega = np.asarray(omega, float)
        val = self.rational(omega)
        if self.delay > 0.0:
            val = val * np.exp(-1j * omega * self.delay)
        return val

    def value_at(self, x: complex) -> complex:
        """L at a point of the s- (or z-) plane, without delay (inf/nan at a pole)."""
        xa = np.asarray([x], complex)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self._factor:
                return complex(self._factored(xa)[0])
            return complex(np.asarray(self.sys(xa, squeeze=True, warn_infinite=False)).ravel()[0])

    def _factored(self, x: np.ndarray) -> np.ndarray:
        """k·Π(x - z_i)/Π(x - p_i) (call under ``np.errstate``)."""
        val = np.full(x.shape, self._gain, dtype=complex)
        nz = self._fz.size
        for i, p in enumerate(self._fp):
            val = val * ((x - self._fz[i]) / (x - p)) if i < nz else val / (x - p)
        return val

    # -- structure ---------------------------------------------------------------------------
    def net_multiplicity_at(self, x0: complex) -> int:
        """Number of poles minus number of zeros at the point ``x0`` of the s-/z-plane."""
        # the same test as "on the boundary" (|Re p| <= 1e-9·max(1, |p|)) near s = 0 / z = ±1,
        # so that P, the indentations and the grid all classify a pole alike
        tol = _BOUNDARY_RTOL * max(1.0, abs(x0))
        npol = int(np.sum(np.abs(self.poles - x0) <= tol))
        nzer = int(np.sum(np.abs(self.zeros - x0) <= tol))
        return npol - nzer

    @property
    def origin(self) -> complex:
        """Where ω = 0 lies: s = 0 or z = 1."""
        return 1.0 + 0j if self.discrete else 0j

    def boundary_poles(self) -> list[tuple[float, int]]:
        """Poles on the stability boundary at ω > 0, as (ω rad/s, net multiplicity > 0).

        Continuous: poles s = +jω (the conjugates -jω are the mirror image). Discrete: poles
        z = e^{+jωΔt} with 0 < ωΔt <= π (z = -1 sits at the Nyquist frequency). ω = 0 (s = 0,
        z = 1) is handled by :meth:`net_multiplicity_at`. Coincident zeros are subtracted.
        """
        found: list[list] = []  # [ω, x0, count]
        for p in self.poles:
            if self.discrete:
                on = abs(abs(p) - 1.0) <= _BOUNDARY_RTOL
                upper = p.imag > _BOUNDARY_RTOL or (p.real < 0 and abs(p.imag) <= _BOUNDARY_RTOL)
                w = abs(math.atan2(p.imag, p.real)) / self.dt
                x0 = complex(np.exp(1j * w * self.dt)) if p.imag > _BOUNDARY_RTOL else -1 + 0j
            else:
                on = abs(p.real) <= _BOUNDARY_RTOL * max(1.0, abs(p))
                upper = p.imag > _BOUNDARY_RTOL   # not at s = 0, not the mirror image
                w = p.imag
                x0 = 1j * w
            if not (on and upper):
                continue
            for entry in found:
                if abs(entry[0] - w) <= _BOUNDARY_RTOL * max(1.0, w):
                    entry[2] += 1
                    break
            else:
                found.append([w, x0, 1])
        res = []
        for w, x0, npol in sorted(found, key=lambda e: e[0]):
            nzer = int(np.sum(np.abs(self.zeros - x0) <= _BOUNDARY_RTOL * max(1.0, abs(x0))))
            if npol - nzer > 0:
                res.append((float(w), npol - nzer))
        return res

    def features(self) -> np.ndarray:
        """Corner frequencies |p|, |z| (rad/s) of the non-zero poles and zeros.

        For a discrete loop the continuous equivalent |ln z|/Δt is used; poles/zeros at z = 0
        (pure delays) have no corner and are skipped.
        """
        allpz = np.concatenate([self.poles, self.zeros])
        # skip what sits at ω = 0 (s = 0 / z = 1, same test as net_multiplicity_at)
        allpz = allpz[np.abs(allpz - self.origin) > _BOUNDARY_RTOL]
        if self.discrete:
            allpz = allpz[np.abs(allpz) > 1e-12]
            allpz = np.log(allpz) / self.dt
        mag = np.abs(allpz)
        return np.unique(mag[np.isfinite(mag) & (mag > 0.0)])

    def relative_degree(self) -> int:
        return int(self.poles.size - self.zeros.size)

    def feedthrough(self) -> complex:
        """L(∞) for a continuous loop (0 if strictly proper)."""
        return complex(self._d)

    def rational_with_delay(self):
        """The discrete loop with its delay as z^{-k} (a rational function); else ``sys``."""
        if self.discrete and self.delay_samples > 0:
            zk = ct.tf([1.0], [1.0] + [0.0] * self.delay_samples, self.dt)
            return self.sys * zk
        return self.sys

    def low_frequency_branch(self, eps: float) -> float:
        """Phase (rad) the unwrapped phase must have near ω = eps → 0.

        Near ω = 0 the loop behaves like K·x^{-m} (x = s, or z - 1), so its phase tends to
        arg K - m·π/2 with arg K ∈ {0, -π}; a negative static gain is shown as -180°.
        """
        m = self.net_multiplicity_at(self.origin)
        x = complex(self.point(eps))
        k = self.value_at(x) * (x - self.origin) ** m
        return (0.0 if k.real >= 0.0 else -math.pi) - m * math.pi / 2


def _check_omega(omega, loop: _Loop | None = None, *, positive: bool = True,
                 increasing: bool = True) -> np.ndarray:
    """Validate a 1-D frequency grid (rad/s)."""
    w = np.asarray(omega, dtype=float)
    if w.ndim != 1 or w.size < 2:
        raise ValueError(f"omega must be a 1-D array of at least 2 frequencies, got shape "
                         f"{w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("omega contains non-finite frequencies")
    if positive and w[0] <= 0.0:
        raise ValueError("omega must be > 0 rad/s (the point ω = 0 is handled analytically)")
    if increasing and np.any(np.diff(w) <= 0.0):
        raise ValueError("omega must be strictly increasing")
    if loop is not None and loop.discrete and w[-1] > loop.nyquist_frequency * (1 + 1e-12):
        raise ValueError(f"omega exceeds the Nyquist frequency π/dt = "
                         f"{loop.nyquist_frequency:.6g} rad/s of the discrete-time loop")
    return w


def _wrap(x):
    """Wrap angles to [-π, π)."""
    return (np.asarray(x) + np.pi) % (2.0 * np.pi) - np.pi


def _refine(omega: np.ndarray, fn, needs_split) -> tuple[np.ndarray, np.ndarray]:
    """Bisect grid intervals (geometric mid-points) until ``needs_split`` is false everywhere.

    Parameters
    ----------
    omega : ndarray
        Strictly increasing, positive grid (rad/s).
    fn : callable
        ``fn(omega) -> ndarray`` of complex values.
    needs_split : callable
        ``needs_split(omega, values) -> bool array`` over the ``len(omega) - 1`` intervals.

    Returns
    -------
    omega, values : ndarray
        The refined grid and ``fn`` on it. Intervals narrower than 1e-12 relative are not
        split further (a discontinuity, e.g. a pole on the jω axis, stays a jump).
    """
    w = omega
    v = fn(w)
    for _ in range(_MAX_REFINE_ROUNDS):
        split = needs_split(w, v) & (np.diff(w) > 1e-12 * w[1:])
        if not split.any() or w.size > _MAX_REFINE_POINTS:
            break
        idx = np.flatnonzero(split)
        mid = np.sqrt(w[idx] * w[idx + 1])
        w = np.insert(w, idx + 1, mid)
        v = np.insert(v, idx + 1, fn(mid))
    return w, v


def _phase_steps_too_big(w, v):
    with np.errstate(invalid="ignore"):
        step = np.abs(_wrap(np.diff(np.angle(v))))
    return ~(step <= _MAX_PHASE_STEP)  # nan (a pole sample) also splits, until the floor


def _phase_grid(loop: _Loop, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refined grid, delay-free response and its unwrapped phase (rad), branch fixed at ω → 0.

    The phase is unwrapped on an internally refined grid that starts two decades below the
    slowest corner (where the phase equals its asymptote arg K - m·π/2 to within a few
    degrees) and is bisected wherever the phase moves by more than 45° between samples, so the
    result does not depend on how fine or how low ``omega`` is. The returned grid contains
    every point of ``omega``.
    """
    feats = loop.features()
    eps = min(omega[0], (feats.min() if feats.size else 1.0) * 10.0 ** -_DECADES)
    lead = np.geomspace(eps, omega[0], 64)[:-1] if eps < omega[0] else np.empty(0)
    w, v = _refine(np.concatenate([lead, omega]), loop.rational, _phase_steps_too_big)
    ang = np.angle(v)
    good = np.isfinite(v) & (v != 0)
    ph = np.full(w.shape, np.nan)
    if good.any():
        ph[good] = np.unwrap(ang[good])
        target = loop.low_frequency_branch(float(w[0]))
        first = np.flatnonzero(good)[0]
        ph += 2.0 * np.pi * np.round((target - ph[first]) / (2.0 * np.pi))
    return w, v, ph


def _unwrapped_rational_phase(loop: _Loop, omega: np.ndarray) -> np.ndarray:
    """Unwrapped phase (rad) of the delay-free part on ``omega`` (see :func:`_phase_grid`)."""
    w, _, ph = _phase_grid(loop, omega)
    return ph[np.searchsorted(w, omega)]


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------
def frequency_response(sys, omega, *, delay: float = 0.0) -> np.ndarray:
    """Complex frequency response of a SISO loop, with an optional pure delay.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO loop. Continuous: evaluated at s = jω. Discrete (``dt > 0``): at z = e^{jωΔt}.
    omega : array_like of float
        Frequencies in rad/s (any shape; negative values give the complex conjugate).
    delay : float, optional
        Loop delay τ in seconds (default 0); the response is multiplied by e^{-jωτ}. For a
        discrete loop τ must be a whole number of samples.

    Returns
    -------
    ndarray of complex
        L(jω)·e^{-jωτ}, same shape as ``omega``; ``inf``/``nan`` (no warning) at a pole.
    """
    loop = _Loop(sys, delay)
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)):
        raise ValueError("omega contains non-finite frequencies")
    return loop.full(w)


def default_grid(sys, n: int = 2000) -> np.ndarray:
    """Logarithmic frequency grid covering the loop's poles and zeros by ±2 decades.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        SISO loop (continuous or discrete).
    n : int, optional
        Number of points (default 2000).

    Returns
    -------
    ndarray of float, shape (n,)
        Frequencies in rad/s, strictly increasing.

    Notes
    -----
    The grid spans [min|p|/100, max|p|·100] over the non-zero poles and zeros |p| (rad/s; for
    a discrete loop |ln z|/Δt). A continuous grid is widened further when an asymptote
    crosses |L| = 1 outside that span -- the integrator asymptote K/ω^m at low frequency, the
    roll-off |K|/ω^r at high frequency -- so every gain crossover lies inside it, two decades
    from the ends. A loop without corners (k/s, a pure gain) is centred on 1 rad/s. A
    discrete grid ends exactly at the Nyquist frequency π/Δt.
    """
    n = int(n)
    if n < 2:
        raise ValueError(f"n must be >= 2, got {n}")
    loop = _Loop(sys, 0.0)
    feats = loop.features()
    span = 10.0 ** _DECADES
    if feats.size:
        lo, hi = feats.min() / span, feats.max() * span
    else:
        lo, hi = 1.0 / span, span
    if loop.discrete:
        hi = loop.nyquist_frequency
        lo = min(lo, hi * 1e-3)
        return np.concatenate([np.geomspace(lo, hi, n)[:-1], [hi]])
    # Beyond the corners |L| follows its asymptote A·ω^{-q}; one evaluation there gives the
    # asymptote's unit crossing ω_c = ω_end·|L(jω_end)|^{1/q}.
    m = loop.net_multiplicity_at(0j)
    with np.errstate(divide="ignore", over="ignore"):
        if m != 0:
            mag = abs(loop.value_at(1j * lo))
            if 0.0 < mag < math.inf:
                wc = lo * mag ** (1.0 / m)
                if wc < lo * span:
                    lo = min(lo, wc / span)
        r = loop.relative_degree()
        if r != 0:
            mag = abs(loop.value_at(1j * hi))
            if 0.0 < mag < math.inf:
                wc = hi * mag ** (1.0 / r)
                if wc > hi / span:
                    hi = max(hi, wc * span)
    return np.geomspace(lo, hi, n)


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
    sys : control.TransferFunction or control.StateSpace
        SISO loop.
    omega : array_like of float, optional
        Strictly increasing positive frequencies in rad/s; default :func:`default_grid`.
    delay : float, optional
        Loop delay τ in seconds (default 0).

    Returns
    -------
    BodeData
    """
    loop = _Loop(sys, delay)
    w = default_grid(sys) if omega is None else _check_omega(omega, loop)
    val = loop.rational(w)
    with np.errstate(divide="ignore"):
        mag_db = 20.0 * np.log10(np.abs(val))
    phase = _unwrapped_rational_phase(loop, w) - w * loop.delay  # e^{-jωτ} is exactly -ωτ
    return BodeData(omega=_ro(w), mag_db=_ro(mag_db), phase_deg=_ro(np.degrees(phase)))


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
        1 + L over the indented contour; see the module notes).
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
    sys : control.TransferFunction or control.StateSpace
        SISO loop (continuous or discrete).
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
    loop = _Loop(sys, delay)
    w = default_grid(sys) if omega is None else _check_omega(omega, loop)
    val = loop.full(w)
    n_cw, marginal = _winding(loop, w)
    p = _open_loop_unstable(loop)
    return NyquistData(omega=_ro(w), re=_ro(val.real.copy()), im=_ro(val.imag.copy()),
                       encirclements=n_cw, open_loop_unstable=p,
                       closed_loop_unstable=n_cw + p, marginal=marginal)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def _open_loop_unstable(loop: _Loop) -> int:
    """P: open-loop poles strictly inside the unstable region (boundary poles excluded)."""
    p = loop.poles
    if loop.discrete:
        return int(np.sum(np.abs(p) > 1.0 + _BOUNDARY_RTOL * np.maximum(1.0, np.abs(p))))
    return int(np.sum(p.real > _BOUNDARY_RTOL * np.maximum(1.0, np.abs(p))))


def _branch_near(delta: float, target: float) -> float:
    """The value congruent to ``delta`` mod 2π that is closest to ``target`` (rad)."""
    return target + float(_wrap(delta - target))


def _delay_spacing(w: np.ndarray, v: np.ndarray, tau: float) -> np.ndarray:
    """``w`` with every interval where |L| > 0.5 cut into pieces of at most (π/4)/τ rad/s.

    The delay turns the phase by ω·τ, so that spacing is what :func:`_winding`'s refinement
    asks for there; inserting the points in one pass (evenly spaced) gives the same grid the
    bisection would reach, without its dozen rounds over a grid of 1e5 points.
    """
    a = np.abs(v)
    loud = np.maximum(a[:-1], a[1:]) > 0.5
    with np.errstate(invalid="ignore"):
        pieces = np.where(loud, np.ceil(np.diff(w) * tau / _MAX_PHASE_STEP), 1.0)
    pieces = np.clip(np.nan_to_num(pieces, nan=1.0), 1.0, _MAX_REFINE_POINTS).astype(np.int64)
    if not np.any(pieces > 1) or int(pieces.sum()) > _MAX_REFINE_POINTS:
        return w
    start = np.repeat(w[:-1], pieces)
    step = np.repeat(np.diff(w) / pieces, pieces)
    k = np.arange(start.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    return np.append(start + k * step, w[-1])


def _winding(loop: _Loop, omega: np.ndarray) -> tuple[int, bool]:
    """Clockwise encirclements N of -1 over the full indented contour, and a marginal flag."""
    feats = loop.features()
    fmin = feats.min() if feats.size else 1.0
    fmax = feats.max() if feats.size else 1.0
    wtop = loop.nyquist_frequency if loop.discrete else None
    arg_inf = 0.0   # arg(1 + L) at the far end of the jω axis / on the large arc
    if not loop.discrete:
        d_inf = loop.feedthrough()
        if loop.delay > 0.0:
            if abs(d_inf) >= 1.0:
                raise ValueError("a biproper loop with |L(∞)| >= 1 and a delay is of neutral "
                                 "type; the Nyquist count is not defined")
            # 1 + D·e^{-sτ} stays in the disc |F - 1| < 1 there: its arg tends to 0 overall
        else:
            arg_inf = float(np.angle(1.0 + d_inf))
    span = 10.0 ** _DECADES

    # --- low end: ε so small that the indentation's image is a large arc -----------------
    m0 = max(loop.net_multiplicity_at(loop.origin), 0)
    eps = min(omega[0], fmin / span ** 1.5)
    if loop.discrete:
        eps = min(eps, wtop * 1e-4)
    if m0 > 0:
        for _ in range(60):
            if abs(loop.rational(np.array([eps]))[0]) >= _BIG_GAIN:
                break
            eps *= 1e-2
    # --- high end ---------------------------------------------------------------------------
    if loop.discrete:
        top = wtop
    else:
        top = max(omega[-1], fmax * span ** 1.5)
        r = loop.relative_degree()
        if r > 0:  # push the end until the asymptote |L| ~ A·ω^{-r} is small
            for _ in range(60):
                if abs(loop.rational(np.array([top]))[0]) < 1e-3:
                    break
                top *= 10.0
    # --- segments between boundary poles -------------------------------------------------
    bpoles = [(wp, m) for wp, m in loop.boundary_poles() if wp > eps]
    n_per_dec = 200
    base = np.geomspace(eps, top, max(int(np.log10(top / eps) * n_per_dec), 16))
    base = np.union1d(base, omega[(omega >= eps) & (omega <= top)])
    cuts: list[tuple[float, float, int]] = []   # (left end, right end, multiplicity) per pole
    for wp, m in bpoles:
        eta = 1e-6
        for _ in range(8):
            lo, hi = wp * (1 - eta), wp * (1 + eta)
            mags = np.abs(loop.rational(np.array([lo, min(hi, top)])))
            if np.all(mags >= _BIG_GAIN):
                break
            eta *= 1e-2
        cuts.append((wp * (1 - eta), wp * (1 + eta), m))
    edges = [eps]
    for lo, hi, _ in cuts:
        edges += [lo, hi]
    end_is_pole = bool(cuts) and loop.discrete and cuts[-1][1] >= top
    if end_is_pole:
        edges.pop()                      # the last segment ends at the cut before z = -1
    else:
        edges.append(top)
    segs = [(edges[2 * i], edges[2 * i + 1]) for i in range(len(edges) // 2)]

    tau = loop.delay

    def needs_split(w, v):
        f = 1.0 + v
        with np.errstate(invalid="ignore"):
            big = np.abs(_wrap(np.diff(np.angle(f)))) > _MAX_PHASE_STEP
            dphase = np.diff(np.angle(v))
            turn = np.abs(_wrap(dphase)) > _MAX_PHASE_STEP
            if tau > 0.0:
                # the delay-free part's own turning is always followed: a resonance between
                # two quiet samples turns it by ~180° (and can lift |L| above 1 in between)
                spin = np.diff(w) * tau
                big |= np.abs(_wrap(dphase + spin)) > _MAX_PHASE_STEP
        if tau > 0.0:
            # Where |L| <= 0.5 at both ends (and the rational part does not turn), F = 1 + L
            # stays in the disc |F - 1| <= 1/2 and arg F moves by less than 60°: the F test
            # alone follows it. The delay spins L itself (ω·τ) without bound, so L's turning
            # with the delay only matters where it is loud.
            a = np.abs(v)
            loud = np.maximum(a[:-1], a[1:]) > 0.5
            big |= loud & (turn | (spin > _MAX_PHASE_STEP))
        else:
            big |= turn
        return big

    total = 0.0
    marginal = False
    first_arg = last_arg = None
    seg_first_last: list[tuple[float, float]] = []
    for a, b in segs:
        w = base[(base > a) & (base < b)]
        w = np.concatenate([[a], w, [b]])
        if tau > 0.0:
            w = _delay_spacing(w, loop.full(w), tau)
        w, v = _refine(w, loop.full, needs_split)
        f = 1.0 + v
        if np.nanmin(np.abs(f)) < 1e-9:
            marginal = True
        arg = np.angle(f)
        total += float(np.sum(_wrap(np.diff(arg))))
        seg_first_last.append((float(arg[0]), float(arg[-1])))
        if first_arg is None:
            first_arg = float(arg[0])
        last_arg = float(arg[-1])
    # jumps across the interior indentations (branch closest to -m·π)
    for i, (_, _, m) in enumerate(cuts[: len(segs) - 1]):
        jump = seg_first_last[i + 1][0] - seg_first_last[i][1]
        total += _branch_near(jump, -m * math.pi)
    # ω = 0 indentation: from -jε to +jε (or e^{∓jεΔt}); F(-jε) = conj F(jε)
    wind = _branch_near(2.0 * first_arg, -m0 * math.pi) + 2.0 * total
    if loop.discrete:
        m_pi = cuts[-1][2] if end_is_pole else 0
        wind += _branch_near(-2.0 * last_arg, -m_pi * math.pi)
    else:
        # ω_top → ∞ and its mirror; the large arc adds nothing (F ≈ 1 + L(∞) there)
        wind += 2.0 * float(_wrap(arg_inf - last_arg))
    n_cw = -wind / (2.0 * math.pi)
    return round(n_cw), marginal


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
