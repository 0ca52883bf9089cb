"""Controller order reduction by residualising fast poles (singular perturbation, DC-matched).

For the H∞ controller's poles far above any sampling rate; check the loop's margins with
:func:`compare_margins` before trusting a reduction.

Method: docs/methods/hinf.md (order reduction)
"""

from __future__ import annotations

import dataclasses
import logging
import math
import warnings
from typing import Any

import control
import numpy as np
import scipy.linalg
import slycot

from delaycomp.errors import DesignError
from delaycomp.results import Margins

__all__ = [
    "MarginComparison",
    "ReductionResult",
    "compare_margins",
    "controller_loop_margins",
    "residualize_fast_poles",
]

_log = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True, eq=False)
class ReductionResult:
    """Result of :func:`residualize_fast_poles`.

    Attributes
    ----------
    reduced : control.StateSpace
        Reduced system (continuous), realised in (block-diagonal) real Schur coordinates.
    removed_poles : numpy.ndarray
        Poles removed (``|p| > w_max``), rad/s, sorted by modulus.
    kept_poles : numpy.ndarray
        Poles kept (``|p| ≤ w_max``), rad/s, sorted by modulus.
    full_order, reduced_order : int
        Number of states before and after.
    w_max : float
        Threshold on the pole modulus, rad/s.
    dc_gain_full, dc_gain_reduced : numpy.ndarray
        ``G(0)`` before and after (equal up to rounding; ``inf`` entries if ``G`` has a pole at
        0), shape (outputs, inputs).
    coupling_norm : float
        ``‖X‖₂`` of the Sylvester decoupling; large values (≫ 1e3) mean the slow and fast
        spectra are not well separated at ``w_max`` and the reduced model is less reliable.
    """

    reduced: control.StateSpace
    removed_poles: np.ndarray
    kept_poles: np.ndarray
    full_order: int
    reduced_order: int
    w_max: float
    dc_gain_full: np.ndarray
    dc_gain_reduced: np.ndarray
    coupling_norm: float

    @property
    def removed(self) -> np.ndarray:
        """Alias of :attr:`removed_poles` (used by ``delaycomp.blocks.lti``)."""
        return self.removed_poles

    @property
    def n_removed(self) -> int:
        """Number of states removed."""
        return self.full_order - self.reduced_order


@dataclasses.dataclass(frozen=True)
class MarginComparison:
    """Margins of the loop with the full and with the reduced controller.

    Attributes
    ----------
    full, reduced : Margins
    """

    full: Margins
    reduced: Margins

    @property
    def delta_gm_db(self) -> float:
        """``reduced.gm_db − full.gm_db``, dB."""
        return self.reduced.gm_db - self.full.gm_db

    @property
    def delta_pm_deg(self) -> float:
        """``reduced.pm_deg − full.pm_deg``, degrees."""
        return self.reduced.pm_deg - self.full.pm_deg

    def summary(self) -> str:
        """One line per loop, for logs and reports."""
        def line(name: str, m: Margins) -> str:
            return (f"{name}: GM {m.gm_db:.2f} dB @ {m.wpc:.4g} rad/s, PM {m.pm_deg:.2f}° @ "
                    f"{m.wgc:.4g} rad/s, {'stable' if m.stable else 'UNSTABLE'}")
        return line("full", self.full) + "\n" + line("reduced", self.reduced)


def residualize_fast_poles(sys: control.StateSpace, w_max: float) -> ReductionResult:
    """Remove the poles with ``|p| > w_max`` by DC-matched singular-perturbation residualisation.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system (any number of inputs/outputs).
    w_max : float
        Pole-modulus threshold in rad/s (> 0): poles with ``|p| > w_max`` are residualised.
        A pole with ``|p|`` equal to ``w_max`` within rounding is refused (ambiguous).

    Returns
    -------
    ReductionResult
        Always — also when nothing is removed (``removed_poles`` empty, ``reduced`` is ``sys``).

    Raises
    ------
    TypeError
        ``sys`` is not a :class:`control.StateSpace`.
    DesignError
        ``sys`` is discrete-time, ``w_max`` is invalid, or the decomposition fails.
    """
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if sys.dt not in (0, None):
        raise DesignError(f"residualize_fast_poles needs a continuous-time system (dt = {sys.dt})")
    if isinstance(w_max, bool) or not isinstance(w_max, (int, float, np.floating, np.integer)) \
            or not (math.isfinite(float(w_max)) and float(w_max) > 0):
        raise DesignError(f"w_max must be a finite frequency > 0 rad/s, got {w_max!r}")
    w_max = float(w_max)
    A, B, C, D = (np.array(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if n == 0:
        return ReductionResult(sys, np.zeros(0, complex), np.zeros(0, complex), 0, 0, w_max,
                               D.copy(), D.copy(), 0.0)

    # 1. diagonal state scaling of [A B; C 0] (K(s) unchanged; SB10AD output has ‖A‖ ≈ 5e7).
    _, A, B, C, _ = slycot.tb01id(n, B.shape[1], C.shape[0], 0.0, A, B, C, job="A")

    # 2. ordered real Schur form, slow block first (orthogonal Z: no conditioning loss).
    T, Z, k = scipy.linalg.schur(A, output="real",
                                 sort=lambda re, im: math.hypot(re, im) <= w_max)
    Bz, Cz = Z.T @ B, C @ Z
    poles = np.linalg.eigvals(T)
    slow = np.abs(poles) <= w_max
    kept = _sorted_by_modulus(poles[slow])
    removed = _sorted_by_modulus(poles[~slow])
    if k != kept.size:  # a pole sits on |p| = w_max within rounding: refuse to guess
        raise DesignError(f"pole(s) at |p| ≈ w_max = {w_max:g} rad/s; choose w_max between poles")
    if k == n:
        dc = _dc_gain(A, B, C, D)
        return ReductionResult(sys, removed, kept, n, n, w_max, dc, dc, 0.0)

    # 3. block-diagonalise: A11 X − X A22 = −A12, x = Z [I X; 0 I] x̃.
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    if k:
        X = scipy.linalg.solve_sylvester(T11, -T22, -T12)
        B1 = Bz[:k] - X @ Bz[k:]
        C2 = Cz[:, :k] @ X + Cz[:, k:]
    else:
        X = np.zeros((0, n))
        B1 = Bz[:0]
        C2 = Cz
    C1, B2 = Cz[:, :k], Bz[k:]
    coupling = float(np.linalg.norm(X, 2)) if X.size else 0.0

    # 4. residualise the fast block: ẋ2 = 0 ⇒ x2 = −A22⁻¹ B2 u (DC-matched).
    Dr = D - C2 @ np.linalg.solve(T22, B2)
    reduced = control.ss(T11, B1, C1, Dr)
    dc_full = _dc_gain(A, B, C, D)
    dc_red = _dc_gain(T11, B1, C1, Dr)
    _log.info("residualised %d pole(s) with |p| > %g rad/s: %s", n - k, w_max, removed)
    return ReductionResult(reduced, removed, kept, n, k, w_max, dc_full, dc_red, coupling)


def controller_loop_margins(plant: Any, controller: Any) -> Margins:
    """Margins of ``L = plant · controller`` (negative feedback), every crossing included, with
    the largest real part of the closed-loop poles.

    Parameters
    ----------
    plant, controller : control.LTI
        Continuous SISO systems (``TransferFunction`` or ``StateSpace``).

    Returns
    -------
    Margins
        :func:`delaycomp.analysis.loop_margins` of the series loop.
    """
    from ..analysis.margins import loop_margins

    L = control.series(control.ss(controller), control.ss(plant))
    if L.dt not in (0, None) or L.ninputs != 1 or L.noutputs != 1:
        raise DesignError("controller_loop_margins needs continuous SISO plant and controller")
    return loop_margins(L)


def compare_margins(plant: Any, full: Any, reduced: Any) -> MarginComparison:
    """Margins of the loop with the full and the reduced controller.

    Parameters
    ----------
    plant : control.LTI
        The real plant (continuous SISO).
    full, reduced : control.LTI or ReductionResult
        Controllers; a :class:`ReductionResult` stands for its ``reduced`` system.

    Returns
    -------
    MarginComparison
    """
    if isinstance(full, ReductionResult):
        full = full.reduced
    if isinstance(reduced, ReductionResult):
        reduced = reduced.reduced
    return MarginComparison(controller_loop_margins(plant, full),
                            controller_loop_margins(plant, reduced))


def _sorted_by_modulus(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=complex)
    out = p[np.lexsort((p.imag, np.abs(p)))]
    out.setflags(write=False)
    return out


def _dc_gain(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    if A.shape[0] == 0:
        return D.copy()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", category=scipy.linalg.LinAlgWarning)
            return D - C @ scipy.linalg.solve(A, B)
    except (np.linalg.LinAlgError, scipy.linalg.LinAlgWarning):
        return np.full(D.shape, np.inf)
