"""Polynomial coefficients as every design and block takes them, validated in one place."""

from __future__ import annotations

from typing import Any

import numpy as np

from delaycomp.errors import DesignInputError

__all__ = ["as_polynomial", "companion_form"]

_NUMBER = (int, float, np.integer, np.floating)


def as_polynomial(values: Any, name: str) -> np.ndarray:
    """Coefficients in descending powers of s, checked: numbers, finite, not all zero.

    Parameters
    ----------
    values : number, sequence of numbers or 1-D ndarray
        ``[1, 2]`` is s + 2; a lone number is a constant polynomial.
    name : str
        What the coefficients are, for the error messages (``plant.den``, ``q_num``).

    Returns
    -------
    ndarray of float
        The coefficients with leading zeros removed.

    Raises
    ------
    ValueError
        Not a list of numbers, empty, a coefficient not a finite number, or all zeros; the
        message names ``name`` (and the index) and the value found.

    Examples
    --------
    >>> as_polynomial([0, 1, 2], "den")
    array([1., 2.])
    """
    if isinstance(values, _NUMBER) and not isinstance(values, bool | np.bool_):
        values = [values]
    if isinstance(values, np.ndarray) and values.ndim == 1:
        values = values.tolist()
    if not isinstance(values, list | tuple):
        raise DesignInputError(f"{name} must be a list of coefficients in descending powers of s "
                               f"(e.g. [1, 2] for s + 2), found {values!r}")
    if len(values) == 0:
        raise DesignInputError(f"{name} is empty; expected at least one coefficient")
    out = []
    for i, c in enumerate(values):
        if isinstance(c, bool | np.bool_) or not isinstance(c, _NUMBER):
            raise DesignInputError(f"{name}[{i}] must be a number, found {c!r}")
        if not np.isfinite(c):
            raise DesignInputError(f"{name}[{i}] must be finite, found {c!r}")
        out.append(float(c))
    arr = np.trim_zeros(np.asarray(out), "f")
    if arr.size == 0:
        raise DesignInputError(f"{name} is all zeros, found {list(values)!r}")
    return arr


def companion_form(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Controller-canonical realisation ``(A, B, C, D)`` of a proper SISO ``num/den``.

    scipy's ``tf2ss`` companion form without its heuristic (it drops leading numerator
    coefficients ``|c| <= 1e-14·|den[0]|`` with a ``BadCoefficients`` warning): the
    coefficients are used as given. A static gain has no state (``A`` is 0 × 0). Overflow is
    not checked here (the callers say what a non-finite realisation means for them).

    Parameters
    ----------
    num, den : sequence of float
        Descending powers of s, leading zeros allowed; ``len(num) <= len(den)`` after
        trimming them, ``den`` not all zero.

    Returns
    -------
    A, B, C, D : ndarray
        ``(n, n)``, ``(n, 1)``, ``(1, n)``, ``(1, 1)`` with ``n`` the degree of ``den``.

    Raises
    ------
    DesignInputError
        Improper, or a zero denominator.

    Examples
    --------
    >>> A, B, C, D = companion_form([1.0], [1.0, 3.0, 2.0])      # 1/(s² + 3s + 2)
    >>> A.tolist(), B.tolist(), C.tolist(), D.tolist()
    ([[-3.0, -2.0], [1.0, 0.0]], [[1.0], [0.0]], [[0.0, 1.0]], [[0.0]])
    """
    given = f"num {list(num)} / den {list(den)}"
    num = np.trim_zeros(np.asarray(num, float), "f")
    den = np.trim_zeros(np.asarray(den, float), "f")
    n = den.size - 1
    if num.size == 0:
        num = np.zeros(1)
    if n < 0 or num.size > den.size:
        raise DesignInputError(f"{given}: expected a proper transfer function with a nonzero "
                               "denominator")
    with np.errstate(over="ignore", invalid="ignore"):
        num = np.concatenate([np.zeros(den.size - num.size), num]) / den[0]
        den = den / den[0]
        D = num[:1].reshape(1, 1)
        C = (num[1:] - num[0] * den[1:]).reshape(1, n)
    A = np.zeros((n, n))
    if n:
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
    return A, np.eye(n, 1), C, D
