"""Per-trace time-domain metrics of a closed-loop run: error integrals and step-response data.

Each takes ``t`` (s), ``y`` and ``r`` of one trace and returns a float (e = r − y); a diverged
trace is measured on its finite prefix.

Method: docs/methods/metrics.md
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "FinitePrefix",
    "GrowthFit",
    "finite_prefix",
    "growth_rate",
    "iae",
    "ise",
    "itae",
    "overshoot",
    "peak_metrics",
    "rms",
    "settling_time",
    "steady_state_error",
    "step_metrics",
    "undershoot",
]


class FinitePrefix(NamedTuple):
    """The leading finite part of a trace.

    Attributes
    ----------
    t, y, r : ndarray
        Samples ``[:n_valid]`` (r broadcast to the shape of y).
    n_valid : int
        Number of leading samples where t, y and r are all finite.
    truncated : bool
        ``True`` if the trace had non-finite samples after the prefix (it diverged/stopped).
    """

    t: np.ndarray
    y: np.ndarray
    r: np.ndarray
    n_valid: int
    truncated: bool


def finite_prefix(t, y, r) -> FinitePrefix:
    """Validate a trace and cut it at the first non-finite sample.

    Parameters
    ----------
    t : array_like, shape (n,)
        Time in seconds, non-decreasing over the finite prefix.
    y : array_like, shape (n,)
        Output.
    r : array_like, shape (n,) or scalar
        Reference (a scalar is a constant reference).

    Returns
    -------
    FinitePrefix

    Raises
    ------
    ValueError
        If the shapes disagree or the time goes backwards inside the finite prefix.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise ValueError(f"t and y must be 1-D of equal length, got shapes {t.shape} and "
                         f"{y.shape}")
    r = np.broadcast_to(np.asarray(r, dtype=float), t.shape)
    bad = ~(np.isfinite(t) & np.isfinite(y) & np.isfinite(r))
    n = int(np.argmax(bad)) if bad.any() else t.size
    if np.any(np.diff(t[:n]) < 0.0):
        raise ValueError("t must be non-decreasing")
    return FinitePrefix(t[:n], y[:n], r[:n], n, n < t.size)


def _trapezoid(f: np.ndarray, t: np.ndarray) -> float:
    # written out: np.trapz is deprecated in numpy 2 and np.trapezoid absent before it
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def _integral(t: np.ndarray, f: np.ndarray) -> float:
    if t.size < 2:
        return float("nan")
    return _trapezoid(f, t)


def iae(t, y, r) -> float:
    """Integral of the absolute error, ∫|r - y| dt (trapezoidal rule), units·s."""
    p = finite_prefix(t, y, r)
    return _integral(p.t, np.abs(p.r - p.y))


def ise(t, y, r) -> float:
    """Integral of the squared error, ∫(r - y)² dt (trapezoidal rule), units²·s."""
    p = finite_prefix(t, y, r)
    return _integral(p.t, (p.r - p.y) ** 2)


def itae(t, y, r) -> float:
    """Integral of time-weighted absolute error, ∫ t·|r - y| dt, units·s².

    ``t`` is used as given: pass the time since the step (t - t_step) to weight from the step.
    """
    p = finite_prefix(t, y, r)
    return _integral(p.t, p.t * np.abs(p.r - p.y))


def _step_amplitude(p: FinitePrefix) -> float:
    if p.n_valid == 0:
        return float("nan")
    return float(p.r[-1] - p.y[0])


def overshoot(t, y, r) -> float:
    """Peak overshoot in percent of the step amplitude |r_f - y_0|.

    Returns
    -------
    float
        100·max(0, max over the trace of sign(A)·(y - r_f))/|A|, with A = r_f - y_0;
        0 for a response that never passes r_f; ``nan`` if A = 0 or there is no finite sample.
    """
    p = finite_prefix(t, y, r)
    a = _step_amplitude(p)
    if not np.isfinite(a) or a == 0.0:
        return float("nan")
    excess = float(np.max(np.sign(a) * (p.y - p.r[-1])))
    return 100.0 * max(0.0, excess) / abs(a)


def undershoot(t, y, r) -> float:
    """Initial undershoot in percent of |r_f - y_0| (the wrong-way start of an NMP loop).

    Returns
    -------
    float
        100·max(0, max over the trace of -sign(A)·(y - y_0))/|A|; ``nan`` if A = 0.
    """
    p = finite_prefix(t, y, r)
    a = _step_amplitude(p)
    if not np.isfinite(a) or a == 0.0:
        return float("nan")
    wrong_way = float(np.max(-np.sign(a) * (p.y - p.y[0])))
    return 100.0 * max(0.0, wrong_way) / abs(a)


def settling_time(t, y, r, *, band: float = 0.02) -> float:
    """Time after which y stays within ``band``·|A| of the final reference r_f.

    Parameters
    ----------
    t, y, r : array_like
        The trace (see :func:`finite_prefix`).
    band : float, optional
        Half-width of the band as a fraction of the step amplitude |A| = |r_f - y_0|
        (default 0.02, the 2 % band).

    Returns
    -------
    float
        Seconds from t[0] to the last entry into the band, linearly interpolated between the
        last sample outside and the first sample inside (so it does not snap to the sampling
        grid); 0 if y never leaves the band. ``inf`` if the last sample is outside the band,
        or the trace diverged (truncated): it never settles. ``nan`` if A = 0.
    """
    band = float(band)
    if not band > 0.0:
        raise ValueError(f"band must be > 0, got {band}")
    p = finite_prefix(t, y, r)
    a = _step_amplitude(p)
    if not np.isfinite(a) or a == 0.0:
        return float("nan")
    if p.truncated:
        return float("inf")
    dev = np.abs(p.y - p.r[-1]) - band * abs(a)   # <= 0 inside the band
    outside = np.flatnonzero(dev > 0.0)
    if outside.size == 0:
        return 0.0
    k = int(outside[-1])
    if k == p.n_valid - 1:
        return float("inf")
    # |y - r_f| enters the band between samples k (outside) and k+1 (inside)
    d0, d1 = dev[k], dev[k + 1]
    frac = d0 / (d0 - d1) if d0 != d1 else 1.0
    return float(p.t[k] + frac * (p.t[k + 1] - p.t[k]) - p.t[0])


def steady_state_error(t, y, r, *, tail: float = 0.1) -> float:
    """Time-average of r - y over the last ``tail`` fraction of the (finite) run.

    Parameters
    ----------
    t, y, r : array_like
        The trace (see :func:`finite_prefix`).
    tail : float, optional
        Fraction of the duration t[-1] - t[0] to average over (default 0.1, the last 10 %).

    Returns
    -------
    float
        (1/T)∫(r - y) dt over the window (trapezoidal); the plain mean if the window holds a
        single sample; ``nan`` without finite samples.
    """
    tail = float(tail)
    if not 0.0 < tail <= 1.0:
        raise ValueError(f"tail must be in (0, 1], got {tail}")
    p = finite_prefix(t, y, r)
    if p.n_valid == 0:
        return float("nan")
    t0 = p.t[-1] - tail * (p.t[-1] - p.t[0])
    sel = p.t >= t0
    e = p.r[sel] - p.y[sel]
    ts = p.t[sel]
    if ts.size < 2 or ts[-1] == ts[0]:
        return float(np.mean(e))
    return float(_trapezoid(e, ts) / (ts[-1] - ts[0]))


def rms(y, y_ref=None) -> float:
    """Root-mean-square of y - y_ref over the samples (``y_ref`` default 0).

    Uses the finite prefix like the other metrics; ``nan`` without finite samples.
    """
    y = np.asarray(y, dtype=float)
    if y.ndim != 1:
        raise ValueError(f"y must be 1-D, got shape {y.shape}")
    ref = np.zeros_like(y) if y_ref is None else np.broadcast_to(
        np.asarray(y_ref, dtype=float), y.shape)
    bad = ~(np.isfinite(y) & np.isfinite(ref))
    n = int(np.argmax(bad)) if bad.any() else y.size
    if n == 0:
        return float("nan")
    return float(np.sqrt(np.mean((y[:n] - ref[:n]) ** 2)))


def step_metrics(t, y, r, *, band: float = 0.02, tail: float = 0.1) -> dict[str, float]:
    """All step-response metrics of one trace, for the run table.

    Parameters
    ----------
    t, y, r : array_like
        The trace (see :func:`finite_prefix`).
    band : float, optional
        Settling band as a fraction of the step amplitude (default 0.02).
    tail : float, optional
        Fraction of the run averaged for the steady-state error (default 0.1).

    Returns
    -------
    dict of str to float
        ``iae``, ``ise``, ``itae``, ``overshoot_pct``, ``undershoot_pct``,
        ``settling_time_s``, ``steady_state_error``, ``rms_error`` (RMS of r - y),
        ``truncated`` (1.0 if the trace diverged and only its finite prefix was used, else
        0.0) and ``t_valid_s`` (duration of the finite prefix, s).

    Examples
    --------
    >>> import numpy as np
    >>> from delaycomp.analysis.metrics import step_metrics
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> y = 1.0 - np.exp(-t)                        # first-order step response, 1 s
    >>> m = step_metrics(t, y, 1.0)
    >>> round(m["settling_time_s"], 2), m["overshoot_pct"], round(m["iae"], 3)  # 2 %: ln 50 s
    (3.91, 0.0, 1.0)
    >>> y[500:] = np.nan                            # a run that diverged at t = 5 s
    >>> m = step_metrics(t, y, 1.0)
    >>> m["truncated"], round(m["t_valid_s"], 2), m["settling_time_s"]
    (1.0, 4.99, inf)
    """
    p = finite_prefix(t, y, r)
    args = (p.t, p.y, p.r)
    return {
        "iae": iae(*args),
        "ise": ise(*args),
        "itae": itae(*args),
        "overshoot_pct": overshoot(*args),
        "undershoot_pct": undershoot(*args),
        # the prefix alone would look settled; a diverged run never settles
        "settling_time_s": float("inf") if p.truncated else settling_time(*args, band=band),
        "steady_state_error": steady_state_error(*args, tail=tail),
        "rms_error": rms(p.y, p.r),
        "truncated": 1.0 if p.truncated else 0.0,
        "t_valid_s": float(p.t[-1] - p.t[0]) if p.n_valid else 0.0,
    }


def peak_metrics(y) -> dict[str, float]:
    """The extremes of a trace, by name, over its finite prefix.

    Returns
    -------
    dict of str to float
        ``peak`` = max |y| (the magnitude, whichever the sign), ``max_y`` = max y and
        ``min_y`` = min y (signed); ``nan`` without a finite sample.

    Examples
    --------
    >>> from delaycomp.analysis.metrics import peak_metrics
    >>> peak_metrics([0.0, 0.4, -1.5, 1.2])
    {'peak': 1.5, 'max_y': 1.2, 'min_y': -1.5}
    """
    y = np.asarray(y, dtype=float).ravel()
    bad = ~np.isfinite(y)
    y = y[:int(np.argmax(bad))] if bad.any() else y
    if not y.size:
        return {"peak": float("nan"), "max_y": float("nan"), "min_y": float("nan")}
    return {"peak": float(np.max(np.abs(y))), "max_y": float(np.max(y)),
            "min_y": float(np.min(y))}


#: Consecutive envelope growth rates agreeing to within this (relative) are "after the
#: transient"; at least _MIN_PEAKS envelope points must agree for a fit, and the line goes
#: through the last _MAX_PEAKS of them (the earliest carry the most transient).
_RATE_RTOL = 0.05
_MIN_PEAKS = 3
_MAX_PEAKS = 4


class GrowthFit(NamedTuple):
    """The exponent of a growing trace's envelope, |x(t)| ≈ C·e^(σt).

    Attributes
    ----------
    rate : float
        σ, 1/s; ``nan`` when no fit was possible (too few envelope points after the transient).
    method : str
        ``"peaks"`` (a line through ln|x| at the peaks of |x|), ``"tail"`` (through ln|x| on
        the final monotone rise: a real pole, no oscillation) or ``"none"``.
    n_points : int
        Envelope points (peaks, or samples) the line went through.
    t_from, t_to : float
        The window of the fit, s (``nan`` without a fit).
    """

    rate: float
    method: str
    n_points: int
    t_from: float
    t_to: float


_NO_FIT = GrowthFit(float("nan"), "none", 0, float("nan"), float("nan"))


def growth_rate(t, y, r=0.0) -> GrowthFit:
    """Growth exponent σ of the envelope of x = y − r: a property of the loop, not of where a
    divergence bound cut the trace.

    The peaks of |x| (one per half-period of an oscillation) are found on the finite prefix;
    the rates between consecutive peaks, ln(p_{k+1}/p_k)/(t_{k+1} − t_k), settle to σ once the
    dominant mode dominates. The fit keeps the longest run of final rates within 5 % of the
    last one ("after the transient"; at least three peaks) and puts a least-squares line
    through ln p_k at the last four peaks of it at most (each peak refined by a parabola
    through ln|x| at its three samples). Without such an oscillation (a real pole: y runs away
    monotonically) the line goes through ln|dy/dt| (which no offset bends) on the last part
    of its final rise where the local slope is within 1 % of the final one, if that spans at
    least one e-folding.

    Parameters
    ----------
    t : array_like, shape (n,)
        Time, s.
    y : array_like, shape (n,)
        The trace (e.g. the output of a diverging loop).
    r : array_like or float, optional
        Subtracted first (the reference: the step's level is no part of the growth).

    Returns
    -------
    GrowthFit

    Examples
    --------
    >>> import numpy as np
    >>> from delaycomp.analysis.metrics import growth_rate
    >>> t = np.arange(0.0, 60.0, 0.01)
    >>> fit = growth_rate(t, 1.0 + np.exp(0.1 * t) * np.cos(2.0 * t), 1.0)
    >>> round(fit.rate, 4), fit.method
    (0.1, 'peaks')
    """
    p = finite_prefix(t, y, r)
    x = np.abs(p.y - p.r)
    tt = p.t
    if x.size < 5:
        return _NO_FIT
    inner = (x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]) & (x[1:-1] > 0.0)
    peaks = np.flatnonzero(inner) + 1
    fit = _fit_peaks(tt, x, peaks)
    if fit is not None:
        return fit
    # no oscillation: |dy/dt| = |a·A|·e^(at) has no offset (a step's level, a constant
    # disturbance's) to bend ln|·| at the start of the rise
    v = np.abs(np.diff(p.y) / np.diff(tt))  # at the mid-points
    tm = 0.5 * (tt[1:] + tt[:-1])
    inner = (v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:]) & (v[1:-1] > 0.0)
    return _fit_tail(tm, v, np.flatnonzero(inner) + 1) or _NO_FIT


def _fit_peaks(t: np.ndarray, x: np.ndarray, peaks: np.ndarray) -> GrowthFit | None:
    if peaks.size < _MIN_PEAKS:
        return None
    # each peak refined by the parabola through ln|x| at its sample and the two neighbours
    # (the sampled maximum is off by up to dt/2 in time)
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b, c = (np.log(x[peaks + d]) for d in (-1, 0, 1))
        curv = a - 2.0 * b + c
        shift = np.where(curv < 0.0, 0.5 * (a - c) / curv, 0.0)
    shift = np.clip(np.nan_to_num(shift), -0.5, 0.5)
    dt = 0.5 * (t[peaks + 1] - t[peaks - 1])
    tp = t[peaks] + shift * dt
    lp = b - 0.25 * (a - c) * shift
    rates = np.diff(lp) / np.diff(tp)
    last = rates[-1]
    if not last > 0.0:
        return None
    k = rates.size - 1
    while k > 0 and abs(rates[k - 1] - last) <= _RATE_RTOL * abs(last):
        k -= 1
    if peaks.size - k < _MIN_PEAKS:
        return None
    k = max(k, peaks.size - _MAX_PEAKS)
    sel = slice(k, peaks.size)
    slope = float(np.polyfit(tp[sel], lp[sel], 1)[0])
    return GrowthFit(slope, "peaks", int(peaks.size - k), float(tp[k]), float(tp[-1]))


def _fit_tail(t: np.ndarray, x: np.ndarray, peaks: np.ndarray) -> GrowthFit | None:
    start = int(peaks[-1]) if peaks.size else 0
    zero = np.flatnonzero(x[start:] <= 0.0)
    if zero.size:
        start += int(zero[-1]) + 1
    falling = np.flatnonzero(np.diff(x[start:]) <= 0.0)
    if falling.size:
        start += int(falling[-1]) + 1  # the final strictly increasing stretch, |x| > 0
    if x.size - start < 10:
        return None
    lx = np.log(x[start:])
    ts = t[start:]
    slope = np.gradient(lx, ts)
    final = slope[-1]
    if not final > 0.0:
        return None
    # a single exponential has a constant slope: keep where it is within 1 % of the final one
    bad = np.flatnonzero(np.abs(slope - final) > 0.01 * final)
    k = int(bad[-1]) + 1 if bad.size else 0
    if ts.size - k < 10 or ts[-1] - ts[k] < 1.0 / final:  # at least one e-folding
        return None
    rate = float(np.polyfit(ts[k:], lx[k:], 1)[0])
    return GrowthFit(rate, "tail", int(ts.size - k), float(ts[k]), float(ts[-1]))
