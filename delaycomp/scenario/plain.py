"""A scenario given as a Python mapping: python-control systems and numpy values turned into the
plain data a YAML file would give, so that one validation serves both.

* ``control.TransferFunction`` (SISO) → ``{type: tf, num, den}``; ``control.StateSpace``
  (SISO) → ``{type: ss, A, B, C, D}`` (a static gain: ``{type: tf, num: [k], den: [1]}``).
* A **discrete** system (``dt > 0``) becomes its exact Tustin-equivalent continuous model with
  ``discretization: tustin`` and ``sample_time: dt``: the loop's Tustin step maps it back onto
  the given discrete system, which runs every ``dt`` s. Its ``dt`` must be the case's
  ``time.dt`` or a whole multiple of it. Analysis and design that need a continuous model (the
  loop margins, a DOB's MP approximation) use that equivalent.
* A number in a delay slot (``delay``, ``output_delay``) is a constant delay
  ``{type: constant, tau: ...}``.
* numpy scalars become Python numbers, arrays nested lists, tuples lists.
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from ..errors import ScenarioError
from .describe import describe_value
from .strict_yaml import dotted

__all__ = ["DICT_FILE", "DiscreteSystem", "check_discrete", "plain_data"]

#: What error messages show in place of a file (and line) for a scenario given as a mapping.
DICT_FILE = "<dict>"

#: Where a delay slot may sit in a scenario mapping (``None`` matches any case name).
_DELAY_SLOTS = ("delay", "output_delay")

#: A discrete system met in the mapping: its key path and sample time, s.
DiscreteSystem = tuple[tuple[str, ...], float]


def _fail(message: str, path: tuple[str, ...]) -> ScenarioError:
    return ScenarioError(message, file=DICT_FILE, key=dotted(path) or None)


def _is_delay_slot(path: tuple[str, ...]) -> bool:
    # delay, cases.<c>.delay, fast.delay, fast.cases.<c>.delay
    rest = path[1:] if path[:1] == ("fast",) else path
    if len(rest) == 3 and rest[0] == "cases":
        rest = rest[2:]
    return len(rest) == 1 and rest[0] in _DELAY_SLOTS


#: Deepest nesting of a scenario mapping (a scenario nests a handful of levels; Python's
#: recursion limit is 1000).
MAX_DEPTH = 100


def plain_data(value: Any, path: tuple[str, ...] = (),
               discrete: list[DiscreteSystem] | None = None,
               _parents: tuple[int, ...] = ()) -> Any:
    """The plain YAML-like tree of a scenario mapping (a new tree; ``value`` is not changed).

    Parameters
    ----------
    value : object
        The scenario mapping, or any value inside it.
    path : tuple of str
        Key path of ``value`` in the scenario.
    discrete : list, optional
        Receives ``(key path, dt)`` of every discrete system converted, for
        :func:`check_discrete`.

    Returns
    -------
    object
        Strings, numbers, booleans, None, lists and mappings with string keys.

    Raises
    ------
    ScenarioError
        A non-string key, a MIMO system, a discrete system without a sample time or one with
        a pole at z = −1, or an object that is no scenario data; the file is ``<dict>``.
    """
    if discrete is None:
        discrete = []
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        value = int(value)
    elif isinstance(value, float | np.floating):
        value = float(value)
    if isinstance(value, int | float):
        if _is_delay_slot(path):  # a float is a constant delay, s
            return {"type": "constant", "tau": value}
        return value
    if isinstance(value, np.ndarray):
        return plain_data(value.tolist(), path, discrete, _parents)
    if isinstance(value, dict | list | tuple):
        if id(value) in _parents:
            raise _fail("expected plain data, found a mapping or list that contains itself",
                        path)
        if len(_parents) >= MAX_DEPTH:
            raise _fail(f"expected plain data nested at most {MAX_DEPTH} levels deep", path)
        inner = (*_parents, id(value))
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise _fail(f"a mapping key must be a string, found {describe_value(k)}", path)
            out[k] = plain_data(v, (*path, k), discrete, inner)
        return out
    if isinstance(value, list | tuple):
        return [plain_data(v, (*path, str(i)), discrete, inner) for i, v in enumerate(value)]
    spec = _lti_spec(value, path, discrete)
    if spec is not None:
        return spec
    raise _fail(f"expected plain data (a string, number, boolean, None, list, mapping, or a "
                f"python-control TransferFunction or StateSpace), found a "
                f"{type(value).__module__}.{type(value).__qualname__}", path)


def _lti_spec(value: Any, path: tuple[str, ...], discrete: list[DiscreteSystem]) -> Any:
    control = sys.modules.get("control")  # not imported: the value cannot be one of its systems
    if control is None or not isinstance(value, control.TransferFunction | control.StateSpace):
        return None
    kind = "TransferFunction" if isinstance(value, control.TransferFunction) else "StateSpace"
    if value.ninputs != 1 or value.noutputs != 1:
        raise _fail(f"expected a SISO {kind}, found one with {value.ninputs} inputs and "
                    f"{value.noutputs} outputs", path)
    dt = value.dt
    if dt is True:
        raise _fail(f"a discrete {kind} with an unspecified sample time (dt=True); expected "
                    "dt in s (the case's time.dt or a whole multiple of it)", path)
    is_discrete = dt is not None and dt is not False and float(dt) > 0
    if kind == "TransferFunction":
        num = np.trim_zeros(np.asarray(value.num[0][0], float), "f")
        den = np.trim_zeros(np.asarray(value.den[0][0], float), "f")
        num = num if num.size else np.zeros(1)
        if is_discrete:
            num, den = _tustin_inverse_tf(num, den, float(dt), path)
        spec: dict[str, Any] = {"type": "tf", "num": num.tolist(), "den": den.tolist()}
    else:
        A, B, C, D = (np.asarray(m, float) for m in (value.A, value.B, value.C, value.D))
        n = A.shape[0]
        if is_discrete and n:
            A, B, C, D = _tustin_inverse_ss(A, B, C, D, float(dt), path)
        if n:
            spec = {"type": "ss", "A": A.tolist(), "B": B.reshape(n, 1).tolist(),
                    "C": C.reshape(1, n).tolist(), "D": D.reshape(1, 1).tolist()}
        else:  # a static gain: ss would need 0×0 matrices
            spec = {"type": "tf", "num": [float(D.ravel()[0])], "den": [1.0]}
    if is_discrete:
        spec.update(discretization="tustin", sample_time=float(dt))
        discrete.append((path, float(dt)))
    return spec


def _no_pole_at_minus_one(value: float, path: tuple[str, ...]) -> None:
    if abs(value) < 1e-12:
        raise _fail("a discrete system with a pole at z = -1 has no continuous (Tustin) "
                    "equivalent; expected a discrete system without a pole at z = -1, or a "
                    "continuous one", path)


def _tustin_inverse_tf(num: np.ndarray, den: np.ndarray, dt: float,
                       path: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    # z = (2 + s·dt)/(2 − s·dt): multiply through by (2 − s·dt)^n, n the higher degree
    n = max(num.size, den.size) - 1
    scale = float(np.max(np.abs(den)))
    _no_pole_at_minus_one(float(np.polyval(den, -1.0)) / scale, path)

    def substitute(p: np.ndarray) -> np.ndarray:
        out = np.zeros(n + 1)
        deg = p.size - 1
        for i, c in enumerate(p):  # c·z^k, k = deg − i
            k = deg - i
            out = np.polyadd(out, c * np.polymul(_power([dt, 2.0], k),
                                                 _power([-dt, 2.0], n - k)))
        return out

    s_num, s_den = substitute(num), substitute(den)
    lead = s_den[0]
    return np.trim_zeros(s_num / lead, "f") if np.any(s_num) else np.zeros(1), s_den / lead


def _power(p: list[float], k: int) -> np.ndarray:
    out: np.ndarray = np.ones(1)
    for _ in range(k):
        out = np.polymul(out, p)
    return out


def _tustin_inverse_ss(A, B, C, D, dt: float, path: tuple[str, ...]):
    # the inverse of scipy's cont2discrete(method="bilinear"), h = dt/2:
    # Ad = (I − hA)⁻¹(I + hA), Bd = (I − hA)⁻¹·dt·B, Cd = C(I − hA)⁻¹, Dd = D + C·Bd/2
    n = A.shape[0]
    eye = np.eye(n)
    h = dt / 2.0
    plus = A + eye
    _no_pole_at_minus_one(float(np.min(np.abs(np.linalg.eigvals(A) + 1.0))), path)
    Ac = np.linalg.solve(plus.T, (A - eye).T).T / h
    M = eye - h * Ac
    Bc = M @ B.reshape(n, 1) / dt
    Cc = C.reshape(1, n) @ M
    Dc = D.reshape(1, 1) - 0.5 * Cc @ B.reshape(n, 1)
    return Ac, Bc, Cc, Dc


def _still_discrete(raw: dict, path: tuple[str, ...], dt: float) -> bool:
    """The system converted at ``path`` is still there, sampled at ``dt``."""
    node: Any = raw
    for k in path:
        if not isinstance(node, dict) or k not in node:
            return False
        node = node[k]
    return isinstance(node, dict) and node.get("sample_time") == dt


def _dt_of(raw: dict, case: str | None, fast: bool) -> Any:
    """The loop's time.dt of ``case`` (None: the top level), by the merge order
    top < fast < case < fast.cases."""
    def get(*keys: str) -> Any:
        node: Any = raw
        for k in keys:
            if not isinstance(node, dict) or k not in node:
                return None
            node = node[k]
        return node

    layers: list[tuple[str, ...]] = [("time", "dt")]
    if fast:
        layers.append(("fast", "time", "dt"))
    if case is not None:
        layers.append(("cases", case, "time", "dt"))
        if fast:
            layers.append(("fast", "cases", case, "time", "dt"))
    found = None
    for keys in layers:
        v = get(*keys)
        if v is not None:
            found = v
    return found


def check_discrete(raw: dict, discrete: list[DiscreteSystem], *, fast: bool,
                   merged: bool = False) -> None:
    """Every discrete system's ``dt`` is the loop's ``time.dt`` (or a whole multiple of it) in
    every case that uses it.

    Parameters
    ----------
    raw : dict
        The plain scenario mapping.
    discrete : list
        ``(key path, dt)`` of the systems :func:`plain_data` converted.
    fast : bool
        The ``fast:`` overrides apply.
    merged : bool
        ``raw`` already has the ``fast:`` section (when ``fast``) and the ``--set`` overrides
        merged in, so that a ``--set time.dt=…`` is checked too; a system an override replaced
        is left to its own validation.

    Raises
    ------
    ScenarioError
        At the system's key path, naming both sample times and the case.
    """
    cases = raw.get("cases") if isinstance(raw.get("cases"), dict) else None
    for path, dt in discrete:
        if path[:1] == ("fast",) and not fast:
            continue  # not used
        path_in = path[1:] if path[:1] == ("fast",) else path
        if merged and not _still_discrete(raw, path_in, dt):
            continue
        if path_in[:1] == ("cases",) and len(path_in) > 1:
            users: list[str | None] = [path_in[1]]
        elif cases:
            # the cases that take this top-level value (not those that set the key themselves)
            users = [c for c, over in cases.items()
                     if not (isinstance(over, dict) and path_in[0] in over)]
        else:
            users = [None]
        for case in users:
            loop_dt = _dt_of(raw, case, fast and not merged)
            if isinstance(loop_dt, bool) or not isinstance(loop_dt, int | float) \
                    or not math.isfinite(loop_dt) or loop_dt <= 0:
                continue  # the time section's own validation reports it
            k = round(dt / loop_dt)
            if k >= 1 and abs(k * loop_dt - dt) <= 1e-9 * max(dt, 1.0):
                continue
            where = f" in case {case!r}" if case is not None else ""
            raise _fail(f"a discrete system with dt = {dt:g} s, but the loop's time.dt = "
                        f"{loop_dt:g} s{where}; expected a continuous system, or a discrete one "
                        "sampled at time.dt (or a whole multiple of it)", path)
