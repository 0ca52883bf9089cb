"""The loop engine: one validated SISO loop L(s)·e^(−sτ) (or L(z)·z^(−k)), shared by the analyses.

Its exact response, boundary poles, adaptively refined phase grid, default frequency grid and
the winding-number count of the Nyquist criterion; used by :mod:`.frequency` and :mod:`.margins`.

Method: docs/methods/loop_analysis.md
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
from scipy.signal import BadCoefficients

__all__ = [
    "BOUNDARY_RTOL",
    "DelaySum",
    "OpenLoop",
    "SumLoop",
    "as_loop",
    "check_omega",
    "default_grid",
    "loop_poles",
    "open_loop_unstable_poles",
    "phase_grid",
    "read_only",
    "unwrapped_rational_phase",
    "winding_number",
    "wrap_phase",
]


def loop_poles(sys: ct.LTI) -> np.ndarray:
    """The poles of a python-control system, as a complex array.

    The same numbers as ``sys.poles()``, without the warning python-control's transfer-function
    path lets through: it reaches scipy's ``tf2zpk``, whose ``normalize`` warns
    ``BadCoefficients`` when the *numerator*'s leading coefficients are below 1e-14 of the
    largest (a Q-filter time constant of 1e8 s gives one); the poles are the roots of the
    denominator and do not depend on the numerator.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BadCoefficients)
        return np.atleast_1d(np.asarray(sys.poles(), complex))


#: Poles/zeros closer than this (relative to max(1, |p|)) to the stability boundary (the jω axis,
#: the unit circle) or to s = 0 are treated as lying on it.
BOUNDARY_RTOL = 1e-9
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
class OpenLoop:
    """A validated SISO loop ``L·e^{-sτ}`` with vectorised evaluation.

    The loop engine :mod:`.frequency` and :mod:`.margins` share.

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
        self.poles = loop_poles(sys)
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
        tol = BOUNDARY_RTOL * max(1.0, abs(x0))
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
                on = abs(abs(p) - 1.0) <= BOUNDARY_RTOL
                upper = p.imag > BOUNDARY_RTOL or (p.real < 0 and abs(p.imag) <= BOUNDARY_RTOL)
                w = abs(math.atan2(p.imag, p.real)) / self.dt
                x0 = complex(np.exp(1j * w * self.dt)) if p.imag > BOUNDARY_RTOL else -1 + 0j
            else:
                on = abs(p.real) <= BOUNDARY_RTOL * max(1.0, abs(p))
                upper = p.imag > BOUNDARY_RTOL   # not at s = 0, not the mirror image
                w = p.imag
                x0 = 1j * w
            if not (on and upper):
                continue
            for entry in found:
                if abs(entry[0] - w) <= BOUNDARY_RTOL * max(1.0, w):
                    entry[2] += 1
                    break
            else:
                found.append([w, x0, 1])
        res = []
        for w, x0, npol in sorted(found, key=lambda e: e[0]):
            nzer = int(np.sum(np.abs(self.zeros - x0) <= BOUNDARY_RTOL * max(1.0, abs(x0))))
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
        allpz = allpz[np.abs(allpz - self.origin) > BOUNDARY_RTOL]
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

    # -- what the winding count and the margins ask of a loop (SumLoop answers them too) -------
    @property
    def spin_delay(self) -> float:
        """The delay whose phase −ωτ turns the curve without bound (s); 0 for none."""
        return self.delay

    @property
    def is_rational(self) -> bool:
        """The closed-loop poles are polynomial roots (no delay, or a discrete one)."""
        return self.discrete or self.delay == 0.0

    def grid(self) -> np.ndarray:
        """The default search grid of this loop (:func:`default_grid`)."""
        return default_grid(self.sys)

    def magnitude(self, omega) -> np.ndarray:
        """|L(jω)| (the delay does not change it)."""
        return np.abs(self.rational(omega))

    def envelope(self, omega) -> np.ndarray:
        """An upper bound of |L(jω)|: |L| itself for one rational part and one delay."""
        return np.abs(self.rational(omega))

    def loudness(self, omega, values) -> np.ndarray:
        """|L| on ``omega`` given ``values`` = L(jω) there (a winding count's "loud" test)."""
        return np.abs(values)

    def rational_turning(self, omega, values) -> np.ndarray:
        """Per interval of ``omega``: does the delay-free part turn by more than 45°?"""
        with np.errstate(invalid="ignore"):
            return np.abs(wrap_phase(np.diff(np.angle(values)) + np.diff(omega) * self.delay)) \
                > _MAX_PHASE_STEP

    def arg_at_infinity(self) -> float:
        """arg(1 + L) at the far end of the jω axis (rad); a neutral-type loop is refused."""
        if self.discrete:
            return 0.0
        d_inf = self.feedthrough()
        if self.delay > 0.0:
            if abs(d_inf) >= 1.0:
                raise ValueError("a biproper loop with |L(∞)| >= 1 and a delay is of neutral "
                                 "type; the Nyquist count is not defined")
            # 1 + D·e^{-sτ} stays in the disc |F - 1| < 1 there: its arg tends to 0 overall
            return 0.0
        return float(np.angle(1.0 + d_inf))

    def terms(self) -> list[tuple[OpenLoop, float]]:
        """The loop as delayed rational terms ``(rational part, delay s)``: one here."""
        return [(self, self.delay)]

    def rational_at(self, x) -> np.ndarray:
        """The delay-free part at points ``x`` of the s-plane (vectorised :meth:`value_at`)."""
        xa = np.asarray(x, complex)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self._factor:
                return self._factored(xa)
            return np.asarray(self.sys(xa.ravel(), squeeze=True, warn_infinite=False),
                              complex).reshape(xa.shape)

    def low_frequency_branch(self, eps: float) -> float:
        """Phase (rad) the unwrapped phase must have near ω = eps → 0.

        Near ω = 0 the loop behaves like K·x^{-m} (x = s, or z - 1), so its phase tends to
        arg K - m·π/2 with arg K ∈ {0, -π}; a negative static gain is shown as -180°.
        """
        m = self.net_multiplicity_at(self.origin)
        x = complex(self.point(eps))
        k = self.value_at(x) * (x - self.origin) ** m
        return (0.0 if k.real >= 0.0 else -math.pi) - m * math.pi / 2


def check_omega(omega, loop: OpenLoop | None = None, *, positive: bool = True,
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


def wrap_phase(x):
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
        step = np.abs(wrap_phase(np.diff(np.angle(v))))
    return ~(step <= _MAX_PHASE_STEP)  # nan (a pole sample) also splits, until the floor


def phase_grid(loop: OpenLoop, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def unwrapped_rational_phase(loop: OpenLoop, omega: np.ndarray) -> np.ndarray:
    """Unwrapped phase (rad) of the delay-free part on ``omega`` (see :func:`phase_grid`)."""
    w, _, ph = phase_grid(loop, omega)
    return ph[np.searchsorted(w, omega)]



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
    loop = OpenLoop(sys, 0.0)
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



def read_only(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def open_loop_unstable_poles(loop: OpenLoop | SumLoop) -> int:
    """P: open-loop poles strictly inside the unstable region (boundary poles excluded)."""
    if isinstance(loop, SumLoop):
        return loop.unstable_pole_count()
    p = loop.poles
    if loop.discrete:
        return int(np.sum(np.abs(p) > 1.0 + BOUNDARY_RTOL * np.maximum(1.0, np.abs(p))))
    return int(np.sum(p.real > BOUNDARY_RTOL * np.maximum(1.0, np.abs(p))))


def _branch_near(delta: float, target: float) -> float:
    """The value congruent to ``delta`` mod 2π that is closest to ``target`` (rad)."""
    return target + float(wrap_phase(delta - target))


def _delay_spacing(w: np.ndarray, a: np.ndarray, tau: float) -> np.ndarray:
    """``w`` with every interval where |L| > 0.5 (``a`` = |L| on ``w``) cut into pieces of at
    most (π/4)/τ rad/s.

    The delay turns the phase by ω·τ, so that spacing is what :func:`winding_number`'s refinement
    asks for there; inserting the points in one pass (evenly spaced) gives the same grid the
    bisection would reach, without its dozen rounds over a grid of 1e5 points.
    """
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


def winding_number(loop: OpenLoop, omega: np.ndarray) -> tuple[int, bool]:
    """Clockwise encirclements N of -1 over the full indented contour, and a marginal flag."""
    feats = loop.features()
    fmin = feats.min() if feats.size else 1.0
    fmax = feats.max() if feats.size else 1.0
    wtop = loop.nyquist_frequency if loop.discrete else None
    arg_inf = loop.arg_at_infinity()   # arg(1 + L) at the far end of the jω axis / large arc
    span = 10.0 ** _DECADES

    # --- low end: ε so small that the indentation's image is a large arc -----------------
    m0 = max(loop.net_multiplicity_at(loop.origin), 0)
    eps = min(omega[0], fmin / span ** 1.5)
    if loop.discrete:
        eps = min(eps, wtop * 1e-4)
    if m0 > 0:
        for _ in range(60):
            if loop.magnitude(np.array([eps]))[0] >= _BIG_GAIN:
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
                if loop.envelope(np.array([top]))[0] < 1e-3:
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
            mags = loop.magnitude(np.array([lo, min(hi, top)]))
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

    tau = loop.spin_delay

    def needs_split(w, v):
        f = 1.0 + v
        with np.errstate(invalid="ignore"):
            big = np.abs(wrap_phase(np.diff(np.angle(f)))) > _MAX_PHASE_STEP
            dphase = np.diff(np.angle(v))
            turn = np.abs(wrap_phase(dphase)) > _MAX_PHASE_STEP
            if tau > 0.0:
                # the delay-free part's own turning is always followed: a resonance between
                # two quiet samples turns it by ~180° (and can lift |L| above 1 in between)
                spin = np.diff(w) * tau
                big |= loop.rational_turning(w, v)
        if tau > 0.0:
            # Where |L| <= 0.5 at both ends (and the rational part does not turn), F = 1 + L
            # stays in the disc |F - 1| <= 1/2 and arg F moves by less than 60°: the F test
            # alone follows it. The delay spins L itself (ω·τ) without bound, so L's turning
            # with the delay only matters where it is loud. (With several delayed terms,
            # "loud" is Σ|R_k| > 0.5 and "turning" any term's own; τ the largest delay.)
            a = loop.loudness(w, v)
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
            w = _delay_spacing(w, loop.loudness(w, loop.full(w)), tau)
        w, v = _refine(w, loop.full, needs_split)
        f = 1.0 + v
        if np.nanmin(np.abs(f)) < 1e-9:
            marginal = True
        arg = np.angle(f)
        total += float(np.sum(wrap_phase(np.diff(arg))))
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
        wind += 2.0 * float(wrap_phase(arg_inf - last_arg))
    n_cw = -wind / (2.0 * math.pi)
    return round(n_cw), marginal




# --------------------------------------------------------------------------------------------
# A loop with several delays
# --------------------------------------------------------------------------------------------
class DelaySum:
    """A continuous loop with several delays, L(s) = Σ_k R_k(s)·e^(−s·τ_k).

    What one delay cannot describe: a Smith predictor whose model or model delay is wrong,
    broken at the controller output, is K·[P·e^(−sτ) + P_m·(1 − e^(−sτ_m))] — three terms, two
    delays. :func:`~delaycomp.analysis.frequency.frequency_response`,
    :func:`~delaycomp.analysis.frequency.nyquist_data`,
    :func:`~delaycomp.analysis.frequency.bode_data` and
    :func:`~delaycomp.analysis.margins.loop_margins` take one wherever they take a
    ``control`` system (with ``delay`` an extra delay of the whole sum).

    Parameters
    ----------
    terms : iterable of (control.LTI, float)
        ``(R_k, τ_k)``: a continuous SISO proper rational part and its delay in seconds (>= 0).
        Two terms that cancel exactly (same delay, R_a = −R_b to 1e-9 in their coefficients)
        are dropped.

    Examples
    --------
    >>> import control
    >>> from delaycomp.analysis import DelaySum, frequency_response
    >>> P = control.tf([1.0], [1.0, 1.0])
    >>> L = DelaySum([(P, 1.0), (P, 0.0), (-P, 0.5)])   # P·(e^(−s) + 1 − e^(−s/2))
    >>> complex(frequency_response(L, 0.0)[()])         # at ω = 0: P(0)·(1 + 1 − 1)
    (1+0j)
    """

    def __init__(self, terms):
        kept: list[tuple[ct.TransferFunction, float]] = []
        for k, item in enumerate(terms):
            if not (isinstance(item, tuple | list) and len(item) == 2):
                raise TypeError(f"term {k}: expected (system, delay), got {item!r}")
            sys, tau = item
            loop = OpenLoop(sys, tau)  # validates: SISO, proper, delay >= 0
            if loop.discrete:
                raise ValueError(f"term {k}: a sum of delayed terms must be continuous")
            tf = ct.tf(sys)
            for j, (other, t_other) in enumerate(kept):
                if t_other == loop.delay and _cancel(tf, other):
                    del kept[j]
                    break
            else:
                kept.append((tf, loop.delay))
        if not kept:
            raise ValueError("the delayed terms cancel: L = 0 has no loop to analyse")
        self.terms: tuple[tuple[ct.TransferFunction, float], ...] = tuple(kept)

    def __repr__(self) -> str:
        return "DelaySum(" + " + ".join(f"R{k}·e^(−{tau:g}s)" for k, (_, tau) in
                                        enumerate(self.terms)) + ")"

    def single(self) -> tuple[ct.TransferFunction, float] | None:
        """``(R, τ)`` when one term is left (then it is an ordinary loop); else None."""
        return self.terms[0] if len(self.terms) == 1 else None

    def delayed(self, delay: float) -> DelaySum:
        """The same sum with every delay lengthened by ``delay`` s."""
        out = DelaySum.__new__(DelaySum)
        out.terms = tuple((tf, tau + float(delay)) for tf, tau in self.terms)
        return out


def _cancel(a: ct.TransferFunction, b: ct.TransferFunction) -> bool:
    """a = −b, up to 1e-9 in the monic-normalised coefficients."""
    na, da = np.ravel(a.num_array[0, 0]), np.ravel(a.den_array[0, 0])
    nb, db = -np.ravel(b.num_array[0, 0]), np.ravel(b.den_array[0, 0])
    if na.size != nb.size or da.size != db.size:
        return False
    return bool(np.allclose(na / da[0], nb / db[0], rtol=1e-9, atol=1e-12)
                and np.allclose(da / da[0], db / db[0], rtol=1e-9, atol=1e-12))


def as_loop(sys, delay: float = 0.0):
    """The loop engine's object for ``sys``·e^(−s·delay): an :class:`OpenLoop`, or a
    :class:`SumLoop` for a :class:`DelaySum` of more than one term."""
    if isinstance(sys, DelaySum):
        one = sys.single()
        if one is not None:
            return OpenLoop(one[0], one[1] + float(delay))
        return SumLoop(sys.delayed(delay) if delay else sys)
    return OpenLoop(sys, delay)


#: Poles of different terms closer than this (relative to max(1, |p|)) are one pole of the sum.
_CLUSTER_RTOL = 1e-6


class SumLoop:
    """The loop engine's view of a :class:`DelaySum`: what :func:`winding_number`, the margins
    and the frequency analyses ask of a loop, answered for Σ R_k(s)·e^(−sτ_k).

    The phase of a sum is no rational phase minus ω·τ, so :meth:`rational` is the whole
    response (with its delays) and :attr:`delay` is 0: the margins track the phase of the sum
    itself on a grid refined to 45° steps. Where the terms' poles meet (the plant's and the
    model's) the order of the sum's pole is *measured* (|L| ∝ r^(−m) on small circles): the
    model's integrator cancels in P_m·(1 − e^(−sτ_m)), which no term shows alone.
    """

    discrete = False
    dt = 0.0
    delay = 0.0
    delay_samples = 0
    nyquist_frequency = math.inf
    origin = 0j
    is_rational = False

    def __init__(self, L: DelaySum):
        self.sum = L
        self.parts = [OpenLoop(tf, tau) for tf, tau in L.terms]
        self.spin_delay = max(p.delay for p in self.parts)
        self.sys = None
        roots = [p.poles for p in self.parts] + [p.zeros for p in self.parts]
        self._roots = np.concatenate(roots) if roots else np.zeros(0, complex)
        self._orders: dict[complex, int] = {}

    # -- evaluation --------------------------------------------------------------------------
    def point(self, omega):
        return 1j * np.asarray(omega, float)

    def rational(self, omega) -> np.ndarray:
        """The whole response Σ R_k(jω)·e^(−jωτ_k) (there is no common delay to take out)."""
        omega = np.asarray(omega, float)
        return sum(p.full(omega) for p in self.parts)

    full = rational

    def rational_at(self, x) -> np.ndarray:
        xa = np.asarray(x, complex)
        with np.errstate(over="ignore", invalid="ignore"):
            return sum(p.rational_at(xa) * np.exp(-xa * p.delay) for p in self.parts)

    def value_at(self, x: complex) -> complex:
        return complex(self.rational_at(np.array([x]))[0])

    def rational_with_delay(self):
        raise ValueError("a sum of delayed terms has no rational form")

    def terms(self) -> list[tuple[OpenLoop, float]]:
        return [(p, p.delay) for p in self.parts]

    # -- what the winding count asks ---------------------------------------------------------
    def grid(self) -> np.ndarray:
        """A logarithmic grid spanning every term's :func:`default_grid`."""
        grids = [default_grid(p.sys) for p in self.parts]
        lo = min(g[0] for g in grids)
        hi = max(g[-1] for g in grids)
        n = max(g.size for g in grids)
        return np.geomspace(lo, hi, n)

    def magnitude(self, omega) -> np.ndarray:
        return np.abs(self.rational(omega))

    def envelope(self, omega) -> np.ndarray:
        """Σ|R_k(jω)| >= |L(jω)|."""
        return sum(np.abs(p.rational(omega)) for p in self.parts)

    def loudness(self, omega, values) -> np.ndarray:
        return self.envelope(omega)

    def rational_turning(self, omega, values) -> np.ndarray:
        out = np.zeros(np.size(omega) - 1, bool)
        with np.errstate(invalid="ignore"):
            for p in self.parts:
                v = p.rational(omega)
                out |= ~(np.abs(wrap_phase(np.diff(np.angle(v)))) <= _MAX_PHASE_STEP)
        return out

    def arg_at_infinity(self) -> float:
        d0 = sum(p.feedthrough() for p in self.parts if p.delay == 0.0)
        dd = sum(abs(p.feedthrough()) for p in self.parts if p.delay > 0.0)
        if dd >= abs(1.0 + d0):
            raise ValueError("a loop whose delayed terms' |L(∞)| reach |1 + L_0(∞)| is of "
                             "neutral type; the Nyquist count is not defined")
        return float(np.angle(1.0 + d0))

    def feedthrough(self) -> complex:
        return complex(sum(p.feedthrough() for p in self.parts if p.delay == 0.0))

    def features(self) -> np.ndarray:
        return np.unique(np.concatenate([p.features() for p in self.parts]))

    def relative_degree(self) -> int:
        return min(p.relative_degree() for p in self.parts)

    # -- structure: measured where the terms' poles meet -------------------------------------
    def net_multiplicity_at(self, x0: complex) -> int:
        """Poles minus zeros of the sum at ``x0``, measured from |L| on two small circles."""
        x0 = complex(x0)
        key = complex(round(x0.real, 12), round(x0.imag, 12))
        if key not in self._orders:
            self._orders[key] = self._measure_order(x0)
        return self._orders[key]

    def _measure_order(self, x0: complex) -> int:
        scale = max(1.0, abs(x0))
        dist = np.abs(self._roots - x0)
        far = dist[dist > _CLUSTER_RTOL * scale]
        d = float(far.min()) if far.size else scale
        direction = np.exp(0.3j)
        orders = []
        for r in (1e-3 * d, 1e-4 * d, 1e-5 * d):
            pts = x0 + direction * np.array([r, r / 10.0])
            mag = np.abs(self.rational_at(pts))
            if not (np.all(np.isfinite(mag)) and np.all(mag > 0)):
                continue
            orders.append(math.log10(mag[1] / mag[0]))
        close = [m for m in orders if abs(m - round(m)) <= 0.05]
        if len(close) < 2 or round(close[0]) != round(close[1]):
            raise ValueError(f"the order of the loop at s = {x0:.6g} could not be measured "
                             f"(slopes {', '.join(f'{m:.3f}' for m in orders)})")
        return round(close[-1])

    def _pole_clusters(self, which) -> list[complex]:
        """Representatives of the terms' poles selected by ``which(p)``, nearby ones merged."""
        reps: list[complex] = []
        for part in self.parts:
            for p in part.poles:
                if not which(p):
                    continue
                if not any(abs(p - q) <= _CLUSTER_RTOL * max(1.0, abs(p)) for q in reps):
                    reps.append(complex(p))
        return reps

    def boundary_poles(self) -> list[tuple[float, int]]:
        """Poles of the sum at s = +jω, ω > 0, as (ω rad/s, multiplicity > 0)."""
        found = []
        for x0 in self._pole_clusters(
                lambda p: abs(p.real) <= BOUNDARY_RTOL * max(1.0, abs(p))
                and p.imag > BOUNDARY_RTOL):
            m = self.net_multiplicity_at(1j * x0.imag)
            if m > 0:
                found.append((float(x0.imag), m))
        return sorted(found)

    def unstable_pole_count(self) -> int:
        """P: poles of the sum with Re s > 0 (the measured order of each cluster of the terms'
        unstable poles)."""
        reps = self._pole_clusters(lambda p: p.real > BOUNDARY_RTOL * max(1.0, abs(p)))
        return sum(max(self.net_multiplicity_at(x0), 0) for x0 in reps)

    def low_frequency_branch(self, eps: float) -> float:
        """As :meth:`OpenLoop.low_frequency_branch`: L ≈ K·s^(−m) near s = 0, K real."""
        m = self.net_multiplicity_at(0j)
        x = complex(self.point(eps))
        k = self.value_at(x) * x ** m
        return (0.0 if k.real >= 0.0 else -math.pi) - m * math.pi / 2
