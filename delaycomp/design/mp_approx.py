"""Minimum-phase (MP) approximation of a plant's RHP-zero polynomial (thesis ch. 2.2.2, 5.3).

The NMP-DOB of the thesis inverts a non-minimum-phase plant by replacing the polynomial of its
right-half-plane zeros, ``N_P`` (``s − 12.449088`` for the Tower Trainer, eq. 5-8), by a
minimum-phase, non-causal rational approximation ``A = N_approx/D_approx`` fitted on the band
``0 ≤ ω ≤ min Re(z_RHP)`` (eq. 2-16, 2-17; original cost eq. 5-6, modified cost eq. 5-7).

Cost readings
-------------
The printed cost ``E = x_amp|e(jω)|² + x_phase·arg(e(jω))²`` with ``e = N_P − N_approx/D_approx``
(eq. 2-16) is ambiguous: taken literally, the phase term asks for ``e`` to be a *positive real*
number, not small, which is no approximation criterion. Three readings are offered (``cost=``):

``"literal"``
    ``x_amp|e|² + x_phase·arg(e)²``, ``arg`` the principal value in (−π, π] (eq. 2-16 as printed).
``"phase_difference"``
    ``x_amp|e|² + x_phase·(arg N_P − arg A)²``, the phase difference continuous along the grid
    (``numpy.unwrap``), anchored at its principal value at the first grid point.
``"wrapped_phase_difference"`` (default)
    same with the phase difference wrapped to (−π, π] at every frequency.

Normalisation: ``E`` is the **mean** over ``n_omega`` (default 200) equally spaced points
``numpy.linspace(0, omega_max, n_omega)``, both ends included. This reproduces the prototype's
numbers: eq. 5-9 scores 1.2426 under the modified weights (reported as 1.24), the forced
non-causal optimum 0.6208 (0.62) and eq. 5-14 19.4585 (19.46). It gives 8.774 for eq. 5-13 where
the prototype reported 8.57: that score is dominated by the DC sample (``|e(0)|² = 486.6``, a
fifth of the weighted sum at ω = 0 alone), so it moves with the grid density (8.57 needs
≈ 228 points, a trapezoidal mean gives 7.57); no plain mean, sum or quadrature on this grid
gives 8.57 together with the other three numbers. The ranking 5-13 < 5-14 holds for every grid
tried. A *sum* is 200 × the mean.

Weights (``x_amp``, ``x_phase``): a float (constant weight: the original cost, eq. 2-17/5-6), a
named weight ``"exp(-10w)"`` (any ``"exp(-a*w)"``, ``w`` in rad/s) or a numeric string, or a
callable ``f(omega) -> array`` (not cached). Defaults are the modified cost's (eq. 5-7/5-8):
``x_amp(ω) = exp(−10ω)``, ``x_phase = 10``.

Degenerate optima
-----------------
For a real zero ``z`` the causal ``A = −z²/(s + z)`` has *exactly* the phase of ``s − z`` on the
whole axis (``e = s²/(s + z)``), so under both phase-difference readings, and with the steep
amplitude weight ``exp(−10ω)``, the unconstrained optimum drives the ``s²`` and ``s``
coefficients of ``N_approx`` to 0 (measured, 8 starts: ``(−1.3e-5 s² − 0.090 s − 153.3)/(s +
12.31)``, cost 5.9e-6; ``−z²/(s + z)`` itself scores 1.2e-7). The literal reading is degenerate
too (``s²`` coefficient → 0) but its optimum is *not* ``−z²/(s + z)`` (which it scores 73.1):
``(−4e-5 s² − 0.26 s − 415.6)/(s + 18.46)``, cost 1.38, an 81 % DC error. Eq. 5-9 scores worse
than these optima under every reading (1.2426 phase readings, 62.6 literal), and has a 16 % DC
error (``A(0) = −10.43`` against ``N_P(0) = −12.45``).

A non-causal approximation (which the DOB needs, so that ``Q·Pm⁻¹`` inverts the RHP zero's gain
at high frequency) must therefore be *forced*: ``fixed={"n2": ...}`` or ``min_leading``
(``|n_{num_degree}| ≥ min_leading``), **with** ``min_damping``: with ``min_leading = 0.183``
alone the optimiser parks an undamped numerator pair just above the band (ζ = 4e-4 at
±20.4j rad/s, cost 3e-7), i.e. the causal optimum times ``(1 + s²/ω_n²)``. With ``n2 = −0.183``
(or ``min_leading = 0.183``) and ``min_damping = 0.75`` (eq. 5-9's numerator has ζ = 0.752):
``(−0.183 s² − 5.9546 s − 86.113)/(s + 5.4896)``, cost 0.6217 against 1.2426 for eq. 5-9.
``min_leading`` is not scale-invariant: on higher-order problems the optimiser can satisfy it
while moving the other roots far out, so that the ``s^num_degree`` term is negligible in the
band; :attr:`MPChecks.non_causal` therefore looks at the term's weight at the band edge.

Constraints (E1, E2 of eq. 2-17)
--------------------------------
E1, Hurwitz ``N_approx`` and ``D_approx``, is imposed as smooth inequalities on the roots' real
parts, ``Re(root) ≤ −min_root_real`` (scaled by ``1/(1 + |root|)`` so that a root escaping to
−∞ as the leading coefficient vanishes stays bounded); ``min_damping`` bounds ζ = −Re r/|r| of
every root. E2 is the frequency grid. The constraints are **always re-checked on the roots of
the returned coefficients** (:class:`MPChecks`); the optimiser's own feasibility report is not
trusted.

The problem is solved with ``scipy.optimize.minimize(method="trust-constr")`` (interior point
for the inequality constraints, analytic cost gradient) from ``starts`` deterministic starting
points; results are cached on disk as JSON keyed by a sha256 of every input.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
import os
import re
import tempfile
import types
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import control
import numpy as np
import scipy
from scipy.optimize import NonlinearConstraint, minimize

from delaycomp.errors import DesignError

__all__ = [
    "COSTS",
    "THESIS_APPROXIMATIONS",
    "BodeComparison",
    "MPApproximation",
    "MPChecks",
    "RHPFactor",
    "ThesisApproximation",
    "check_approximation",
    "mp_approximation",
    "rhp_factor",
    "score",
]

_log = logging.getLogger(__name__)

#: Bump when the optimisation changes, so stale cache entries are not reused.
_ALGORITHM_VERSION = 1

#: The cost readings (see the module docstring).
COSTS: tuple[str, ...] = ("literal", "phase_difference", "wrapped_phase_difference")

#: Default weights: the modified cost of eq. 5-7 with the thesis's choice (eq. 5-8 text).
_DEFAULT_X_AMP = "exp(-10w)"
_DEFAULT_X_PHASE = 10.0

#: A root is Hurwitz in the checks if Re(root) < 0; a requested constraint holds on the result
#: if it is violated by at most this much (constraint units: rad/s, damping ratio, coefficient).
_CHECK_TOL = 1e-6

#: A result is non-causal when its s^num_degree term weighs at least this much at the band edge.
_NONCAUSAL_RATIO = 1e-3

#: trust-constr tolerances (on the scaled problem, module docstring).
_GTOL = 1e-9
_XTOL = 1e-10

WeightSpec = float | str | Callable[[np.ndarray], Any]


# --------------------------------------------------------------------------------------------
# Thesis coefficient sets
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ThesisApproximation:
    """An MP approximation printed in the thesis.

    Attributes
    ----------
    equation : str
        Equation label, e.g. ``"5-9"``.
    n_p : tuple of float
        The RHP-zero polynomial it approximates, descending powers of ``s``.
    num, den : tuple of float
        ``N_approx`` and ``D_approx``, descending powers of ``s`` (``D_approx`` monic).
    note : str
        Where it comes from.
    """

    equation: str
    n_p: tuple[float, ...]
    num: tuple[float, ...]
    den: tuple[float, ...]
    note: str


THESIS_APPROXIMATIONS: Mapping[str, ThesisApproximation] = types.MappingProxyType({
    # eq. 5-8/5-9: Tower Trainer RHP zero, modified cost (5-7), x_amp = exp(-10w), x_phase = 10
    "5-9": ThesisApproximation(
        "5-9", (1.0, -12.449088), (-0.183, -5.486, -72.63), (1.0, 6.963),
        "Tower Trainer 60 (eq. 5-1) RHP zero; modified cost eq. 5-7"),
    # eq. 5-13: test system (5-12) of ref. [2], original cost (5-6); -0.2940 (s^2 + 100s + 10)
    "5-13": ThesisApproximation(
        "5-13", (1.0, -25.0), (-0.2940, -29.40, -2.940), (1.0, 1.0),
        "test system eq. 5-12 (ref. [2]); original cost eq. 5-6"),
    # eq. 5-14: same system, modified cost (5-7)
    "5-14": ThesisApproximation(
        "5-14", (1.0, -25.0), (-2.764, -24.98, -0.4944), (1.0, 0.01978),
        "test system eq. 5-12 (ref. [2]); modified cost eq. 5-7"),
})


# --------------------------------------------------------------------------------------------
# RHP factor
# --------------------------------------------------------------------------------------------


class RHPFactor(NamedTuple):
    """Split of a numerator ``num = N_P · rest`` (unpacks as ``(n_p, zeros, rest)``).

    Attributes
    ----------
    n_p : tuple of float
        ``N_P = ∏(s − z_i)`` over the RHP zeros, monic, descending powers of ``s``; ``(1.0,)``
        when there is none.
    zeros : tuple of complex
        The RHP zeros ``z_i`` in rad/s (complex pairs adjacent), sorted by real part.
    rest : tuple of float
        The remaining factor (the original leading coefficient times the other zeros' factors).
    """

    n_p: tuple[float, ...]
    zeros: tuple[complex, ...]
    rest: tuple[float, ...]


def rhp_factor(num: Sequence[float], *, rtol: float = 1e-9) -> RHPFactor:
    """Split a plant numerator into its RHP-zero polynomial ``N_P`` and the rest.

    Parameters
    ----------
    num : sequence of float
        Numerator coefficients, descending powers of ``s`` (leading zeros are dropped).
    rtol : float, optional
        A zero ``z`` counts as RHP if ``Re z > rtol·max(1, |z|)``. Zeros on the imaginary axis
        stay in ``rest`` (which is then not minimum phase).

    Returns
    -------
    RHPFactor
        ``(n_p, zeros, rest)`` with ``num = n_p · rest``. For the Tower Trainer numerator
        (eq. 5-1) ``n_p = (1, −12.4490883)``.

    Raises
    ------
    ValueError
        ``num`` is empty, all zero or not finite.
    DesignError
        The polynomial division ``num / N_P`` leaves a remainder (ill-conditioned roots).
    """
    p = _poly(num, "num")
    roots = np.roots(p)
    is_rhp = roots.real > rtol * np.maximum(1.0, np.abs(roots))
    zeros = roots[is_rhp]
    zeros = zeros[np.lexsort((zeros.imag, zeros.real))]
    if zeros.size == 0:
        return RHPFactor((1.0,), (), tuple(float(c) for c in p))
    n_p = np.real(np.poly(zeros))  # monic, ∏ (s − z_i); conjugate pairs give real coefficients
    quot, rem = np.polydiv(p, n_p)
    scale = float(np.max(np.abs(p)))
    if rem.size and float(np.max(np.abs(rem))) > 1e-7 * scale:
        raise DesignError(f"num / N_P leaves a remainder {rem} (roots {roots}): the RHP zeros "
                          "are too ill-conditioned to factor out")
    return RHPFactor(tuple(float(c) for c in n_p), tuple(complex(z) for z in zeros),
                     tuple(float(c) for c in quot))


# --------------------------------------------------------------------------------------------
# Weights and cost
# --------------------------------------------------------------------------------------------

_NUM = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_EXP_RE = re.compile(rf"^exp\(-({_NUM})\*?(?:w|omega|ω)\)$")


@dataclasses.dataclass(frozen=True)
class _Weight:
    """A parsed weight: ``kind`` "const" (value a) or "exp" (exp(−a ω)) or "callable"."""

    kind: str
    a: float
    func: Callable[[np.ndarray], Any] | None
    text: str

    def __call__(self, w: np.ndarray) -> np.ndarray:
        if self.kind == "const":
            return np.full(w.shape, self.a)
        if self.kind == "exp":
            return np.exp(-self.a * w)
        assert self.func is not None
        val = np.broadcast_to(np.asarray(self.func(w), dtype=float), w.shape).copy()
        if not np.all(np.isfinite(val)) or np.any(val < 0):
            raise ValueError(f"weight {self.text} must be finite and >= 0 on the grid")
        return val

    @property
    def cacheable(self) -> bool:
        return self.kind != "callable"


def _parse_weight(spec: WeightSpec, name: str) -> _Weight:
    if isinstance(spec, _Weight):
        return spec
    if isinstance(spec, bool):
        raise ValueError(f"{name} must be a float, a named weight or a callable, got {spec!r}")
    if isinstance(spec, (int, float, np.floating, np.integer)):
        a = float(spec)
        if not math.isfinite(a) or a < 0:
            raise ValueError(f"{name} must be finite and >= 0, got {spec!r}")
        return _Weight("const", a, None, f"{a:g}")
    if isinstance(spec, str):
        txt = re.sub(r"\s+", "", spec).lower()
        try:
            return _parse_weight(float(txt), name)
        except ValueError:
            pass
        m = _EXP_RE.match(txt)
        if m:
            a = float(m.group(1))
            if not math.isfinite(a):
                raise ValueError(f"{name}: bad rate in {spec!r}")
            return _Weight("exp", a, None, f"exp(-{a:g}w)")
        raise ValueError(f"{name}: unknown named weight {spec!r}; expected a number or "
                         "'exp(-a*w)' (w in rad/s)")
    if callable(spec):
        label = getattr(spec, "__name__", None) or repr(spec)
        return _Weight("callable", math.nan, spec, f"<callable {label}>")
    raise ValueError(f"{name} must be a float, a named weight or a callable, got {spec!r}")


def _check_cost(cost: str) -> str:
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {COSTS}, got {cost!r}")
    return cost


def _grid(n_p: np.ndarray, omega_max: float | None, n_omega: int) -> tuple[np.ndarray, float]:
    if isinstance(n_omega, bool) or not isinstance(n_omega, (int, np.integer)) or n_omega < 2:
        raise ValueError(f"n_omega must be an integer >= 2, got {n_omega!r}")
    if omega_max is None:
        z = np.roots(n_p)
        if z.size == 0:
            raise ValueError("N_P has no zeros: give omega_max")
        omega_max = float(np.min(z.real))
    omega_max = float(omega_max)
    if not (math.isfinite(omega_max) and omega_max > 0):
        raise ValueError(f"omega_max must be finite and > 0 rad/s (the smallest Re of the RHP "
                         f"zeros by default), got {omega_max!r}")
    return np.linspace(0.0, omega_max, int(n_omega)), omega_max  # eq. 2-17 E2


def _residuals(n_p: np.ndarray, num: np.ndarray, den: np.ndarray, w: np.ndarray,
               xa: np.ndarray, xp: np.ndarray, cost: str, jac: bool
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """Stacked residuals [√x_amp Re e, √x_amp Im e, √x_phase φ] (3n) on the grid, so that the
    pointwise cost is their squared sum (eq. 5-7), and their Jacobian w.r.t. the full
    coefficient vector [num, den] (descending powers)."""
    s = 1j * w
    NP = np.polyval(n_p, s)
    N = np.polyval(num, s)
    D = np.polyval(den, s)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        A = N / D
        e = NP - A  # eq. 2-16 / 5-8
        if cost == "literal":
            ph = np.angle(e)
        else:
            ph = np.angle(NP / A)  # arg N_P − arg A, wrapped to (−π, π]
            if cost == "phase_difference":
                ph = np.unwrap(ph)
    ra, rp = np.sqrt(xa), np.sqrt(xp)
    r = np.concatenate((ra * e.real, ra * e.imag, rp * ph))
    if not jac:
        return r, None
    # dA/dn_k = s^k/D, dA/dd_k = −A s^k/D; de = −dA; dφ = −Im(dA/ref), ref = e (literal:
    # φ = arg e) or A (φ = arg N_P − arg A)
    pn = np.arange(num.size - 1, -1, -1)
    pd = np.arange(den.size - 1, -1, -1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        dA = np.concatenate((s[None, :] ** pn[:, None] / D,
                             -A * s[None, :] ** pd[:, None] / D))
        ref = e if cost == "literal" else A
        d_ph = -np.imag(dA / ref)
    J = np.concatenate((-ra * dA.real, -ra * dA.imag, rp * d_ph), axis=1).T
    return r, J


def _cost_and_grad(n_p: np.ndarray, num: np.ndarray, den: np.ndarray, w: np.ndarray,
                   xa: np.ndarray, xp: np.ndarray, cost: str, grad: bool
                   ) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """Mean cost on the grid and its gradient w.r.t. the full num and den coefficient vectors."""
    r, J = _residuals(n_p, num, den, w, xa, xp, cost, grad)
    n = w.size
    value = float(np.sum(r ** 2) / n)
    if J is None:
        return value, None, None
    g = 2.0 / n * (J.T @ r)
    return value, g[: num.size], g[num.size:]


def score(n_p: Sequence[float], num: Sequence[float], den: Sequence[float], *,
          cost: str = "wrapped_phase_difference", x_amp: WeightSpec = _DEFAULT_X_AMP,
          x_phase: WeightSpec = _DEFAULT_X_PHASE, omega_max: float | None = None,
          n_omega: int = 200) -> float:
    """Cost of a given approximation ``num/den`` of ``n_p`` (eq. 2-17/5-6/5-7).

    Parameters
    ----------
    n_p : sequence of float
        RHP-zero polynomial ``N_P``, descending powers of ``s``.
    num, den : sequence of float
        ``N_approx`` and ``D_approx``, descending powers of ``s``.
    cost : str, optional
        One of :data:`COSTS` (module docstring); default ``"wrapped_phase_difference"``.
    x_amp, x_phase : float, str or callable, optional
        Amplitude and phase weights (default ``"exp(-10w)"`` and ``10``, eq. 5-8 text).
    omega_max : float, optional
        Upper end of the grid in rad/s (default ``min Re`` of the roots of ``n_p``, E2).
    n_omega : int, optional
        Number of grid points (default 200).

    Returns
    -------
    float
        Mean of the pointwise cost over ``linspace(0, omega_max, n_omega)``. E.g. eq. 5-9 scores
        1.2426 under the defaults.
    """
    n_p_a = _poly(n_p, "n_p")
    w, _ = _grid(n_p_a, omega_max, n_omega)
    xa = _parse_weight(x_amp, "x_amp")(w)
    xp = _parse_weight(x_phase, "x_phase")(w)
    value, _, _ = _cost_and_grad(n_p_a, _poly(num, "num"), _poly(den, "den"), w, xa, xp,
                                 _check_cost(cost), False)
    return value


# --------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class MPChecks:
    """Constraint checks evaluated on the roots of the result's coefficients.

    Attributes
    ----------
    hurwitz_num, hurwitz_den : bool
        Every root of ``N_approx`` (``D_approx``) has ``Re < 0`` (E1).
    max_real_num, max_real_den : float
        Largest real part of the roots, rad/s (``-inf`` for a constant polynomial).
    margin_ok : bool
        Every root has ``Re ≤ −min_root_real`` (within 1e-6).
    leading : float
        Leading numerator coefficient ``n_{num_degree}``.
    leading_band_ratio : float
        Weight of the leading term at the band edge: ``|n_nd| ω_max^nd / max_k |n_k| ω_max^k``
        (0.39 for eq. 5-9; ~1e-5 at the degenerate causal optimum).
    non_causal : bool
        ``num_degree > den_degree`` and ``leading_band_ratio ≥ 1e-3``: the improper term
        matters in the band, not just on paper.
    leading_ok : bool
        ``|leading| ≥ min_leading`` (within 1e-6), or no ``min_leading`` requested.
    min_damping_num, min_damping_den : float
        Smallest damping ratio ζ = −Re r/|r| over the roots (1 for a real LHP root, negative
        for an RHP root; ``nan`` if there is no root).
    damping_ok : bool
        Both minimum dampings ≥ ``min_damping`` (within 1e-6), or none requested.
    dc_value : float
        ``A(0) = N_approx(0)/D_approx(0)``.
    dc_target : float
        ``N_P(0)``.
    dc_error : float
        ``(A(0) − N_P(0))/|N_P(0)|`` (dimensionless; +0.162 for eq. 5-9: −10.43 vs −12.45).
    satisfied : bool
        Hurwitz, margin, leading and damping constraints all hold.
    """

    hurwitz_num: bool
    hurwitz_den: bool
    max_real_num: float
    max_real_den: float
    margin_ok: bool
    leading: float
    leading_band_ratio: float
    non_causal: bool
    leading_ok: bool
    min_damping_num: float
    min_damping_den: float
    damping_ok: bool
    dc_value: float
    dc_target: float
    dc_error: float
    satisfied: bool


@dataclasses.dataclass(frozen=True)
class BodeComparison:
    """Frequency responses of ``N_P``, the approximation and the mirror ``N_P(−s)`` (Fig. 5.5).

    Attributes
    ----------
    omega : numpy.ndarray
        Frequencies, rad/s.
    n_p, approx, mirrored : numpy.ndarray of complex
        ``N_P(jω)``, ``N_approx(jω)/D_approx(jω)`` and ``N_P(−jω)`` (for ``N_P = s − z`` the
        symmetric polynomial ``−s − z``).
    """

    omega: np.ndarray
    n_p: np.ndarray
    approx: np.ndarray
    mirrored: np.ndarray

    def mag_db(self, which: str) -> np.ndarray:
        """Magnitude in dB of ``which`` (``"n_p"``, ``"approx"`` or ``"mirrored"``)."""
        return 20.0 * np.log10(np.abs(self._get(which)))

    def phase_deg(self, which: str) -> np.ndarray:
        """Phase in degrees of ``which``, unwrapped along ``omega``."""
        return np.degrees(np.unwrap(np.angle(self._get(which))))

    def _get(self, which: str) -> np.ndarray:
        if which not in ("n_p", "approx", "mirrored"):
            raise ValueError(f"which must be 'n_p', 'approx' or 'mirrored', got {which!r}")
        return getattr(self, which)


@dataclasses.dataclass(frozen=True)
class MPApproximation:
    """Result of :func:`mp_approximation`.

    Attributes
    ----------
    n_p : tuple of float
        The approximated RHP-zero polynomial ``N_P``, descending powers of ``s``.
    num, den : tuple of float
        ``N_approx`` (degree ``num_degree``) and ``D_approx`` (monic, degree ``den_degree``),
        descending powers of ``s``.
    cost : float
        Cost of ``num/den`` (mean over the grid).
    cost_name : str
        The reading, one of :data:`COSTS`.
    x_amp, x_phase : str
        The weights, as text (``"exp(-10w)"``, ``"10"``).
    omega_max : float
        Upper end of the grid, rad/s.
    n_omega : int
        Number of grid points.
    num_roots, den_roots : tuple of complex
        Roots of ``N_approx`` and ``D_approx``, rad/s, sorted by real part.
    checks : MPChecks
        Constraints checked on those roots.
    min_leading, min_damping, min_root_real : float or None
        The constraints requested.
    fixed : tuple of (str, float)
        Fixed coefficients, e.g. ``(("n2", -0.183),)``.
    n_starts : int
        Number of starting points.
    n_success : int
        Starts whose optimiser run reported success.
    n_feasible : int
        Starts whose result satisfied every constraint on its roots.
    success : bool
        The optimiser reported success on the chosen start.
    start_costs : tuple of float
        Final cost of every start (``inf`` where the result violated a constraint).
    cache_key : str or None
        sha256 of every input (``None`` with a callable weight: not cached).
    """

    n_p: tuple[float, ...]
    num: tuple[float, ...]
    den: tuple[float, ...]
    cost: float
    cost_name: str
    x_amp: str
    x_phase: str
    omega_max: float
    n_omega: int
    num_roots: tuple[complex, ...]
    den_roots: tuple[complex, ...]
    checks: MPChecks
    min_leading: float | None
    min_damping: float | None
    min_root_real: float
    fixed: tuple[tuple[str, float], ...]
    n_starts: int
    n_success: int
    n_feasible: int
    success: bool
    start_costs: tuple[float, ...]
    cache_key: str | None

    @property
    def num_degree(self) -> int:
        return len(self.num) - 1

    @property
    def den_degree(self) -> int:
        return len(self.den) - 1

    @property
    def tf(self) -> control.TransferFunction:
        """``N_approx/D_approx`` as a ``control.TransferFunction``.

        Improper when non-causal: fine for evaluation and polynomial algebra, but it cannot be
        converted to state space or simulated; use :meth:`evaluate`.
        """
        return control.tf(list(self.num), list(self.den))

    def evaluate(self, s: Any) -> np.ndarray:
        """``N_approx(s)/D_approx(s)`` at complex ``s`` (array-like), by ``numpy.polyval``."""
        s = np.asarray(s, dtype=complex)
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def bode_data(self, omega: Any) -> BodeComparison:
        """``N_P``, the approximation and the mirrored ``N_P(−s)`` at ``jω`` (thesis Fig. 5.5).

        Parameters
        ----------
        omega : array_like of float
            Frequencies, rad/s.
        """
        w = np.asarray(omega, dtype=float)
        s = 1j * w
        return BodeComparison(omega=w, n_p=np.polyval(self.n_p, s), approx=self.evaluate(s),
                              mirrored=np.polyval(self.n_p, -s))

    def score_of(self, num: Sequence[float], den: Sequence[float]) -> float:
        """Cost of another coefficient set under this result's cost, weights and grid.

        Raises
        ------
        ValueError
            This result used a callable weight (not reproducible from its text).
        """
        return score(self.n_p, num, den, cost=self.cost_name, x_amp=self.x_amp,
                     x_phase=self.x_phase, omega_max=self.omega_max, n_omega=self.n_omega)

    def to_yaml_dict(self) -> dict[str, Any]:
        """Plain ``dict`` (floats, lists, str) for ``yaml.safe_dump``; complex roots as [re, im]."""
        def roots(rs: tuple[complex, ...]) -> list[list[float]]:
            return [[float(r.real), float(r.imag)] for r in rs]
        return {
            "n_p": list(self.n_p),
            "num": list(self.num),
            "den": list(self.den),
            "cost": float(self.cost),
            "cost_name": self.cost_name,
            "x_amp": self.x_amp,
            "x_phase": self.x_phase,
            "omega_max": float(self.omega_max),
            "n_omega": int(self.n_omega),
            "num_roots": roots(self.num_roots),
            "den_roots": roots(self.den_roots),
            "checks": {k: (bool(v) if isinstance(v, (bool, np.bool_)) else float(v))
                       for k, v in dataclasses.asdict(self.checks).items()},
            "constraints": {"min_leading": self.min_leading, "min_damping": self.min_damping,
                            "min_root_real": self.min_root_real,
                            "fixed": {k: v for k, v in self.fixed}},
            "n_starts": self.n_starts,
            "n_success": self.n_success,
            "n_feasible": self.n_feasible,
            "success": bool(self.success),
            "start_costs": [float(c) for c in self.start_costs],
            "cache_key": self.cache_key,
        }

    def report(self) -> str:
        """Human-readable summary, with the thesis coefficient sets for the same ``N_P`` scored
        under the same cost, weights and grid."""
        c = self.checks
        lines = [
            f"MP approximation of N_P = {_poly_str(self.n_p)}",
            f"  N_approx/D_approx = ({_poly_str(self.num)}) / ({_poly_str(self.den)})",
            f"  cost ({self.cost_name}, x_amp = {self.x_amp}, x_phase = {self.x_phase}, "
            f"mean over {self.n_omega} points in [0, {self.omega_max:.6g}] rad/s) = "
            f"{self.cost:.6g}",
            f"  num roots: {_roots_str(self.num_roots)}",
            f"  den roots: {_roots_str(self.den_roots)}",
            f"  checks: Hurwitz num {c.hurwitz_num} (max Re {c.max_real_num:.4g}), den "
            f"{c.hurwitz_den} (max Re {c.max_real_den:.4g}); non-causal {c.non_causal} "
            f"(leading {c.leading:.6g}); min damping num {c.min_damping_num:.4g} den "
            f"{c.min_damping_den:.4g}; DC A(0) = {c.dc_value:.6g} vs N_P(0) = "
            f"{c.dc_target:.6g} ({100 * c.dc_error:+.2f} %); constraints satisfied "
            f"{c.satisfied}",
            f"  starts: {self.n_starts}, optimiser success {self.n_success}, feasible "
            f"{self.n_feasible}",
        ]
        comparable = [t for t in THESIS_APPROXIMATIONS.values()
                      if len(t.n_p) == len(self.n_p)
                      and np.allclose(t.n_p, self.n_p, rtol=1e-5, atol=0)]
        if comparable and not self.x_amp.startswith("<callable"):
            lines.append("  thesis coefficient sets under the same cost:")
            for t in comparable:
                val = self.score_of(t.num, t.den)
                tc = check_approximation(self.n_p, t.num, t.den, omega_max=self.omega_max)
                lines.append(f"    ({t.equation}) ({_poly_str(t.num)}) / ({_poly_str(t.den)}): "
                             f"cost {val:.6g} [ours {self.cost:.6g}], DC error "
                             f"{100 * tc.dc_error:+.2f} %")
        return "\n".join(lines)


def check_approximation(n_p: Sequence[float], num: Sequence[float], den: Sequence[float], *,
                        omega_max: float | None = None, min_leading: float | None = None,
                        min_damping: float | None = None,
                        min_root_real: float | None = None) -> MPChecks:
    """The checks of :class:`MPChecks` for any coefficient set (e.g. a thesis one).

    Parameters
    ----------
    n_p, num, den : sequence of float
        ``N_P``, ``N_approx``, ``D_approx``, descending powers of s (``den`` need not be monic).
    omega_max : float, optional
        Band edge for ``leading_band_ratio``, rad/s (default ``min Re`` of the roots of ``n_p``).
    min_leading, min_damping, min_root_real : float, optional
        Constraints to check, as in :func:`mp_approximation` (``min_root_real`` default 1e-6).

    Returns
    -------
    MPChecks
    """
    n_p_a, num_a, den_a = _poly(n_p, "n_p"), _poly(num, "num"), _poly(den, "den")
    _, w0 = _grid(n_p_a, omega_max, 2)
    params = {
        "n_p": n_p_a, "num_degree": num_a.size - 1, "den_degree": den_a.size - 1,
        "omega_max": w0, "min_leading": _opt_nonneg(min_leading, "min_leading"),
        "min_damping": _opt_nonneg(min_damping, "min_damping", 1.0),
        "min_root_real": 1e-6 if min_root_real is None else _opt_nonneg(min_root_real,
                                                                          "min_root_real"),
    }
    return _checks(params, num_a, den_a)


# --------------------------------------------------------------------------------------------
# Optimisation
# --------------------------------------------------------------------------------------------


def mp_approximation(
    n_p: Sequence[float],
    *,
    num_degree: int = 2,
    den_degree: int = 1,
    cost: str = "wrapped_phase_difference",
    x_amp: WeightSpec = _DEFAULT_X_AMP,
    x_phase: WeightSpec = _DEFAULT_X_PHASE,
    omega_max: float | None = None,
    n_omega: int = 200,
    min_leading: float | None = None,
    min_damping: float | None = None,
    min_root_real: float | None = None,
    fixed: Mapping[str, float] | None = None,
    starts: int = 8,
    seed: int = 0,
    maxiter: int = 500,
    cache_dir: str | os.PathLike[str] | bool | None = None,
) -> MPApproximation:
    """MP approximation ``N_approx/D_approx`` of the RHP-zero polynomial ``n_p`` (eq. 2-17, 5-7).

    Minimises the cost (mean over ``linspace(0, omega_max, n_omega)``, module docstring) under
    E1 (Hurwitz ``N_approx``, ``D_approx``), optional minimum damping and non-causality, with
    ``scipy.optimize.minimize(method="trust-constr")`` from ``starts`` starting points.

    Parameters
    ----------
    n_p : sequence of float
        ``N_P``, descending powers of ``s``, every root in the open RHP (e.g. ``(1, -12.449088)``
        for eq. 5-8; use :func:`rhp_factor` on a plant numerator).
    num_degree, den_degree : int, optional
        Degrees of ``N_approx`` (coefficients ``n{k}`` of ``s^k``) and ``D_approx`` (monic:
        ``d{den_degree} = 1``, eq. 5-9; coefficients ``d{k}``). Default 2 and 1 (eq. 5-9).
    cost : str, optional
        ``"literal"``, ``"phase_difference"`` or ``"wrapped_phase_difference"`` (default).
    x_amp, x_phase : float, str or callable, optional
        Weights; default ``"exp(-10w)"`` and ``10`` (modified cost, eq. 5-7/5-8). Floats give the
        original constant-weight cost (eq. 5-6).
    omega_max : float, optional
        Upper end of the grid, rad/s (default ``min Re`` of the roots of ``n_p``, E2).
    n_omega : int, optional
        Grid points (default 200).
    min_leading : float, optional
        Non-causality: ``|n_{num_degree}| ≥ min_leading`` (needs ``num_degree > den_degree``).
    min_damping : float, optional
        Every root of ``N_approx`` and ``D_approx`` has damping ratio ≥ this (in [0, 1]).
    min_root_real : float, optional
        Hurwitz margin: ``Re(root) ≤ −min_root_real`` rad/s (default 1e-6).
    fixed : mapping of str to float, optional
        Coefficients held fixed, e.g. ``{"n2": -0.183}``.
    starts : int, optional
        Number of starting points (default 8), drawn deterministically from ``seed``.
    seed : int, optional
        Seed of ``numpy.random.default_rng`` for the starting points.
    maxiter : int, optional
        Iteration limit of each trust-constr run.
    cache_dir : path-like, bool or None, optional
        Cache directory; ``None`` (default) is ``$DELAYCOMP_CACHE`` or ``~/.cache/delaycomp``,
        ``False`` disables the cache. Callable weights are never cached.

    Returns
    -------
    MPApproximation
        The lowest-cost start among those whose result satisfies every constraint, checked on
        its roots.

    Raises
    ------
    ValueError
        Invalid arguments (bad degrees, unknown cost or weight, an unknown or monic coefficient
        in ``fixed``, ``n_p`` with a root not in the open RHP).
    DesignError
        No start produced a result satisfying the constraints.
    """
    params = _validated(n_p=n_p, num_degree=num_degree, den_degree=den_degree, cost=cost,
                        x_amp=x_amp, x_phase=x_phase, omega_max=omega_max, n_omega=n_omega,
                        min_leading=min_leading, min_damping=min_damping,
                        min_root_real=min_root_real, fixed=fixed, starts=starts, seed=seed,
                        maxiter=maxiter)
    cacheable = params["xa"].cacheable and params["xp"].cacheable and cache_dir is not False
    key = _cache_key(params) if params["xa"].cacheable and params["xp"].cacheable else None
    path = _cache_path(cache_dir, key) if cacheable and key else None
    raw: dict[str, Any] | None = None
    if path is not None and path.is_file():
        try:
            raw = json.loads(path.read_text())
            if raw.get("cache_key") != key:
                raise DesignError("cache key mismatch")
        except (OSError, ValueError, DesignError) as exc:
            _log.warning("ignoring unreadable MP-approximation cache entry %s: %s", path, exc)
            raw = None
    if raw is None:
        raw = _solve(params)
        raw["cache_key"] = key
        if path is not None:
            try:
                _atomic_write(path, json.dumps(raw, sort_keys=True))
            except OSError as exc:
                _log.warning("could not write MP-approximation cache entry %s: %s", path, exc)
    return _result(params, raw, key)


def _solve(params: Mapping[str, Any]) -> dict[str, Any]:
    n_p = params["n_p"]
    nd, dd = params["num_degree"], params["den_degree"]
    w = params["w"]
    xa, xp = params["xa"](w), params["xp"](w)
    cost = params["cost"]
    names = _coef_names(nd, dd)
    fixed = dict(params["fixed"])
    free = [k for k in names if k not in fixed]
    idx = {k: i for i, k in enumerate(names)}
    free_idx = np.array([idx[k] for k in free], dtype=int)
    base = np.zeros(len(names))
    for k, v in fixed.items():
        base[idx[k]] = v
    margin = params["min_root_real"]
    min_lead = params["min_leading"]
    min_damp = params["min_damping"]

    # Frequency scaling s = w0·σ: the optimiser works on x̃ = x/scale, O(1) for a good fit
    # (n_k ≈ M·w0^(dd−k)·ñ_k, d_k = w0^(dd−k)·d̃_k, M the largest |N_P(jω)| on the grid).
    w0 = params["omega_max"]
    big_m = float(np.max(np.abs(np.polyval(n_p, 1j * w))))
    scale_full = np.concatenate([[big_m * w0 ** (dd - k) for k in range(nd, -1, -1)],
                                 [w0 ** (dd - k) for k in range(dd - 1, -1, -1)]])
    scale = scale_full[free_idx]

    def split(xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        full = base.copy()
        full[free_idx] = xs * scale
        return full[: nd + 1], np.concatenate(([1.0], full[nd + 1:]))

    n_w = w.size
    memo: dict[str, Any] = {}

    def evaluate(xs: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        if memo.get("x") is not None and np.array_equal(memo["x"], xs):
            return memo["val"]
        num, den = split(xs)
        r, J = _residuals(n_p, num, den, w, xa, xp, cost, True)
        assert J is not None
        Jf = np.concatenate((J[:, : nd + 1], J[:, nd + 2:]), axis=1)[:, free_idx] * scale
        val = float(np.sum(r ** 2) / n_w)
        g = 2.0 / n_w * (Jf.T @ r)
        H = 2.0 / n_w * (Jf.T @ Jf)  # Gauss-Newton: the cost is a sum of squares
        if not (math.isfinite(val) and np.all(np.isfinite(g)) and np.all(np.isfinite(H))):
            val, g, H = 1e30, np.zeros_like(xs), np.eye(xs.size)
        memo["x"], memo["val"] = xs.copy(), (val, g, H)
        return val, g, H

    def fun(xs: np.ndarray) -> tuple[float, np.ndarray]:
        val, g, _ = evaluate(xs)
        return val, g

    def hess(xs: np.ndarray) -> np.ndarray:
        return evaluate(xs)[2]

    cons = []

    # Both root constraints ask for the same roots at the same points (their finite-difference
    # Jacobians step through the same x): compute them once per x. Same np.roots calls, so the
    # optimiser's path is unchanged.
    roots_memo: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def rhos(xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = np.ascontiguousarray(xs, dtype=float).tobytes()
        hit = roots_memo.get(key)
        if hit is None:
            if len(roots_memo) >= 256:
                roots_memo.clear()
            num, den = split(xs)
            hit = roots_memo[key] = (_reversed_roots(num, nd) * w0,
                                     _reversed_roots(den, dd) * w0)
        return hit

    def hurwitz(xs: np.ndarray) -> np.ndarray:  # E1
        rn, rd = rhos(xs)
        return np.concatenate((_root_margin_of(rn, margin, w0), _root_margin_of(rd, margin, w0)))

    if nd + dd > 0:
        cons.append(NonlinearConstraint(hurwitz, 0.0, np.inf))
    if min_damp is not None and nd + dd > 0:
        def damping(xs: np.ndarray) -> np.ndarray:
            rn, rd = rhos(xs)
            return np.concatenate((_damping_margin_of(rn, min_damp), _damping_margin_of(rd,
                                                                                   min_damp)))
        cons.append(NonlinearConstraint(damping, 0.0, np.inf))
    if min_lead is not None and f"n{nd}" not in fixed:
        j = free.index(f"n{nd}")
        sj = float(scale[j])
        lead_s = min_lead / sj
        cons.append(NonlinearConstraint(lambda xs: np.array([xs[j] ** 2 - lead_s ** 2]),
                                        0.0, np.inf,
                                        jac=lambda xs: np.eye(1, xs.size, j) * 2.0 * xs[j]))

    rng = np.random.default_rng(params["seed"])
    results = []
    for _ in range(params["starts"]):
        x0 = _start(rng, n_p, nd, dd, w0, min_lead, min_damp)[free_idx] / scale
        if x0.size == 0:
            num, den = split(x0)
            results.append((num, den, True))
            continue
        with warnings.catch_warnings():
            # trust-constr's quasi-Newton updates warn on skipped updates and singular
            # Jacobians; they are internal to the optimiser, the result is checked below.
            warnings.simplefilter("ignore")
            try:
                res = minimize(fun, x0, jac=True, hess=hess, method="trust-constr",
                               constraints=cons,
                               options={"maxiter": params["maxiter"], "gtol": _GTOL,
                                        "xtol": _XTOL, "verbose": 0})
            except (ValueError, np.linalg.LinAlgError) as exc:  # pragma: no cover - defensive
                _log.debug("trust-constr failed from %s: %s", x0, exc)
                continue
        num, den = split(np.asarray(res.x, dtype=float))
        _log.debug("trust-constr: nit %d, status %d, cost %.6g", res.nit, res.status, res.fun)
        if not _checks(params, num, den).satisfied and min_lead is None:
            num = _project_leading(params, num, den, fixed)
        results.append((num, den, bool(res.success)))
    start_costs = []
    best = None
    n_success = sum(1 for _, _, ok in results if ok)
    n_feasible = 0
    for num, den, ok in results:
        chk = _checks(params, num, den)
        val, _, _ = _cost_and_grad(n_p, num, den, w, xa, xp, cost, False)
        if not chk.satisfied or not math.isfinite(val):
            start_costs.append(math.inf)
            continue
        n_feasible += 1
        start_costs.append(val)
        if best is None or val < best[0]:
            best = (val, num, den, ok)
    if best is None:
        raise DesignError(
            f"MP approximation: none of {params['starts']} starts satisfied the constraints "
            f"(Hurwitz with margin {margin}, min_leading {min_lead}, min_damping {min_damp}) "
            "on its roots")
    _, num, den, ok = best
    return {"num": [float(c) for c in num], "den": [float(c) for c in den],
            "success": ok, "n_success": n_success, "n_feasible": n_feasible,
            "start_costs": start_costs}


def _project_leading(params: Mapping[str, Any], num: np.ndarray, den: np.ndarray,
                     fixed: Mapping[str, float]) -> np.ndarray:
    """Project a result whose only violation is a root "at infinity" on the wrong side onto
    the boundary of E1.

    At a degenerate (causal) optimum the leading numerator coefficients tend to 0 and the
    interior-point iterate may end a hair on the wrong side (|ρ̃| = |w0/r| < 1e-6 with
    Re ρ̃ > 0, a root beyond +1e6·w0). Such leading coefficients are set to exactly 0 (the
    cost changes by ~|ρ̃|). Anything else is left for the check to reject.
    """
    nd = params["num_degree"]
    w0 = params["omega_max"]
    out = num.copy()
    for i in range(nd):
        if f"n{nd - i}" in fixed:
            break
        rho = _reversed_roots(out, nd) * w0
        bad = np.isfinite(rho) & (-rho.real - (params["min_root_real"] / w0) * np.abs(rho) ** 2
                                  < 0)
        if not np.any(bad) or np.max(np.abs(rho[bad])) > 1e-6:
            break
        out[i] = 0.0
        if _checks(params, out, den).satisfied:
            return out
    return num


def _start(rng: np.random.Generator, n_p: np.ndarray, nd: int, dd: int, scale: float,
           min_lead: float | None, min_damp: float | None) -> np.ndarray:
    """A Hurwitz, DC-matched starting point (full coefficient vector without the monic d)."""
    def roots(k: int) -> list[complex]:
        out: list[complex] = []
        while len(out) < k:
            mag = scale * 10.0 ** rng.uniform(-1.0, 1.0)
            if k - len(out) >= 2 and rng.uniform() < 0.5:
                zeta = rng.uniform(max(min_damp or 0.0, 0.3), 1.0)
                re_, im_ = -zeta * mag, mag * math.sqrt(1.0 - zeta ** 2)
                out += [complex(re_, im_), complex(re_, -im_)]
            else:
                out.append(complex(-mag, 0.0))
        return out
    num_monic = np.real(np.poly(roots(nd))) if nd else np.ones(1)
    den = np.real(np.poly(roots(dd))) if dd else np.ones(1)
    target = float(np.polyval(n_p, 0.0))
    gain = target * den[-1] / num_monic[-1]  # A(0) = N_P(0)
    if min_lead is not None and abs(gain) < min_lead:
        gain = math.copysign(2.0 * min_lead, gain)
    return np.concatenate((gain * num_monic, den[1:]))


def _reversed_roots(p: np.ndarray, degree: int) -> np.ndarray:
    """Roots ρ = 1/r of the reversed polynomial, ``degree`` of them.

    A root r escaping to ∞ as the leading coefficient passes through 0 is a ρ passing smoothly
    through 0, so constraints written on ρ stay continuous across that degree drop (on r they
    would jump from −∞ to +∞). A vanished constant coefficient (r = 0) has no ρ: it is
    reported as ``nan`` and mapped to a violated constraint by the callers.
    """
    out = np.full(degree, np.nan + 0j)
    if degree == 0:
        return out
    q = np.asarray(p[::-1], dtype=float)
    if not np.all(np.isfinite(q)):
        return out
    nz = np.flatnonzero(q)
    if nz.size == 0:
        return out
    rho = np.roots(q[nz[0]:]) if q.size - nz[0] > 1 else np.zeros(0, dtype=complex)
    out[: rho.size] = rho
    return out


def _root_margin(p: np.ndarray, degree: int, margin: float, w0: float) -> np.ndarray:
    """E1 as smooth inequalities ≥ 0: Re r ≤ −margin for every root r of ``p``.

    Written on ρ̃ = w0/r (dimensionless) as −Re ρ̃ − (margin/w0)|ρ̃|² ≥ 0, which is equivalent
    (Re r = Re ρ/|ρ|²) and smooth where the leading coefficient vanishes. Sorted.
    """
    return _root_margin_of(_reversed_roots(p, degree) * w0, margin, w0)


def _root_margin_of(rho: np.ndarray, margin: float, w0: float) -> np.ndarray:
    """:func:`_root_margin` from the scaled reversed roots ρ̃ = w0/r."""
    val = -rho.real - (margin / w0) * np.abs(rho) ** 2
    return np.sort(np.where(np.isfinite(val), val, -1e6))


def _damping_margin(p: np.ndarray, degree: int, zeta: float, w0: float) -> np.ndarray:
    """ζ = −Re r/|r| ≥ zeta for every root, as −Re ρ̃ − zeta·|ρ̃| ≥ 0 (same ζ in ρ). Sorted."""
    return _damping_margin_of(_reversed_roots(p, degree) * w0, zeta)


def _damping_margin_of(rho: np.ndarray, zeta: float) -> np.ndarray:
    """:func:`_damping_margin` from the scaled reversed roots ρ̃ = w0/r."""
    val = -rho.real - zeta * np.abs(rho)
    return np.sort(np.where(np.isfinite(val), val, -1e6))


def _roots(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=float)
    if p.size <= 1 or not np.all(np.isfinite(p)):
        return np.zeros(0, dtype=complex) if np.all(np.isfinite(p)) else np.full(1, np.nan + 0j)
    r = np.roots(p).astype(complex)
    return r[np.lexsort((r.imag, r.real))]


def _min_damping(r: np.ndarray) -> float:
    if r.size == 0:
        return math.nan
    return float(np.min(-r.real / np.maximum(np.abs(r), 1e-300)))


def _checks(params: Mapping[str, Any], num: np.ndarray, den: np.ndarray) -> MPChecks:
    nd, dd = params["num_degree"], params["den_degree"]
    rn, rd = _roots(num), _roots(den)
    max_n = float(np.max(rn.real)) if rn.size else -math.inf
    max_d = float(np.max(rd.real)) if rd.size else -math.inf
    margin = params["min_root_real"]
    hur_n = bool(rn.size == 0 or max_n < 0)
    hur_d = bool(rd.size == 0 or max_d < 0)
    margin_ok = bool(max(max_n, max_d) <= -margin + _CHECK_TOL)
    lead = float(num[0])
    # weight of the s^nd term at the band edge against the largest term there
    w0 = params["omega_max"]
    terms = np.abs(num) * w0 ** np.arange(nd, -1, -1, dtype=float)
    band_ratio = float(terms[0] / np.max(terms)) if np.max(terms) > 0 else 0.0
    non_causal = bool(nd > dd and band_ratio >= _NONCAUSAL_RATIO)
    ml = params["min_leading"]
    leading_ok = bool(ml is None or abs(lead) >= ml - _CHECK_TOL)
    zn, zd = _min_damping(rn), _min_damping(rd)
    md = params["min_damping"]
    damping_ok = bool(md is None or all(math.isnan(z) or z >= md - _CHECK_TOL for z in (zn, zd)))
    dc_target = float(np.polyval(params["n_p"], 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        dc_value = float(num[-1] / den[-1])
    dc_error = (dc_value - dc_target) / abs(dc_target) if dc_target != 0 else math.nan
    return MPChecks(
        hurwitz_num=hur_n, hurwitz_den=hur_d, max_real_num=max_n, max_real_den=max_d,
        margin_ok=margin_ok, leading=lead, leading_band_ratio=band_ratio,
        non_causal=non_causal, leading_ok=leading_ok,
        min_damping_num=zn, min_damping_den=zd, damping_ok=damping_ok, dc_value=dc_value,
        dc_target=dc_target, dc_error=float(dc_error),
        satisfied=bool(hur_n and hur_d and margin_ok and leading_ok and damping_ok
                       and np.all(np.isfinite(num)) and np.all(np.isfinite(den))))


def _result(params: Mapping[str, Any], raw: Mapping[str, Any], key: str | None
            ) -> MPApproximation:
    num = np.asarray(raw["num"], dtype=float)
    den = np.asarray(raw["den"], dtype=float)
    if num.size != params["num_degree"] + 1 or den.size != params["den_degree"] + 1:
        raise DesignError("MP-approximation result has the wrong degrees")
    w = params["w"]
    val, _, _ = _cost_and_grad(params["n_p"], num, den, w, params["xa"](w), params["xp"](w),
                               params["cost"], False)
    chk = _checks(params, num, den)  # never assume: re-checked on the roots, also from cache
    return MPApproximation(
        n_p=tuple(float(c) for c in params["n_p"]),
        num=tuple(float(c) for c in num), den=tuple(float(c) for c in den),
        cost=val, cost_name=params["cost"], x_amp=params["xa"].text, x_phase=params["xp"].text,
        omega_max=params["omega_max"], n_omega=params["n_omega"],
        num_roots=tuple(complex(r) for r in _roots(num)),
        den_roots=tuple(complex(r) for r in _roots(den)),
        checks=chk, min_leading=params["min_leading"], min_damping=params["min_damping"],
        min_root_real=params["min_root_real"], fixed=params["fixed"],
        n_starts=params["starts"], n_success=int(raw["n_success"]),
        n_feasible=int(raw["n_feasible"]), success=bool(raw["success"]),
        start_costs=tuple(float(c) for c in raw["start_costs"]), cache_key=key)


# --------------------------------------------------------------------------------------------
# Validation, cache, helpers
# --------------------------------------------------------------------------------------------


def _coef_names(nd: int, dd: int) -> list[str]:
    """Parameter order: n{nd} … n0, d{dd−1} … d0 (d{dd} = 1 is not a parameter)."""
    return [f"n{k}" for k in range(nd, -1, -1)] + [f"d{k}" for k in range(dd - 1, -1, -1)]


def _int(value: Any, name: str, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    return int(value)


def _opt_nonneg(value: Any, name: str, hi: float = math.inf) -> float | None:
    if value is None:
        return None
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v <= hi):
        raise ValueError(f"{name} must be a finite number in [0, {hi:g}], got {value!r}")
    return v


def _validated(**kw: Any) -> dict[str, Any]:
    n_p = _poly(kw["n_p"], "n_p")
    if n_p.size < 2:
        raise ValueError("n_p must have at least one root (degree >= 1)")
    z = np.roots(n_p)
    if np.any(z.real <= 0):
        raise ValueError(f"every root of n_p must be in the open right half plane, got {z}")
    nd = _int(kw["num_degree"], "num_degree", 0)
    dd = _int(kw["den_degree"], "den_degree", 0)
    cost = _check_cost(kw["cost"])
    w, omega_max = _grid(n_p, kw["omega_max"], kw["n_omega"])
    min_leading = _opt_nonneg(kw["min_leading"], "min_leading")
    if min_leading is not None and nd <= dd:
        raise ValueError("min_leading (non-causality) needs num_degree > den_degree")
    min_damping = _opt_nonneg(kw["min_damping"], "min_damping", 1.0)
    mrr = kw["min_root_real"]
    min_root_real = 1e-6 if mrr is None else _opt_nonneg(mrr, "min_root_real")
    names = _coef_names(nd, dd)
    fixed_in = dict(kw["fixed"] or {})
    fixed: list[tuple[str, float]] = []
    for k, v in fixed_in.items():
        if k == f"d{dd}":
            raise ValueError(f"{k} is fixed to 1 (D_approx is monic, eq. 5-9)")
        if k not in names:
            raise ValueError(f"unknown coefficient {k!r} in fixed; expected one of {names}")
        fv = float(v)
        if not math.isfinite(fv):
            raise ValueError(f"fixed[{k!r}] must be finite, got {v!r}")
        fixed.append((k, fv))
    fixed.sort(key=lambda kv: names.index(kv[0]))
    return {
        "n_p": n_p, "num_degree": nd, "den_degree": dd, "cost": cost, "w": w,
        "omega_max": omega_max, "n_omega": int(kw["n_omega"]),
        "xa": _parse_weight(kw["x_amp"], "x_amp"), "xp": _parse_weight(kw["x_phase"], "x_phase"),
        "min_leading": min_leading, "min_damping": min_damping, "min_root_real": min_root_real,
        "fixed": tuple(fixed), "starts": _int(kw["starts"], "starts", 1),
        "seed": _int(kw["seed"], "seed", 0), "maxiter": _int(kw["maxiter"], "maxiter", 1),
    }


def _cache_key(params: Mapping[str, Any]) -> str:
    def h(x: float | None) -> str | None:
        return None if x is None else float(x).hex()  # exact
    canon = {
        "n_p": [h(c) for c in params["n_p"]], "num_degree": params["num_degree"],
        "den_degree": params["den_degree"], "cost": params["cost"],
        "x_amp": [params["xa"].kind, h(params["xa"].a)],
        "x_phase": [params["xp"].kind, h(params["xp"].a)],
        "omega_max": h(params["omega_max"]), "n_omega": params["n_omega"],
        "min_leading": h(params["min_leading"]), "min_damping": h(params["min_damping"]),
        "min_root_real": h(params["min_root_real"]),
        "fixed": [[k, h(v)] for k, v in params["fixed"]], "starts": params["starts"],
        "seed": params["seed"], "maxiter": params["maxiter"],
        "_algorithm": _ALGORITHM_VERSION, "_scipy": scipy.__version__,
        "_numpy": np.__version__,
    }
    return hashlib.sha256(json.dumps(canon, sort_keys=True).encode()).hexdigest()


def _cache_path(cache_dir: str | os.PathLike[str] | bool | None, key: str) -> Path:
    from .cache import cache_root

    return cache_root(cache_dir) / f"mp_approx_{key}.json"


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _poly(values: Sequence[float], name: str) -> np.ndarray:
    try:
        p = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a sequence of real numbers, got {values!r}") from exc
    if p.ndim != 1 or p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be a non-empty 1-D sequence of finite numbers, got "
                         f"{values!r}")
    nz = np.flatnonzero(p)
    if nz.size == 0:
        raise ValueError(f"{name} is the zero polynomial")
    return p[nz[0]:]


def _poly_str(p: Sequence[float]) -> str:
    deg = len(p) - 1
    parts = []
    for i, c in enumerate(p):
        k = deg - i
        if c == 0 and deg > 0:
            continue
        mono = "" if k == 0 else ("s" if k == 1 else f"s^{k}")
        coef = f"{abs(c):.6g}"
        if mono and coef == "1":
            coef = ""
        sign = "-" if c < 0 else "+"
        parts.append((sign, f"{coef}{mono}" if coef else mono))
    if not parts:
        return "0"
    first_sign, first = parts[0]
    out = ("-" if first_sign == "-" else "") + first
    for sign, term in parts[1:]:
        out += f" {sign} {term}"
    return out


def _roots_str(rs: tuple[complex, ...]) -> str:
    if not rs:
        return "(none)"
    return ", ".join(f"{r.real:.6g}" if r.imag == 0 else f"{r.real:.6g}{r.imag:+.6g}j"
                     for r in rs)
