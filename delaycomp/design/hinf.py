"""H∞ mixed-sensitivity synthesis of the loop controller (thesis ch. 5.2.2, eqs. 5-2 … 5-5).

SLICOT ``SB10AD`` on a hand-built generalised plant (the improper W_T realised through the
plant), γ bisected and backed off, run in a child process with a timeout and cached on disk.

Method: docs/methods/hinf.md
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
import os
import pickle
import subprocess
import sys
import tempfile
import traceback
import types
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import control
import numpy as np
import slycot
import yaml
from slycot.exceptions import SlycotError

from delaycomp.atomic_files import atomic_path, atomic_write_text
from delaycomp.design.plants import TOWER_TRAINER_60_DEN, TOWER_TRAINER_60_NUM
from delaycomp.design.polynomials import as_polynomial, companion_form
from delaycomp.errors import DesignError, DesignInputError

__all__ = [
    "TOWER_TRAINER_DEFAULTS",
    "HinfDesign",
    "design_key",
    "design_mixsyn",
    "export_npz",
    "export_yaml",
    "generalized_plant",
    "load_npz",
    "tower_trainer_design",
]

_log = logging.getLogger(__name__)

#: Bump when the synthesis algorithm changes, so stale cache entries are not reused.
_ALGORITHM_VERSION = 1

#: Thesis eq. 5-1 (plant) and eq. 5-5 (weights), the defaults of :func:`tower_trainer_design`.
TOWER_TRAINER_DEFAULTS: Mapping[str, Any] = types.MappingProxyType(
    {
        # eq. 5-1: elevator angle [rad] → altitude; one RHP zero at ≈ +12.449 rad/s, integrator.
        "plant_num": TOWER_TRAINER_60_NUM,
        "plant_den": TOWER_TRAINER_60_DEN,
        # eq. 5-5: W_S, strictly proper, poles ≈ −1000.16, −1.84, −1.0e-6 rad/s.
        "ws_num": (1.0, 1.84, 0.846),
        "ws_den": (0.001, 1.002, 1.84, 1.84e-06),
    }
)


# --------------------------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class HinfDesign:
    """Result of :func:`design_mixsyn`.

    Equality is identity (``eq=False``): the fields hold numpy arrays; compare
    ``controller.A`` etc. explicitly.

    Attributes
    ----------
    controller : control.StateSpace
        Continuous-time controller ``K`` (input ``e = r − y``, output ``u``; negative feedback is
        inside ``e``). Order = plant order + W_S order + 1. The realisation is ``SB10AD``'s
        output after a diagonal state scaling (SLICOT ``TB01ID``), which leaves the transfer
        function unchanged and reduces ``‖A‖`` by orders of magnitude. ``K`` has a pole at
        ≈ −1e-6 rad/s (W_S's slow pole: integral-like action), poles at the plant's stable zeros
        and zeros at the plant's stable poles (mixed sensitivity cancels them, including the
        lightly damped phugoid at ≈ −0.054 ± 0.58j rad/s), and zeros at ≈ −1e-4 and −1e-3 rad/s
        that nearly cancel the closed-loop poles at −shift and wt_pole.
    gamma_opt : float
        Smallest γ found by bisection (to relative ``gamma_tol``) for which ``SB10AD`` succeeds
        and the controller stabilises both the design model and the real plant.
    gamma : float
        γ actually used: ``gamma_opt · (1 + backoff)``.
    backoff : float
        Relative back-off from ``gamma_opt`` (dimensionless).
    eps_u : float
        Constant control weight, ``z3 = eps_u · u``.
    shift : float
        Shift of the design model's integrator(s) ``s → s + shift``, in rad/s.
    wt_gain : float
        Gain ``k`` of ``W_T = k · s · s/(s − wt_pole)``.
    wt_pole : float
        Pole of ``W_T``, in rad/s (negative; eq. 5-5 prints ``+0.001``, taken as a typo).
    closed_loop_poles : numpy.ndarray
        Poles of the loop ``P_n`` with ``K`` (real plant, true integrator), rad/s, sorted by
        real part. Includes slow poles at ≈ −shift and ≈ wt_pole, nearly cancelled by zeros of
        ``K``.
    design_closed_loop_poles : numpy.ndarray
        Poles of the loop design model (shifted integrator) with ``K``, rad/s.
    stable : bool
        Both loops (real plant and design model) have every pole in the open left half-plane.
        :func:`design_mixsyn` raises rather than return an unstable design, so it is ``False``
        only for a file edited by hand.
    plant_num, plant_den, ws_num, ws_den : tuple of float
        The inputs (descending powers of ``s``), as given.
    gamma_tol : float
        Relative tolerance of the γ bisection.
    cache_key : str
        sha256 of every input; names the cache file.
    """

    controller: control.StateSpace
    gamma_opt: float
    gamma: float
    backoff: float
    eps_u: float
    shift: float
    wt_gain: float
    wt_pole: float
    closed_loop_poles: np.ndarray
    design_closed_loop_poles: np.ndarray
    stable: bool
    plant_num: tuple[float, ...]
    plant_den: tuple[float, ...]
    ws_num: tuple[float, ...]
    ws_den: tuple[float, ...]
    gamma_tol: float
    cache_key: str

    @property
    def plant(self) -> control.TransferFunction:
        """Real plant ``P_n`` (with its integrator)."""
        return control.tf(list(self.plant_num), list(self.plant_den))

    @property
    def design_plant(self) -> control.TransferFunction:
        """Design model: ``P_n`` with every pole at 0 replaced by ``−shift``."""
        return control.tf(list(self.plant_num), list(_shift_integrators(
            np.asarray(self.plant_den, dtype=float), self.shift)))

    @property
    def ws(self) -> control.TransferFunction:
        """Sensitivity weight ``W_S`` (eq. 5-5)."""
        return control.tf(list(self.ws_num), list(self.ws_den))

    @property
    def loop(self) -> control.StateSpace:
        """Loop gain ``L = P_n · K`` (real plant), state space."""
        return control.series(self.controller, control.ss(self.plant))

    @property
    def order(self) -> int:
        """Controller order (number of states)."""
        return int(self.controller.nstates)


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


def design_mixsyn(
    plant_num: Sequence[float],
    plant_den: Sequence[float],
    ws_num: Sequence[float],
    ws_den: Sequence[float],
    *,
    wt_gain: float = 0.2,
    wt_pole: float = -0.001,
    eps_u: float = 1e-2,
    shift: float = 1e-4,
    backoff: float = 0.0013,
    gamma_tol: float = 1e-5,
    timeout: float = 120.0,
    cache_dir: str | os.PathLike[str] | None = None,
) -> HinfDesign:
    """H∞ mixed-sensitivity controller for a SISO plant (eqs. 5-2 … 5-5).

    Minimises ``‖[W_S S; W_T T; ε_u K S]‖∞`` over stabilising ``K`` with ``S = 1/(1 + P K)``
    (eq. 5-2), ``T = P K/(1 + P K)`` (eq. 5-3), ``W_T = wt_gain · s · s/(s − wt_pole)``.

    Parameters
    ----------
    plant_num, plant_den : sequence of float
        Plant ``P`` numerator and denominator, descending powers of ``s``. Strictly proper with
        relative degree ≥ 2 (needed to realise the improper ``W_T`` through the plant states);
        poles at ``s = 0`` (exact trailing zero coefficients of ``plant_den``) are allowed and
        shifted to ``−shift`` in the design model; other imaginary-axis poles are not.
    ws_num, ws_den : sequence of float
        Sensitivity weight ``W_S``, proper and stable.
    wt_gain : float, optional
        High-frequency slope gain ``k`` of ``W_T`` (eq. 5-5: 1/5).
    wt_pole : float, optional
        Pole of ``W_T`` in rad/s; must be < 0 (eq. 5-5 prints +0.001: an unstable weight, no
        controller can stabilise it — taken as a typo).
    eps_u : float, optional
        Control weight ``z3 = eps_u · u`` (> 0; D12 must have full column rank).
    shift : float, optional
        Integrator shift of the design model in rad/s (> 0 if the plant has an integrator).
    backoff : float, optional
        ``γ = γ_opt (1 + backoff)``, ≥ 0. At the degenerate optimum the margins are ill-defined;
        0.0013 gives the thesis's 38.5 dB / 76.1°.
    gamma_tol : float, optional
        Relative tolerance of the γ bisection, in (0, 0.1]. A relative error of 5e-4 in γ_opt
        moves GM by ≈ 1.3 dB.
    timeout : float, optional
        Wall-clock limit of the synthesis (child process, start-up included), in s.
    cache_dir : path-like, optional
        Cache directory; default ``$DELAYCOMP_CACHE`` or ``~/.cache/delaycomp``.

    Returns
    -------
    HinfDesign

    Raises
    ------
    DesignError
        Invalid inputs, ill-posed problem, no stabilising controller for any γ tried, or the
        synthesis exceeded ``timeout``.
    """
    params = _validated_params(
        plant_num=plant_num, plant_den=plant_den, ws_num=ws_num, ws_den=ws_den,
        wt_gain=wt_gain, wt_pole=wt_pole, eps_u=eps_u, shift=shift, backoff=backoff,
        gamma_tol=gamma_tol,
    )
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise DesignInputError(f"timeout must be a finite number of seconds > 0, got {timeout!r}",
                               argument="timeout")
    key = _cache_key(params)
    path = _cache_path(cache_dir, key)
    if path.is_file():
        try:
            return load_npz(path, expected_key=key)
        except (DesignError, OSError, ValueError, KeyError) as exc:
            # A corrupt or stale entry is recomputed and overwritten, not trusted.
            _log.warning("ignoring unreadable H∞ cache entry %s: %s", path, exc)
    raw = _run_in_child(params, timeout)
    design = _design_from_raw(params, raw, key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        export_npz(design, path)
    except OSError as exc:  # a read-only cache must not lose a finished design
        _log.warning("could not write H∞ cache entry %s: %s", path, exc)
    return design


def design_key(plant_num: Sequence[float], plant_den: Sequence[float], ws_num: Sequence[float],
               ws_den: Sequence[float], *, wt_gain: float = 0.2, wt_pole: float = -0.001,
               eps_u: float = 1e-2, shift: float = 1e-4, backoff: float = 0.0013,
               gamma_tol: float = 1e-5) -> str:
    """The design-cache key of :func:`design_mixsyn`'s inputs (same arguments, validated).

    A sha256 of every input written exactly (``float.hex``), the algorithm version and slycot's
    version: two designs share a cache entry only when all of them are equal.

    Raises
    ------
    DesignError
        Invalid inputs, as :func:`design_mixsyn`.
    """
    return _cache_key(_validated_params(
        plant_num=plant_num, plant_den=plant_den, ws_num=ws_num, ws_den=ws_den,
        wt_gain=wt_gain, wt_pole=wt_pole, eps_u=eps_u, shift=shift, backoff=backoff,
        gamma_tol=gamma_tol))


def generalized_plant(design: HinfDesign) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of the generalised plant the synthesis of ``design`` solved.

    Inputs ``[w; u]``, outputs ``[z1 = W_S·e; z2 = W_T·y; z3 = eps_u·u; e]`` with the plant's
    integrators shifted by ``design.shift`` (eq. 5-2…5-5): what another solver (SLICOT's own
    γ search) can be checked against.
    """
    den = _shift_integrators(np.asarray(design.plant_den), design.shift)
    return _augmented_plant(np.asarray(design.plant_num), den, np.asarray(design.ws_num),
                            np.asarray(design.ws_den), design.wt_gain, design.wt_pole,
                            design.eps_u)


def tower_trainer_design(**overrides: Any) -> HinfDesign:
    """Controller of thesis ch. 5.2.2: Tower Trainer 60 plant (eq. 5-1), weights of eq. 5-5.

    Parameters
    ----------
    **overrides
        Any keyword of :func:`design_mixsyn` (including ``plant_num`` … ``ws_den``); unknown
        names raise ``TypeError``.

    Returns
    -------
    HinfDesign
    """
    kwargs = {**TOWER_TRAINER_DEFAULTS, **overrides}
    return design_mixsyn(**kwargs)


def export_npz(design: HinfDesign, path: str | os.PathLike[str]) -> Path:
    """Write ``design`` to a ``.npz`` file (the cache format; read back with :func:`load_npz`).

    The file is written atomically (temporary file + rename).

    Parameters
    ----------
    design : HinfDesign
    path : path-like

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path)
    K = design.controller
    arrays = {
        "A": np.asarray(K.A, dtype=float), "B": np.asarray(K.B, dtype=float),
        "C": np.asarray(K.C, dtype=float), "D": np.asarray(K.D, dtype=float),
        "closed_loop_poles": np.asarray(design.closed_loop_poles, dtype=complex),
        "design_closed_loop_poles": np.asarray(design.design_closed_loop_poles, dtype=complex),
        "plant_num": np.asarray(design.plant_num, dtype=float),
        "plant_den": np.asarray(design.plant_den, dtype=float),
        "ws_num": np.asarray(design.ws_num, dtype=float),
        "ws_den": np.asarray(design.ws_den, dtype=float),
        "scalars": np.asarray([design.gamma_opt, design.gamma, design.backoff, design.eps_u,
                               design.shift, design.wt_gain, design.wt_pole, design.gamma_tol,
                               float(design.stable)], dtype=float),
        "cache_key": np.asarray(design.cache_key),
        "format": np.asarray(_ALGORITHM_VERSION),
    }
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def load_npz(path: str | os.PathLike[str], *, expected_key: str | None = None) -> HinfDesign:
    """Read a design written by :func:`export_npz`.

    Parameters
    ----------
    path : path-like
    expected_key : str, optional
        If given, the file's ``cache_key`` must match it.

    Returns
    -------
    HinfDesign

    Raises
    ------
    DesignError
        Wrong format version or key mismatch.
    """
    with np.load(Path(path), allow_pickle=False) as data:
        if int(data["format"]) != _ALGORITHM_VERSION:
            raise DesignError(f"{path}: format {int(data['format'])}, expected "
                              f"{_ALGORITHM_VERSION}")
        key = str(data["cache_key"])
        if expected_key is not None and key != expected_key:
            raise DesignError(f"{path}: cache key mismatch")
        s = data["scalars"]
        return HinfDesign(
            controller=control.ss(data["A"], data["B"], data["C"], data["D"]),
            gamma_opt=float(s[0]), gamma=float(s[1]), backoff=float(s[2]), eps_u=float(s[3]),
            shift=float(s[4]), wt_gain=float(s[5]), wt_pole=float(s[6]), gamma_tol=float(s[7]),
            stable=bool(s[8]),
            closed_loop_poles=_frozen(data["closed_loop_poles"]),
            design_closed_loop_poles=_frozen(data["design_closed_loop_poles"]),
            plant_num=tuple(float(v) for v in data["plant_num"]),
            plant_den=tuple(float(v) for v in data["plant_den"]),
            ws_num=tuple(float(v) for v in data["ws_num"]),
            ws_den=tuple(float(v) for v in data["ws_den"]),
            cache_key=key,
        )


def export_yaml(design: HinfDesign, path: str | os.PathLike[str]) -> Path:
    """Write the controller and its design parameters as YAML (``yaml.safe_load``-able).

    Keys: ``controller.num``/``den`` (descending powers of ``s``), ``controller.A``/``B``/``C``/
    ``D`` (nested lists), ``gamma_opt``, ``gamma``, ``parameters`` (every input), ``stable``,
    ``closed_loop_poles`` as ``[re, im]`` pairs in rad/s.

    Parameters
    ----------
    design : HinfDesign
    path : path-like

    Returns
    -------
    pathlib.Path
    """
    K = design.controller
    num, den = _ss_to_tf_coeffs(K)
    doc = {
        "kind": "hinf_mixsyn",
        "units": {"frequency": "rad/s", "time": "s"},
        "controller": {
            "input": "e = r - y", "output": "u", "order": int(K.nstates),
            "num": [float(v) for v in num], "den": [float(v) for v in den],
            "A": np.asarray(K.A, dtype=float).tolist(), "B": np.asarray(K.B, dtype=float).tolist(),
            "C": np.asarray(K.C, dtype=float).tolist(), "D": np.asarray(K.D, dtype=float).tolist(),
        },
        "gamma_opt": float(design.gamma_opt),
        "gamma": float(design.gamma),
        "stable": bool(design.stable),
        "parameters": {
            "plant_num": list(design.plant_num), "plant_den": list(design.plant_den),
            "ws_num": list(design.ws_num), "ws_den": list(design.ws_den),
            "wt_gain": design.wt_gain, "wt_pole": design.wt_pole, "eps_u": design.eps_u,
            "shift": design.shift, "backoff": design.backoff, "gamma_tol": design.gamma_tol,
        },
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in design.closed_loop_poles],
        "cache_key": design.cache_key,
    }
    return atomic_write_text(path, yaml.safe_dump(doc, sort_keys=False))


# --------------------------------------------------------------------------------------------
# Validation, caching
# --------------------------------------------------------------------------------------------


def _poly(values: Sequence[float], name: str) -> tuple[float, ...]:
    try:
        return tuple(as_polynomial(values, name).tolist())
    except ValueError as err:
        raise DesignInputError(str(err), argument=name) from None


def _positive(value: float, name: str, *, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise DesignInputError(f"{name} must be a real number, got {value!r}", argument=name)
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise DesignInputError(f"{name} must be {'≥' if allow_zero else '>'} 0, got {value!r}",
                               argument=name)
    return v


def _validated_params(**kw: Any) -> dict[str, Any]:
    p: dict[str, Any] = {k: _poly(kw[k], k) for k in ("plant_num", "plant_den", "ws_num", "ws_den")}
    p["wt_gain"] = _positive(kw["wt_gain"], "wt_gain")
    p["eps_u"] = _positive(kw["eps_u"], "eps_u")
    p["shift"] = _positive(kw["shift"], "shift", allow_zero=True)
    p["backoff"] = _positive(kw["backoff"], "backoff", allow_zero=True)
    p["gamma_tol"] = _positive(kw["gamma_tol"], "gamma_tol")
    if p["gamma_tol"] > 0.1:
        raise DesignInputError(f"gamma_tol is relative; {p['gamma_tol']} > 0.1 is not a "
                               "tolerance", argument="gamma_tol")
    wt_pole = kw["wt_pole"]
    if isinstance(wt_pole, bool) or not isinstance(wt_pole, (int, float, np.floating,
                                                            np.integer)):
        raise DesignInputError(f"wt_pole must be a real number, got {wt_pole!r}",
                               argument="wt_pole")
    if not (math.isfinite(float(wt_pole)) and float(wt_pole) < 0):
        # eq. 5-5 prints s/(s − 0.001): an unstable weight cannot be stabilised by any K.
        raise DesignInputError(f"wt_pole must be < 0 rad/s (a stable W_T), got {wt_pole!r}; "
                               "eq. 5-5's 's - 0.001' is taken as a typo for s + 0.001",
                               argument="wt_pole")
    p["wt_pole"] = float(wt_pole)

    num, den = np.asarray(p["plant_num"]), np.asarray(p["plant_den"])
    if den.size - num.size < 2:
        raise DesignInputError("the plant must be strictly proper with relative degree ≥ 2 (W_T·P "
                               "is realised through C·A·x, which needs C·B = 0); got deg num = "
                               f"{num.size - 1}, deg den = {den.size - 1}", argument="plant_den")
    n_int = den.size - np.trim_zeros(den, "b").size
    if n_int and p["shift"] == 0:
        raise DesignInputError(f"the plant has {n_int} pole(s) at s = 0; shift must be > 0 "
                               "(SB10AD's rank condition fails on the imaginary axis)",
                               argument="shift")
    if n_int and num[-1] == 0:
        raise DesignInputError("the plant has a pole-zero cancellation at s = 0",
                               argument="plant_num")
    wsn, wsd = np.asarray(p["ws_num"]), np.asarray(p["ws_den"])
    if wsn.size > wsd.size:
        raise DesignInputError("W_S must be proper (deg num ≤ deg den)", argument="ws_num")
    if wsd.size > 1 and np.max(np.roots(wsd).real) >= 0:
        raise DesignInputError(f"W_S must be stable, its poles are {np.roots(wsd)}",
                               argument="ws_den")
    return p


def _cache_key(params: Mapping[str, Any]) -> str:
    # float.hex: exact, so 1e-4 and 1.0000000000000002e-4 are different designs.
    canon = {k: ([float(x).hex() for x in v] if isinstance(v, tuple) else float(v).hex())
             for k, v in sorted(params.items())}
    canon["_algorithm"] = _ALGORITHM_VERSION
    canon["_slycot"] = getattr(slycot, "__version__", "?")
    blob = json.dumps(canon, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()


def _cache_path(cache_dir: str | os.PathLike[str] | None, key: str) -> Path:
    from .cache import cache_root

    return cache_root(cache_dir) / f"hinf_{key}.npz"


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _design_from_raw(params: Mapping[str, Any], raw: Mapping[str, Any], key: str) -> HinfDesign:
    return HinfDesign(
        controller=control.ss(raw["A"], raw["B"], raw["C"], raw["D"]),
        gamma_opt=float(raw["gamma_opt"]), gamma=float(raw["gamma"]),
        backoff=params["backoff"], eps_u=params["eps_u"], shift=params["shift"],
        wt_gain=params["wt_gain"], wt_pole=params["wt_pole"],
        closed_loop_poles=_frozen(raw["closed_loop_poles"]),
        design_closed_loop_poles=_frozen(raw["design_closed_loop_poles"]),
        stable=bool(raw["stable"]),
        plant_num=params["plant_num"], plant_den=params["plant_den"],
        ws_num=params["ws_num"], ws_den=params["ws_den"],
        gamma_tol=params["gamma_tol"], cache_key=key,
    )


def _ss_to_tf_coeffs(K: control.StateSpace) -> tuple[np.ndarray, np.ndarray]:
    # Via poles/zeros (eig + SLICOT AB08ND) and the first non-zero Markov parameter: on this
    # realisation (poles from 1e-6 to 1e3 rad/s) it is ≈ 10× more accurate than control.ss2tf
    # (relative frequency-response error ≈ 1e-6 against ≈ 1.5e-5).
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    poles = np.linalg.eigvals(A)
    zeros = np.asarray(control.zeros(K), dtype=complex)
    rel_deg = poles.size - zeros.size
    gain = float(D[0, 0]) if rel_deg == 0 else float(
        (C @ np.linalg.matrix_power(A, rel_deg - 1) @ B)[0, 0])
    return np.real(gain * np.poly(zeros)), np.real(np.poly(poles))


# --------------------------------------------------------------------------------------------
# Child process
# --------------------------------------------------------------------------------------------


def _run_in_child(params: Mapping[str, Any], timeout: float) -> dict[str, Any]:
    # A fresh interpreter (`python -c`), not multiprocessing: 'fork' can deadlock a process that
    # already runs BLAS/OpenMP threads, and 'spawn' (or 'forkserver') re-imports the caller's
    # main module in the child, which fails from a plain script without an
    # `if __name__ == "__main__":` guard. The job goes in on stdin and the result comes back in
    # a file, so nothing the solver prints on stdout can corrupt it.
    with tempfile.TemporaryDirectory(prefix="delaycomp-hinf-") as tmp:
        out = Path(tmp) / "result.pickle"
        env = dict(os.environ)
        # the child imports the delaycomp this process runs, wherever it was imported from
        here = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH")) if p)
        try:
            proc = subprocess.run([sys.executable, "-c", _CHILD_CODE, str(out)],
                                  input=pickle.dumps(dict(params)), capture_output=True,
                                  timeout=timeout, env=env, check=False)
        except subprocess.TimeoutExpired:  # run() has killed the child
            raise DesignError(f"H∞ synthesis did not finish within {timeout:g} s (SB10AD can "
                              "hang on ill-posed problems); killed") from None
        try:
            status, payload = pickle.loads(out.read_bytes())
        except (OSError, EOFError, pickle.UnpicklingError):
            tail = proc.stderr.decode(errors="replace").strip()[-2000:]
            raise DesignError(f"H∞ synthesis process died (exit code {proc.returncode})"
                              + (f":\n{tail}" if tail else "")) from None
    if status == "ok":
        return payload
    if status == "design_error":
        raise DesignError(payload)
    raise DesignError(f"H∞ synthesis failed unexpectedly:\n{payload}")


# sys.path[0] is the caller's working directory under -c: dropped, so a folder named delaycomp
# there cannot shadow the package found through PYTHONPATH
_CHILD_CODE = "import sys; del sys.path[0]; import delaycomp.design.hinf as h; h._child_main()"


def _child_main() -> None:
    """Entry point of the synthesis child process (:func:`design_mixsyn` starts it): the
    parameters as a pickled dict on stdin, ``(status, payload)`` pickled into ``argv[1]``."""
    params = pickle.loads(sys.stdin.buffer.read())
    try:
        result: tuple[str, Any] = ("ok", _synthesise(**params))
    except DesignError as exc:
        result = ("design_error", str(exc))
    except BaseException:
        result = ("error", traceback.format_exc())
    tmp = sys.argv[1] + ".part"
    with open(tmp, "wb") as f:
        pickle.dump(result, f)
    os.replace(tmp, sys.argv[1])


# --------------------------------------------------------------------------------------------
# Synthesis proper (pure numpy + slycot; runs in the child)
# --------------------------------------------------------------------------------------------


def _shift_integrators(den: np.ndarray, shift: float) -> np.ndarray:
    """Replace every exact pole at 0 of ``den`` by a pole at ``−shift``."""
    core = np.trim_zeros(np.asarray(den, dtype=float), "b")
    n_int = len(den) - len(core)
    for _ in range(n_int):
        core = np.polymul(core, [1.0, shift])
    return core


def _augmented_plant(num: np.ndarray, den_design: np.ndarray, ws_num: np.ndarray,
                     ws_den: np.ndarray, wt_gain: float, wt_pole: float, eps_u: float,
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Generalised plant, inputs ``[r; u]``, outputs ``[z1; z2; z3; e]`` (docs/methods/hinf.md)."""
    Ap, Bp, Cp, _ = companion_form(num, den_design)
    As, Bs, Cs, Ds = companion_form(ws_num, ws_den)
    a = -wt_pole
    n_p, n_s = Ap.shape[0], As.shape[0]
    n = n_p + n_s + 1
    ip, is_, iq = slice(0, n_p), slice(n_p, n_p + n_s), n_p + n_s
    CA = Cp @ Ap  # s·y = C A x because C B = 0 (relative degree ≥ 2)
    A = np.zeros((n, n))
    A[ip, ip] = Ap
    A[is_, is_] = As
    A[is_, ip] = -Bs @ Cp                 # W_S driven by e = r − y
    A[iq, ip] = CA[0]                     # q̇ = −a q + s·y : s/(s+a) = 1 − a/(s+a)
    A[iq, iq] = -a
    B = np.zeros((n, 2))
    B[is_, 0:1] = Bs                      # r → W_S
    B[ip, 1:2] = Bp                       # u → plant
    C = np.zeros((4, n))
    D = np.zeros((4, 2))
    C[0, is_] = Cs[0]                     # z1 = W_S e (eq. 5-5)
    C[0, ip] = -Ds[0, 0] * Cp[0]
    D[0, 0] = Ds[0, 0]
    C[1, ip] = wt_gain * CA[0]            # z2 = k (s·y − a q) = W_T y (eq. 5-5)
    C[1, iq] = -wt_gain * a
    D[2, 1] = eps_u                       # z3 = ε_u u: D12 full column rank
    C[3, ip] = -Cp[0]                     # e = r − y
    D[3, 0] = 1.0
    return A, B, C, D


def _loop_poles(plant: tuple[np.ndarray, ...], K: tuple[np.ndarray, ...]) -> np.ndarray:
    """Poles of the loop ``u = K e``, ``e = −y`` (strictly proper plant)."""
    Ap, Bp, Cp, _ = plant
    Ak, Bk, Ck, Dk = K
    top = np.hstack([Ap - Bp @ Dk @ Cp, Bp @ Ck])
    bot = np.hstack([-Bk @ Cp, Ak])
    poles = np.linalg.eigvals(np.vstack([top, bot]))
    return poles[np.lexsort((poles.imag, poles.real))]


def _synthesise(*, plant_num: tuple[float, ...], plant_den: tuple[float, ...],
                ws_num: tuple[float, ...], ws_den: tuple[float, ...], wt_gain: float,
                wt_pole: float, eps_u: float, shift: float, backoff: float, gamma_tol: float,
                ) -> dict[str, Any]:
    num, den = np.asarray(plant_num), np.asarray(plant_den)
    den_design = _shift_integrators(den, shift)  # s → s + shift (rank condition A3 at ω = 0)
    real_plant = companion_form(num, den)
    design_plant = companion_form(num, den_design)
    A, B, C, D = _augmented_plant(num, den_design, np.asarray(ws_num), np.asarray(ws_den),
                                  wt_gain, wt_pole, eps_u)
    n = A.shape[0]

    def attempt(gamma: float) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray] | str:
        try:
            # job=4: one sub-optimal controller at this γ; the γ search is ours (bisection).
            out = slycot.sb10ad(n, 2, 4, 1, 1, gamma, A, B, C, D, job=4)
        except SlycotError as exc:
            return f"SB10AD info={getattr(exc, 'info', '?')}"
        K = tuple(np.array(M, dtype=float) for M in out[1:5])
        if not all(np.all(np.isfinite(M)) for M in K):
            return "non-finite controller"
        cl_design = _loop_poles(design_plant, K)
        cl_real = _loop_poles(real_plant, K)
        if np.max(cl_design.real) >= 0:
            return "design-model loop unstable"
        if np.max(cl_real.real) >= 0:
            return "real-plant loop unstable"
        return K, cl_real, cl_design

    # Bracket γ_opt geometrically from γ = 1 (eq. 5-5's target), then bisect.
    hi = 1.0
    first = attempt(hi)
    if isinstance(first, str):
        lo = hi
        for _ in range(60):
            hi *= 2.0
            if not isinstance(attempt(hi), str):
                break
            lo = hi
        else:
            raise DesignError(f"no stabilising H∞ controller up to γ = {hi:g} (last: {first})")
    else:
        lo = hi
        for _ in range(60):
            lo *= 0.5
            if isinstance(attempt(lo), str):
                break
            hi = lo
        else:
            raise DesignError("γ → 0 is feasible: the weights do not constrain the problem")
    while hi - lo > gamma_tol * hi:
        mid = 0.5 * (lo + hi)
        if isinstance(attempt(mid), str):
            lo = mid
        else:
            hi = mid
    gamma_opt = hi
    gamma = gamma_opt * (1.0 + backoff)
    final = attempt(gamma)
    if isinstance(final, str):
        # Feasibility is monotone in theory; numerically the edge can be ragged.
        raise DesignError(f"synthesis at γ = {gamma:.8g} (γ_opt = {gamma_opt:.8g}, backoff "
                          f"{backoff:g}) failed: {final}")
    (Ak, Bk, Ck, Dk), cl_real, cl_design = final
    # SB10AD's realisation has ‖A‖ ≈ 5e7 (cond ≈ 3e14); a diagonal state scaling (TB01ID)
    # leaves K(s) unchanged and brings ‖A‖ to ≈ 1e3, which helps every later eig/expm.
    nk = Ak.shape[0]
    _, Ak, Bk, Ck, _ = slycot.tb01id(nk, 1, 1, 0.0, Ak.copy(), Bk.copy(), Ck.copy(), job="A")
    return {
        "A": np.array(Ak), "B": np.array(Bk), "C": np.array(Ck), "D": np.array(Dk),
        "gamma_opt": gamma_opt, "gamma": gamma,
        "closed_loop_poles": cl_real, "design_closed_loop_poles": cl_design,
        "stable": bool(np.max(cl_real.real) < 0 and np.max(cl_design.real) < 0),
    }
