"""Recursive least squares, plain and with a forgetting factor (thesis ch. 4.3, eq. 4-6 … 4-15).

The pure-numpy reference the kernel's :class:`~delaycomp.loop.RLSElement` is tested against,
usable on its own: the estimator, FIR and ARX regressors, the delay read from FIR taps, and the
FIR sizing.

Method: docs/methods/rls.md
"""

from __future__ import annotations

import math

import numpy as np

from delaycomp.errors import TooManyParametersError

__all__ = [
    "ALGORITHMS",
    "MAX_PARAMETERS",
    "RLS",
    "arx_regressor",
    "check_rls_settings",
    "delay_from_taps",
    "fast_forgetting_min",
    "fir_regressor",
    "max_parameters_message",
    "resolve_algorithm",
    "taps_for",
]

#: Largest number of estimated parameters ``n`` (taps). The covariance ``P`` is ``n × n`` and
#: each update reads and writes all of it: at n = 2000 that is 32 MB and ≈ 4·10⁶ multiply-adds
#: per sample. A 10 s delay sampled at 1 ms would need 10 002 taps — a 0.8 GB covariance and
#: 10⁸ operations per millisecond — so such an estimator must run slower (every 5 ms or more).
MAX_PARAMETERS = 2000

#: The covariance update forms of an FIR estimator: ``exact`` — eq. 4-14 on the full n × n
#: covariance, O(n²) per sample, any regressor and every safeguard; ``fast`` — the stabilised
#: fast transversal filter (Slock & Kailath 1991), O(n) per sample, one FIR delay line only and
#: no safeguards (docs/methods/rls.md, "The fast form"); ``auto`` — fast where it is allowed,
#: exact elsewhere.
ALGORITHMS = ("exact", "fast", "auto")

#: Relative distance to an integer below which ``tau_max / T`` counts as a whole number of
#: samples in :func:`taps_for` (as the delay lines of the kernel snap their schedules).
_SNAP_RTOL = 1e-9


def max_parameters_message(n: int, T: float | None = None, *, what: str = "the estimator",
                           every: int | None = None) -> str:
    """The error text for an estimator of ``n`` parameters (more than :data:`MAX_PARAMETERS`).

    Parameters
    ----------
    n : int
        Number of parameters asked for.
    T : float, optional
        Estimator period, s; with it the message says the period at which the taps would fit.
    what : str
        Names the estimator (``"RLS element 'asp/rls'"``).
    every : int, optional
        The estimator's ``every`` (loop steps per estimator sample), to suggest a larger one.

    Returns
    -------
    str
    """
    mb = n * n * 8 / 1e6
    size = f"{mb / 1e3:.1f} GB" if mb >= 1e3 else f"{mb:.0f} MB"
    msg = (f"{what} has {n} parameters, more than MAX_PARAMETERS = {MAX_PARAMETERS} (its "
           f"covariance would be {n} × {n} = {size}, all of it touched every sample)")
    # taps spanning a fixed delay scale as 1/T: a rate f times slower needs n/f taps
    factor = math.ceil(n / MAX_PARAMETERS)
    if T is not None:
        msg += (f"; run the estimator at a slower rate: T = {T:g} s → at least "
                f"{factor * T:g} s")
        if every is not None:
            msg += f" (every = {factor * every} instead of {every})"
        msg += ", with the taps sized by taps_for(tau_max, T)"
    else:
        msg += "; run the estimator at a slower rate (fewer taps span the same delay)"
    return msg


def taps_for(tau_max: float, T: float) -> int:
    """Number of FIR taps that span a delay of up to ``tau_max`` at estimator period ``T``.

    ``ceil(tau_max / T) + 2``: taps at lags ``0 … ceil(tau_max/T)`` hold a delay anywhere in
    ``[0, tau_max]``, a fractional one split over two neighbouring taps, plus one tap of margin
    (the same sizing as the kernel's delay buffers). A ratio within 1e-9 of an integer is taken
    as that integer (``taps_for(1.0, 0.05)`` is 22, not 23).

    Parameters
    ----------
    tau_max : float
        Largest delay to represent, s (>= 0).
    T : float
        Estimator period, s (> 0): the loop step times the estimator's ``every``.

    Returns
    -------
    int

    Raises
    ------
    TooManyParametersError
        More than :data:`MAX_PARAMETERS` taps; the message gives the slower period that fits.
    ValueError
        ``tau_max`` or ``T`` not finite, ``tau_max < 0`` or ``T <= 0``.

    Examples
    --------
    >>> from delaycomp.estimation.rls import taps_for
    >>> taps_for(1.0, 0.05), taps_for(12.0, 0.05)       # Fig 6.9: tau_max = 12 s at 50 ms
    (22, 242)
    """
    tau_max, T = float(tau_max), float(T)
    if not (math.isfinite(tau_max) and tau_max >= 0):
        raise ValueError(f"tau_max must be a finite delay >= 0 s, got {tau_max!r}")
    if not (math.isfinite(T) and T > 0):
        raise ValueError(f"T must be a finite period > 0 s, got {T!r}")
    ratio = tau_max / T
    whole = round(ratio)
    if abs(ratio - whole) <= _SNAP_RTOL * max(1.0, whole):
        ratio = whole
    n = math.ceil(ratio) + 2
    if n > MAX_PARAMETERS:
        raise TooManyParametersError(max_parameters_message(
            n, T, what=f"an FIR spanning tau_max = {tau_max:g} s at T = {T:g} s"))
    return n


def fir_regressor(history: np.ndarray, n_taps: int) -> np.ndarray:
    """FIR (tapped delay line) regressor ``φ = [x(m), x(m−1), …, x(m−n_taps+1)]``.

    Parameters
    ----------
    history : array_like, 1-D
        Samples of the input up to the current one, oldest first: ``history[-1]`` is ``x(m)``.
        Samples before the start are taken as 0 (a zero initial state).
    n_taps : int
        Number of taps (lags ``0 … n_taps−1`` samples).

    Returns
    -------
    ndarray, shape (n_taps,)
    """
    x = np.asarray(history, dtype=float).ravel()
    phi = np.zeros(int(n_taps))
    m = min(int(n_taps), x.size)
    if m:
        phi[:m] = x[::-1][:m]
    return phi


def arx_regressor(y_hist: np.ndarray, u_hist: np.ndarray, na: int, nb: int) -> np.ndarray:
    """ARX regressor ``φ = [u(m) … u(m−nb+1), −y(m−1) … −y(m−na)]``.

    For ``A(q⁻¹) y = B(q⁻¹) u``, i.e. ``y(m) = Σ_i b_i u(m−i) − Σ_i a_i y(m−i)``, the parameter
    vector is ``θ = [b_0 … b_{nb−1}, a_1 … a_na]`` (the layout of the kernel's
    :class:`~delaycomp.loop.RLSElement` with one regressor and ``ar_taps = na``).
    ``scipy.signal.lfilter(b, [1, a_1, …, a_na], u)`` generates such data.

    Parameters
    ----------
    y_hist : array_like, 1-D
        Past outputs, oldest first, *ending at* ``y(m−1)``: the target ``y(m)`` being
        predicted is not part of its own regressor.
    u_hist : array_like, 1-D
        Inputs, oldest first, ending at ``u(m)``.
    na, nb : int
        Number of output (autoregressive) and input taps.

    Returns
    -------
    ndarray, shape (nb + na,)
        Samples before the start are 0.
    """
    return np.concatenate([fir_regressor(u_hist, nb), -fir_regressor(y_hist, na)])


def delay_from_taps(theta: np.ndarray, T: float, lag0: int = 0) -> float:
    """Online delay estimate from identified FIR taps: the lag of the dominant taps, seconds.

    ``i* = argmax |θ_i|`` (the first, on a tie), then the centroid of the taps
    ``i*−1 … i*+1`` (those inside the vector), weighted by ``θ_i · sign(θ_i*)`` with negative
    weights dropped::

        tau = (lag0 + Σ w_i i / Σ w_i) · T

    Exact for a pure delay, whole or fractional: a delay of ``s + f`` samples (``0 <= f < 1``)
    shows as taps ``θ_s = (1−f)·g`` and ``θ_{s+1} = f·g`` (linear interpolation between
    samples, as the kernel's delay lines do; any gain ``g``), whose centroid is ``s + f``. For a
    delayed system with dynamics it is the lag of the bulk of the impulse response near its
    peak. Dropping neighbours of the opposite sign keeps the estimate within one tap of ``i*``
    and the denominator ``>= |θ_i*|``; all-zero taps (nothing identified yet) give ``lag0·T``.

    Parameters
    ----------
    theta : array_like, 1-D
        FIR taps, tap ``i`` at lag ``lag0 + i`` samples.
    T : float
        Estimator period (tap spacing), s.
    lag0 : int
        Lag of tap 0, samples (0 when the regressor's current sample is tap 0).

    Returns
    -------
    float
        The delay estimate, s; NaN when ``theta`` is not finite.

    Examples
    --------
    A delay of 2.25 samples at T = 0.1 s, split over taps 2 and 3:

    >>> from delaycomp.estimation.rls import delay_from_taps
    >>> f"{delay_from_taps([0.0, 0.0, 0.75, 0.25, 0.0], 0.1):.3f} s"
    '0.225 s'
    """
    th = np.asarray(theta, dtype=float).ravel()
    if th.size == 0:
        raise ValueError("delay_from_taps needs at least one tap")
    if not np.all(np.isfinite(th)):
        return float("nan")
    i_star = int(np.argmax(np.abs(th)))
    sign = 1.0 if th[i_star] >= 0.0 else -1.0
    num = den = 0.0
    for i in range(max(0, i_star - 1), min(th.size, i_star + 2)):
        w = sign * th[i]
        if w > 0.0:
            num += w * i
            den += w
    centroid = num / den if den > 0.0 else float(i_star)
    return (lag0 + centroid) * float(T)


class RLS:
    """Recursive least squares with forgetting factor (eq. 4-12, 4-14, 4-15).

    Parameters
    ----------
    n : int
        Number of parameters (1 … :data:`MAX_PARAMETERS`).
    forgetting : float
        Forgetting factor ``λ`` in (0, 1]; 1 is plain RLS (eq. 4-11).
    p0 : float
        Initial covariance ``P(0) = p0 · I`` (> 0). Large ``p0`` is a weak prior: the estimate
        after ``m`` samples is biased towards ``theta0`` by about ``(ΦᵀΦ)⁻¹ θ / p0``.
    theta0 : array_like, optional
        Prior parameters ``θ(0)``, shape (n,); default zeros.
    trace_cap : float, optional
        Covariance wind-up protection. With ``λ < 1`` and poor excitation (``φ ≈ 0`` for many
        samples) eq. 4-14 reduces to ``P ← P / λ``: ``trace P`` grows like ``λ^(−m)`` until
        the next excitation produces a huge, noise-driven correction (or P overflows). When
        ``trace P`` after an update exceeds ``trace_cap``, P is scaled down to it
        (``P ← P · trace_cap / trace P``) — the standard fix: the direction information in
        ``P`` is kept, its size is bounded. Applied after each update, so an initial
        ``n·p0`` above the cap is scaled down at the first one.
    dead_zone : float
        No update while ``|e| <= dead_zone`` (noise below a known level does not move θ nor
        wind up P); 0 disables it.
    freeze_above : float, optional
        No update while ``|e| > freeze_above``: an error that large means the model is not to
        be trusted (a disturbance is acting, a sensor glitch), and learning from it would
        corrupt θ.
    sigma0 : float, optional
        RLSWVF (thesis ch. 4.4): instead of ``forgetting``, each update uses the variable
        forgetting factor of Fortescue, Kershenbaum & Ydstie (1981),
        ``λ(m) = 1 − (1 − φᵀK)·e²/Σ₀ = 1 − e²/(Σ₀·(1 + φᵀPφ))`` (``K = Pφ/(1 + φᵀPφ)``),
        clamped to ``[forgetting_min, 1]``: an error larger than the noise level ``Σ₀``
        expects shortens the memory, a small one lengthens it. None: the constant λ.
    forgetting_min : float
        Lower clamp of the variable λ.

    Attributes
    ----------
    theta : ndarray, shape (n,)
        Current estimate ``θ(m)``.
    P : ndarray, shape (n, n)
        Current covariance, symmetric positive definite.
    n_updates : int
        Updates applied (skipped samples not counted).
    n_samples : int
        Calls of :meth:`update`.
    last_forgetting : float
        The λ of the last update (``forgetting`` before the first, and for the constant law).

    Notes
    -----
    Each update symmetrises P (``(P + Pᵀ)/2``): the standard form of eq. 4-14 subtracts a
    rank-1 term whose round-off is not symmetric, and an asymmetric P drifts until it loses
    definiteness. An update is skipped when ``λ + φᵀPφ`` is not finite and positive — never the
    case for a positive definite P, so it only catches a P already broken by round-off or
    overflow — and when the prediction error is not finite.

    Examples
    --------
    Identify the FIR ``y(m) = 2·x(m) − x(m−1)`` from noise-free data:

    >>> import numpy as np
    >>> from delaycomp.estimation.rls import RLS, fir_regressor
    >>> x = np.random.default_rng(0).standard_normal(50)
    >>> rls = RLS(2, forgetting=0.99, p0=1e4)
    >>> for m in range(x.size):
    ...     phi = fir_regressor(x[:m + 1], 2)
    ...     y_hat, error = rls.update(phi, 2.0 * phi[0] - phi[1])
    >>> np.round(rls.theta, 4).tolist(), rls.n_updates
    ([2.0, -1.0], 50)
    """

    def __init__(self, n: int, *, forgetting: float = 1.0, p0: float = 1e4,
                 theta0: np.ndarray | None = None, trace_cap: float | None = None,
                 dead_zone: float = 0.0, freeze_above: float | None = None,
                 sigma0: float | None = None, forgetting_min: float = 0.5):
        check_rls_settings(n, forgetting=forgetting, p0=p0, theta0=theta0, trace_cap=trace_cap,
                           dead_zone=dead_zone, freeze_above=freeze_above)
        if sigma0 is not None and not (0.0 < sigma0 < math.inf and 0.0 < forgetting_min <= 1.0):
            raise ValueError(f"variable forgetting needs a finite sigma0 > 0 and forgetting_min "
                             f"in (0, 1], got sigma0 = {sigma0!r}, forgetting_min = "
                             f"{forgetting_min!r}")
        self.sigma0 = None if sigma0 is None else float(sigma0)
        self.forgetting_min = float(forgetting_min)
        self.last_forgetting = float(forgetting)
        self.n = int(n)
        self.forgetting = float(forgetting)
        self.p0 = float(p0)
        self.trace_cap = None if trace_cap is None else float(trace_cap)
        self.dead_zone = float(dead_zone)
        self.freeze_above = None if freeze_above is None else float(freeze_above)
        self.theta = (np.zeros(self.n) if theta0 is None
                      else np.array(theta0, dtype=float).reshape(self.n))
        self.P = self.p0 * np.eye(self.n)
        self.n_updates = 0
        self.n_samples = 0

    def predict(self, phi: np.ndarray) -> float:
        """Prediction ``φᵀθ`` with the current estimate."""
        return float(np.asarray(phi, dtype=float) @ self.theta)

    def update(self, phi: np.ndarray, y: float) -> tuple[float, float]:
        """One sample: predict with θ(m−1), then update θ and P with ``(φ, y)``.

        Parameters
        ----------
        phi : array_like, shape (n,)
            Regressor ``φ(m)``.
        y : float
            Measured target ``y(m)``.

        Returns
        -------
        y_hat : float
            Prior prediction ``φ(m)ᵀ θ(m−1)``.
        error : float
            ``y(m) − y_hat``.
        """
        phi = np.asarray(phi, dtype=float).reshape(self.n)
        self.n_samples += 1
        y_hat = float(phi @ self.theta)
        e = float(y) - y_hat
        if not math.isfinite(e):
            return y_hat, e
        if self.dead_zone > 0.0 and abs(e) <= self.dead_zone:
            return y_hat, e
        if self.freeze_above is not None and abs(e) > self.freeze_above:
            return y_hat, e
        lam = self.forgetting
        g = self.P @ phi
        d = lam + float(phi @ g)  # eq. 4-15: λ + φᵀ P φ
        if self.sigma0 is not None:  # RLSWVF, Fortescue et al. (1981)
            q = float(phi @ g)
            lam = min(max(1.0 - e * e / (self.sigma0 * (1.0 + q)), self.forgetting_min), 1.0)
            d = lam + q
            self.last_forgetting = lam
        if not (d > 0.0 and math.isfinite(d)):
            return y_hat, e
        gain = g / d  # eq. 4-15: gain with forgetting factor
        self.theta = self.theta + gain * e  # eq. 4-12
        P = (self.P - np.outer(gain, g)) / lam  # eq. 4-14
        P = 0.5 * (P + P.T)
        if self.trace_cap is not None:
            tr = float(np.trace(P))
            if tr > self.trace_cap:  # wind-up: scale down to the cap
                P *= self.trace_cap / tr
        self.P = P
        self.n_updates += 1
        return y_hat, e


def check_rls_settings(n: int, *, forgetting: float, p0: float, theta0, trace_cap, dead_zone,
                       freeze_above, what: str = "RLS") -> None:
    """Validate RLS settings (shared by :class:`RLS` and the kernel's compiler).

    Raises
    ------
    TooManyParametersError
        ``n > MAX_PARAMETERS``.
    ValueError
        Any other setting out of range (the compiler re-raises it as a TopologyError).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"{what}: the number of parameters must be an integer >= 1, got {n!r}")
    if n > MAX_PARAMETERS:
        raise TooManyParametersError(max_parameters_message(int(n), what=what))
    lam = float(forgetting)
    if not (0.0 < lam <= 1.0):
        raise ValueError(f"{what}: forgetting factor must be in (0, 1], got {forgetting!r}")
    if not (math.isfinite(float(p0)) and float(p0) > 0.0):
        raise ValueError(f"{what}: p0 must be finite and > 0, got {p0!r}")
    if theta0 is not None:
        th = np.asarray(theta0, dtype=float)
        if th.size != n or not np.all(np.isfinite(th)):
            raise ValueError(f"{what}: theta0 must be {n} finite values, got shape {th.shape}")
    if trace_cap is not None and not (math.isfinite(float(trace_cap)) and float(trace_cap) > 0):
        raise ValueError(f"{what}: trace_cap must be finite and > 0 (or None), got {trace_cap!r}")
    if not (math.isfinite(float(dead_zone)) and float(dead_zone) >= 0.0):
        raise ValueError(f"{what}: dead_zone must be finite and >= 0, got {dead_zone!r}")
    if freeze_above is not None:
        fa = float(freeze_above)
        if not (fa > float(dead_zone) and fa > 0.0):  # inf allowed: never freezes
            raise ValueError(f"{what}: freeze_above must be > dead_zone ({dead_zone}) and > 0 "
                             f"(or None), got {freeze_above!r}")


def fast_forgetting_min(n: int) -> float:
    """Smallest forgetting factor at which the fast form of an ``n``-tap FIR is stable.

    ``1 − 1/(2n)``: the range in which Slock & Kailath (1991) show the error propagation of
    the stabilised fast transversal filter to be exponentially stable (measured here: n = 242
    holds its round-off at λ = 0.998 over 4·10⁴ steps and grows it 10× per 2000 steps at
    λ = 0.9975; docs/methods/rls.md).

    Parameters
    ----------
    n : int
        Number of taps (>= 1).

    Returns
    -------
    float
    """
    return 1.0 - 1.0 / (2.0 * int(n))


def resolve_algorithm(algorithm: str, n: int, *, forgetting: float, trace_cap, dead_zone: float,
                      freeze_above, fir: bool, what: str = "RLS") -> str:
    """The covariance form an estimator runs: ``"exact"`` or ``"fast"`` (see :data:`ALGORITHMS`).

    The fast form needs the shift structure of one tapped delay line (each sample's regressor
    is the previous one shifted by one tap) and an update on every sample with the same λ, so
    it is refused with a trace cap (it rescales P, which the fast form does not hold), a dead
    zone or a freeze threshold (a skipped sample breaks the shift structure), an ARX or
    multi-input regressor, and ``forgetting < 1 − 1/(2n)`` (:func:`fast_forgetting_min`).
    ``auto`` picks fast exactly when all of these allow it.

    Parameters
    ----------
    algorithm : {"exact", "fast", "auto"}
    n : int
        Number of parameters.
    forgetting, trace_cap, dead_zone, freeze_above
        The estimator's settings (``trace_cap``/``freeze_above`` None or inf when off).
    fir : bool
        The regressor is one FIR delay line (no ARX taps, one input).
    what : str
        Names the estimator in the message.

    Returns
    -------
    str
        ``"exact"`` or ``"fast"``.

    Raises
    ------
    ValueError
        ``algorithm`` unknown, or ``fast`` asked for with a setting it does not support; the
        message names the setting's key.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"{what}: algorithm must be one of {', '.join(ALGORITHMS)}, got "
                         f"{algorithm!r}")
    if algorithm == "exact":
        return "exact"
    why = []
    if trace_cap is not None and math.isfinite(float(trace_cap)):
        why.append(f"trace_cap = {trace_cap:g} (must be null: the fast form does not hold P "
                   f"to rescale)")
    if float(dead_zone) > 0.0:
        why.append(f"dead_zone = {dead_zone:g} (must be 0: a skipped sample breaks the shift "
                   f"structure)")
    if freeze_above is not None and math.isfinite(float(freeze_above)):
        why.append(f"freeze_above = {freeze_above:g} (must be null: a skipped sample breaks the "
                   f"shift structure)")
    if not fir:
        why.append("regressor is not one FIR delay line (ARX taps or several inputs)")
    lam_min = fast_forgetting_min(n)
    if float(forgetting) < lam_min - 1e-12:  # on the bound, to round-off, is inside
        why.append(f"forgetting = {forgetting:g} is below 1 − 1/(2n) = {lam_min:.6g} for n = {n} "
                   f"taps (the fast form's stability range)")
    if not why:
        return "fast"
    if algorithm == "auto":
        return "exact"
    raise ValueError(f"{what}: algorithm fast is not available: " + "; ".join(why))
