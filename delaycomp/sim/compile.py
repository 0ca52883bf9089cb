"""Compile a :class:`~delaycomp.loop.Diagram` into flat arrays for the kernel.

Once per case: signals indexed, LTI elements discretised, elements ordered by feedthrough
(algebraic loops of LTI elements merged and solved exactly, any other refused) and flattened
into per-family tables, so that :mod:`delaycomp.sim.kernel` only steps numbers.

Method: docs/methods/simulation_kernel.md
"""

from __future__ import annotations

import dataclasses
import difflib
import heapq
import math
import time
import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.signal
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from delaycomp.errors import SimulationError, TopologyError
from delaycomp.estimation.rls import (
    MAX_PARAMETERS,
    TooManyParametersError,
    check_rls_settings,
    max_parameters_message,
    resolve_algorithm,
)
from delaycomp.loop.diagram import (
    DISCRETISATION_METHODS,
    DelayBankElement,
    DelayElement,
    Diagram,
    LTIElement,
    RLSElement,
    StaticElement,
    Term,
)
from delaycomp.loop.scheduled import ScheduledLTIElement

from . import kernel

__all__ = [
    "RLS_HISTORY_LIMIT",
    "STATIC_KINDS",
    "BankTables",
    "CompiledLoop",
    "DelayTables",
    "LTITables",
    "RLSTables",
    "ScheduleTables",
    "StaticTables",
    "compile_diagram",
]

#: Static element kinds → kernel code and number of parameters.
STATIC_KINDS = {"saturation": (kernel.STATIC_SATURATION, 2)}

#: Relative distance to an integer below which ``tau/dt`` is taken as a whole number of samples.
_SNAP_RTOL = 1e-9
#: Margin on |z| = 1 before a sampled system counts as unstable in a warning (round-off guard).
_STABILITY_MARGIN = 1e-9
#: Condition number above which ``I − D G`` of an algebraic loop counts as singular.
_ILL_POSED_COND = 1e12
#: Most θ-history values (records × parameters) one RLS element may keep: 2·10⁷ doubles,
#: 160 MB. Beyond it ``theta_every`` must grow.
RLS_HISTORY_LIMIT = 20_000_000


# ------------------------------------------------------------------------------------------------
# Compiled form
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LTITables:
    """Flat storage of the LTI elements (merged algebraic loops count as one element).

    Attributes
    ----------
    tab : ndarray of int64, shape (n_lti, kernel.LTI_NCOL)
        Sizes, rate and offsets; columns ``kernel.LTI_*``.
    mat : ndarray of float64
        Per element ``[A B]`` then ``[C D]``, row-major, concatenated.
    out : ndarray of uint64
        Output signal indices; ``tab[:, LTI_OUT]`` is each element's first.
    n_xu : int
        Length of one block of the state-and-input vector (per element its nx states, then its
        nu inputs); the kernel double-buffers it.
    """

    tab: np.ndarray
    mat: np.ndarray
    out: np.ndarray
    n_xu: int


@dataclass(frozen=True, eq=False)
class DelayTables:
    """Flat storage of the delay lines.

    Attributes
    ----------
    tab : ndarray of int64, shape (n_delay, kernel.DELAY_NCOL)
        Port, output, ring-buffer offset/length, schedule offset/stride, feedthrough flag.
    samples : ndarray of float64
        Per delay its schedule ``tau[k] / dt`` (samples, fractional): ``n_steps`` values, or one
        for a constant delay (``DELAY_STRIDE`` 0); concatenated.
    buffer_size : int
        Total ring-buffer length (sum over delays of ``ceil(max tau/dt) + 2``).
    """

    tab: np.ndarray
    samples: np.ndarray
    buffer_size: int


@dataclass(frozen=True, eq=False)
class StaticTables:
    """Flat storage of the memoryless elements.

    Attributes
    ----------
    tab : ndarray of int64, shape (n_static, kernel.STATIC_NCOL)
        Kind code, port, output, parameter offset.
    par : ndarray of float64
        Parameters (saturation: lower, upper), concatenated.
    """

    tab: np.ndarray
    par: np.ndarray


@dataclass(frozen=True, eq=False)
class RLSTables:
    """Flat storage of the RLS estimators.

    Attributes
    ----------
    tab : ndarray of int64, shape (n_rls, kernel.RLS_NCOL)
        Per element rate, size, ports, outputs and offsets; columns ``kernel.RLS_*``.
    reg : ndarray of int64, shape (n_reg, kernel.REG_NCOL)
        Delay lines: per element its regressors in order, then its ARX taps (a line on the
        negated target, lag 1); columns ``kernel.REG_*``.
    par : ndarray of float64, shape (n_rls * kernel.RLS_PAR_NCOL,)
        λ, trace cap, dead zone, freeze threshold, period ``T`` (s) per element.
    theta0 : ndarray of float64
        Initial θ of every element, each zero-padded to a multiple of 8 values, concatenated
        (offsets ``tab[:, RLS_W]``).
    p0 : ndarray of float64, shape (n_rls,)
        Initial covariance scale per element (``P(0) = p0 · I``).
    names : tuple of str
        Element names, in table order (the keys of ``KernelResult.estimates``).
    p_size, w_size, buf_size, hist_size, hist_rows : int
        Lengths of the covariance store (Σ n·ld, ``ld`` = n rounded up to a multiple of 8), of
        θ and the work vectors (Σ ld), of the delay lines (Σ 2·len), of the θ history
        (Σ records·n) and of its per-record arrays.
    """

    tab: np.ndarray
    reg: np.ndarray
    par: np.ndarray
    theta0: np.ndarray
    p0: np.ndarray
    names: tuple[str, ...]
    p_size: int
    w_size: int
    buf_size: int
    hist_size: int
    hist_rows: int


@dataclass(frozen=True, eq=False)
class ScheduleTables:
    """Flat storage of the time-varying LTI elements' models (:class:`ScheduledLTIElement`).

    Attributes
    ----------
    tab : ndarray of int64, shape (n_sch, kernel.SCHED_NCOL)
        Per element: destination of its ``[A B]``/``[C D]`` block in ``LTITables.mat``, block
        size, offset of its models in :attr:`mat`, offset of its step index in :attr:`index`.
    mat : ndarray of float64
        Per element its models' discrete ``[A B]`` then ``[C D]`` blocks, concatenated.
    index : ndarray of int64
        Per element ``n_steps`` model numbers (the model of each step), concatenated.
    """

    tab: np.ndarray
    mat: np.ndarray
    index: np.ndarray


@dataclass(frozen=True, eq=False)
class BankTables:
    """Flat storage of the delay banks (:class:`~delaycomp.loop.DelayBankElement`).

    Attributes
    ----------
    tab : ndarray of int64, shape (n_bank, kernel.BANK_NCOL)
        Per bank its ports, outputs, grid and offsets; columns ``kernel.BANK_*``.
    par : ndarray of float64, shape (n_bank * kernel.BANK_PAR_NCOL,)
        λ, hysteresis, excitation scale E0, hold threshold, initial delay (samples), dt.
    names : tuple of str
        Element names, in table order.
    buf_size, acc_size : int
        Lengths of the ring buffers (Σ 2·len: x's, then the target's) and of the
        accumulators (Σ 4·n_grid).
    """

    tab: np.ndarray
    par: np.ndarray
    names: tuple[str, ...]
    buf_size: int
    acc_size: int


_NO_BANKS = BankTables(np.zeros((0, kernel.BANK_NCOL), np.int64), np.zeros(0), (), 0, 0)

_NO_SCHEDULES = ScheduleTables(np.zeros((0, kernel.SCHED_NCOL), np.int64), np.zeros(0),
                               np.zeros(0, np.int64))


@dataclass(frozen=True, eq=False)
class CompiledLoop:
    """A diagram reduced to flat arrays; input of :func:`~delaycomp.sim.run.run_compiled`.

    Immutable and picklable: one compiled loop can be run many times (each run allocates its
    own state).

    Attributes
    ----------
    dt : float
        Loop step, s.
    n_steps : int
        Number of steps.
    signal_names : tuple of str
        Signal index → name: the exogenous signals, the loop signals, then the outputs that
        are no loop signals (an RLS element's ``tau_hat``, in seconds).
    record : dict[str, str]
        Trace name → signal name, as in :attr:`Diagram.record`.
    order : tuple of str
        Element names in evaluation order; a merged algebraic loop appears as ``"a+b"``.
    warnings : tuple of str
        Discretisation warnings (an element or the delay-free loop destabilised by sampling).
    compile_s : float
        Wall time of :func:`compile_diagram`, s.
    divergence_bound : float
        A loop signal with ``not |v| <= bound`` stops the run (exogenous signals are open
        loop and not tested); an infinite bound is stored as the largest float, so inf and
        NaN still stop it.
    n_bounded : int
        Signals ``0 … n_bounded − 1`` are exogenous or loop signals; the divergence bound
        applies to the loop signals among them. The rest (:attr:`unbounded`) are estimator
        outputs in their own units: only a non-finite value stops the run there.
    exo : ndarray, shape (n_steps, n_exo)
        Exogenous signals, one row per step.
    order_kind, order_idx : ndarray of int64
        Per evaluated element its kind code (``kernel.KIND_*``) and row in its family's table.
    port_ptr, term_sig, term_gain : ndarray
        Ports in CSR form: port ``p`` is ``sum(term_gain[t] * sig[term_sig[t]])`` over
        ``t in range(port_ptr[p], port_ptr[p + 1])``.
    lti, delay, static, rls : LTITables, DelayTables, StaticTables, RLSTables
        The element families.
    record_idx : ndarray of int64
        Signal index of each recorded trace (in ``record`` order).
    """

    dt: float
    n_steps: int
    signal_names: tuple[str, ...]
    record: dict[str, str]
    order: tuple[str, ...]
    warnings: tuple[str, ...]
    compile_s: float
    divergence_bound: float
    exo: np.ndarray
    order_kind: np.ndarray
    order_idx: np.ndarray
    port_ptr: np.ndarray
    term_sig: np.ndarray
    term_gain: np.ndarray
    lti: LTITables
    delay: DelayTables
    static: StaticTables
    record_idx: np.ndarray
    rls: RLSTables
    n_bounded: int = -1
    #: time-varying LTI elements (none: empty tables)
    schedules: ScheduleTables = _NO_SCHEDULES
    #: online delay estimators (none: empty tables)
    banks: BankTables = _NO_BANKS

    @property
    def unbounded(self) -> tuple[str, ...]:
        """The signals the divergence bound does not watch (a non-finite value still stops)."""
        return self.signal_names[self.n_bounded:]


# ------------------------------------------------------------------------------------------------
# Intermediate, per element
# ------------------------------------------------------------------------------------------------

_Port = list[tuple[int, float]]


@dataclass
class _Lti:
    """A discrete state-space element: ``y = C x + D u``, ``x⁺ = A x + B u`` at ``every·dt``."""

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ports: list[_Port]
    outputs: list[int]
    every: int = 1
    # continuous model (A, B, C, D) when the element was given continuous; for the loop check
    cont: tuple[np.ndarray, ...] | None = None
    # a scheduled element: every model's discrete (A, B, C, D) and the model of each step
    # (A, B, C, D above are step 0's)
    models: list[tuple[np.ndarray, ...]] | None = None
    index: np.ndarray | None = None
    # a model chosen at run time from an estimated zero (ZeroSelection), or None
    select: object | None = None

    def feedthrough_inputs(self) -> list[int]:
        # a scheduled element has feedthrough on input j if any of its models has
        Ds = [self.D] if self.models is None else [m[3] for m in self.models]
        return [j for j in range(self.D.shape[1]) if any(np.any(D[:, j] != 0.0) for D in Ds)]


@dataclass
class _Delay:
    name: str
    port: _Port
    output: int
    samples: np.ndarray  # tau[k] / dt, snapped

    @property
    def feedthrough(self) -> bool:
        # reads the current sample iff some tau < dt
        return bool(self.samples.min() < 1.0)


@dataclass
class _Static:
    name: str
    kind: str
    port: _Port
    output: int
    params: tuple[float, ...]


@dataclass(kw_only=True)
class _Rls:
    """An RLS estimator's ordering node: delay lines, ``y_hat`` and ``tau_hat``; the settings
    are the element's, with ``inf`` for an absent trace cap or freeze."""

    name: str
    ports: list[_Port]  # one per regressor
    n_taps: list[int]
    target: _Port
    outputs: list[int]  # produced by this node: y_hat, then tau_hat (and its confidence)
    y_hat: int
    tau_hat: int | None
    tau_confidence: int | None
    forgetting_out: int | None
    sigma0: float  # the variable forgetting law's Σ₀; 0: constant λ
    forgetting_min: float
    every: int
    first_lag: int
    ar_taps: int
    forgetting: float
    p0: float
    theta0: np.ndarray
    trace_cap: float
    dead_zone: float
    freeze_above: float
    theta_every: int
    hist_rows: int
    algorithm: str = "exact"  # resolved: "exact" or "fast"

    @property
    def n(self) -> int:
        return sum(self.n_taps) + self.ar_taps

    @property
    def feedthrough(self) -> bool:
        # tap 0 is the current sample of every regressor iff first_lag == 0
        return self.first_lag == 0


@dataclass(kw_only=True)
class _Bank:
    """A delay bank's node: reads its input ``x`` at the same step (``y_delayed`` may read
    sample k), the target only in the update phase."""

    name: str
    port: _Port
    target: _Port
    outputs: list[int]  # y_delayed, tau_hat, confidence, held
    n_grid: int
    grid_step: int
    separation: int
    par: tuple[float, ...]
    gain: int
    span: int


@dataclass
class _RlsError:
    """The ``error`` output of an RLS element: ``target − y_hat`` (one port, ends in y_hat)."""

    name: str
    owner: str
    port: _Port
    output: int


# ------------------------------------------------------------------------------------------------
# Public entry point
# ------------------------------------------------------------------------------------------------


def compile_diagram(diagram: Diagram) -> CompiledLoop:
    """Compile a block diagram into the flat form the kernel runs.

    Parameters
    ----------
    diagram : Diagram
        Elements, exogenous signals (length ``n_steps`` each), loop step ``dt`` (s).

    Returns
    -------
    CompiledLoop

    Raises
    ------
    TopologyError
        Unknown signal, duplicate signal or element name, wrong port count, a discrete element
        at the wrong rate, an algebraic loop through a delay with ``tau < dt`` or a static
        element, an ill-posed (singular) algebraic loop, or one spanning different rates.
    SimulationError
        Invalid ``dt``, ``n_steps`` or exogenous arrays (wrong length, non-finite).
    """
    t0 = time.perf_counter()
    dt, n_steps = _check_grid(diagram)
    warnings: list[str] = []

    names, n_bounded = _signal_table(diagram)
    index = {n: i for i, n in enumerate(names)}
    exo = _exogenous(diagram, n_steps)

    elements: list[_Lti | _Delay | _Static | _Rls | _RlsError | _Bank] = []
    seen: set[str] = set()
    for el in diagram.elements:
        if el.name in seen:
            raise TopologyError(f"duplicate element name {el.name!r}")
        seen.add(el.name)
        if isinstance(el, LTIElement):
            elements.append(_lti_element(el, index, dt, warnings))
        elif isinstance(el, DelayElement):
            elements.append(_delay_element(el, index, dt, n_steps))
        elif isinstance(el, StaticElement):
            elements.append(_static_element(el, index))
        elif isinstance(el, RLSElement):
            elements.extend(_rls_element(el, index, dt, n_steps))
        elif isinstance(el, DelayBankElement):
            elements.append(_bank_element(el, index, dt))
        else:
            raise TopologyError(f"unknown element type {type(el).__name__} (expected "
                                f"LTIElement, DelayElement, StaticElement, RLSElement or "
                                f"DelayBankElement)")

    _loop_stability_warning(elements, dt, warnings)
    ordered = _order(elements, exo.shape[1])

    record_idx = []
    for trace, sig in diagram.record.items():
        if sig not in index:
            raise TopologyError(f"record {trace!r} names unknown signal {sig!r}"
                                f"{_did_you_mean(sig, names)}")
        record_idx.append(index[sig])

    compiled = _flatten(ordered, diagram, names, exo, np.asarray(record_idx, np.uint64),
                        tuple(warnings), dt, n_steps)
    return dataclasses.replace(compiled, compile_s=time.perf_counter() - t0,
                               n_bounded=n_bounded)


# ------------------------------------------------------------------------------------------------
# Signals and validation
# ------------------------------------------------------------------------------------------------


def _check_grid(diagram: Diagram) -> tuple[float, int]:
    dt = float(diagram.dt)
    if not (math.isfinite(dt) and dt > 0):
        raise SimulationError(f"dt must be a finite step > 0 s, got {diagram.dt!r}")
    n_steps = diagram.n_steps
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise SimulationError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    bound = diagram.divergence_bound
    if not bound > 0:
        raise SimulationError(f"divergence_bound must be > 0, got {bound!r}")
    return dt, int(n_steps)


def _signal_table(diagram: Diagram) -> tuple[list[str], int]:
    """Signal names by index, and how many of them (from index 0) the divergence test bounds:
    exogenous, then loop signals, then the outputs in other units (RLS ``tau_hat``, seconds:
    up to ``tau_max``, whatever the loop's amplitude)."""
    names: list[str] = []
    unbounded: list[str] = []
    owner: dict[str, str] = {}
    for name in diagram.exogenous:
        names.append(name)
        owner[name] = "the exogenous signals"
    for el in diagram.elements:
        if isinstance(el, RLSElement):
            for field_name in ("y_hat", "error", "tau_hat", "tau_confidence", "forgetting_out"):
                value = getattr(el, field_name)
                if not (isinstance(value, str) or (value is None and field_name != "y_hat")):
                    raise TopologyError(f"RLS element {el.name!r}: {field_name} must be a "
                                        f"signal name{'' if field_name == 'y_hat' else ' or None'}"
                                        f", got {value!r}")
        outs = (el.outputs if isinstance(el, (LTIElement, RLSElement, DelayBankElement))
                else (el.output,))
        if isinstance(outs, str):
            raise TopologyError(f"element {el.name!r}: outputs must be a tuple of signal names, "
                                f"got the string {outs!r}")
        for sig in outs:
            if sig in owner:
                raise TopologyError(f"element {el.name!r}: output signal {sig!r} is already "
                                    f"produced by {owner[sig]}")
            owner[sig] = f"element {el.name!r}"
            if (isinstance(el, RLSElement)
                    and sig in (el.tau_hat, el.tau_confidence, el.forgetting_out)) or (
                    isinstance(el, DelayBankElement) and sig in el.unbounded):
                unbounded.append(sig)
            else:
                names.append(sig)
    n_bounded = len(names)
    return names + unbounded, n_bounded


def _exogenous(diagram: Diagram, n_steps: int) -> np.ndarray:
    exo = np.zeros((n_steps, len(diagram.exogenous)))
    for i, (name, values) in enumerate(diagram.exogenous.items()):
        arr = np.asarray(values, dtype=float)
        if arr.shape != (n_steps,):
            raise SimulationError(f"exogenous signal {name!r} has shape {arr.shape}, "
                                  f"expected ({n_steps},) (one value per step)")
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"exogenous signal {name!r} is not finite at "
                                  f"step {int(np.argmin(np.isfinite(arr)))}")
        exo[:, i] = arr
    return exo


def _did_you_mean(name: str, names: list[str]) -> str:
    close = difflib.get_close_matches(name, names, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _port(terms: tuple[Term, ...], index: dict[str, int], where: str) -> _Port:
    if isinstance(terms, (Term, str)):
        raise TopologyError(f"{where}: expected a tuple of Term (use signal_sum), got {terms!r}")
    port = []
    for term in terms:
        if not isinstance(term, Term):
            raise TopologyError(f"{where}: expected Term, got {term!r} (use signal_sum)")
        if term.signal not in index:
            raise TopologyError(f"{where} reads unknown signal {term.signal!r}"
                                f"{_did_you_mean(term.signal, list(index))}")
        gain = float(term.gain)
        if not math.isfinite(gain):
            raise TopologyError(f"{where}: gain of {term.signal!r} is {gain}, expected finite")
        port.append((index[term.signal], gain))
    return port


# ------------------------------------------------------------------------------------------------
# Element conversion
# ------------------------------------------------------------------------------------------------


def _as_ss(sys: control.LTI, name: str) -> control.StateSpace:
    if isinstance(sys, control.StateSpace):
        return sys
    if isinstance(sys, control.TransferFunction):
        try:
            if sys.ninputs == 1 and sys.noutputs == 1:
                # companion form, as delaycomp.blocks.lti.tf_to_ss: python-control's minimal
                # realisation leaves 1e-15 where the coefficients have exact zeros (an
                # integrator would drift off z = 1)
                num = np.trim_zeros(np.asarray(sys.num[0][0], float), "f")
                den = np.trim_zeros(np.asarray(sys.den[0][0], float), "f")
                if den.size == 1 and num.size <= 1:  # a gain: no state (tf2ss adds a dummy one)
                    gain = num[0] / den[0] if num.size else 0.0
                    return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                      [[gain]], sys.dt)
                from ..blocks.lti import tf_to_ss
                return control.ss(*_matrices(tf_to_ss(num, den)), sys.dt)
            return control.ss(sys)
        except ValueError as exc:  # improper transfer function
            raise TopologyError(f"element {name!r}: cannot realise {sys!r}: {exc}") from exc
    raise TopologyError(f"element {name!r}: system must be a control.StateSpace or "
                        f"TransferFunction, got {type(sys).__name__}")


def _matrices(ss: control.StateSpace) -> tuple[np.ndarray, ...]:
    return tuple(np.array(m, dtype=float).reshape(shape) for m, shape in (
        (ss.A, (ss.nstates, ss.nstates)), (ss.B, (ss.nstates, ss.ninputs)),
        (ss.C, (ss.noutputs, ss.nstates)), (ss.D, (ss.noutputs, ss.ninputs))))


def _discretise(el: LTIElement, Ts: float) -> tuple[tuple[np.ndarray, ...], tuple | None]:
    """Discrete (A, B, C, D) at ``Ts`` and the continuous model (None if given discrete)."""
    sys = el.system
    # dt=None (python-control's "either", e.g. a constant gain) is sampled like a continuous one
    if sys.isdtime(strict=True):
        if sys.dt is not True and not math.isclose(float(sys.dt), Ts, rel_tol=1e-9):
            raise TopologyError(
                f"element {el.name!r} is discrete with dt = {sys.dt} s but runs every "
                f"{el.every} × loop step = {Ts} s; give it at {Ts} s, or continuous")
        return _matrices(_as_ss(sys, el.name)), None
    if el.method not in DISCRETISATION_METHODS:
        raise TopologyError(f"element {el.name!r}: unknown discretisation method {el.method!r}, "
                            f"expected one of {', '.join(DISCRETISATION_METHODS)}")
    cont = _matrices(_as_ss(sys, el.name))
    A, B, C, D = cont
    if A.shape[0] == 0:  # a static gain samples to itself by every method
        return cont, cont
    if el.method == "matched":
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise TopologyError(f"element {el.name!r}: 'matched' needs a SISO system, got "
                                f"{sys.noutputs}×{sys.ninputs}")
        tf = sys if isinstance(sys, control.TransferFunction) else control.tf(sys)
        return _matrices(_as_ss(control.sample_system(tf, Ts, method="matched"), el.name)), cont
    method = "bilinear" if el.method == "tustin" else el.method
    with warnings.catch_warnings():
        # a pole far beyond the Nyquist frequency (a Q-filter time constant of 1e-10 s at
        # dt = 0.01 s) makes Tustin's (I - A·Ts/2) singular to working precision: refused, not
        # sampled into a model of round-off
        warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
        try:
            Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), Ts, method=method)
        except scipy.linalg.LinAlgWarning as exc:
            fastest = float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))
            raise TopologyError(
                f"element {el.name!r}: discretising by {el.method!r} at {Ts:g} s is "
                f"ill-conditioned ({exc}); its fastest pole, {fastest:.3g} rad/s, is far beyond "
                f"the Nyquist frequency π/Ts = {math.pi / Ts:.3g} rad/s: use a slower time "
                "constant or rescale the model") from None
    return (Ad, Bd, Cd, Dd), cont


def _check_finite(el: LTIElement, Ts: float, discrete: tuple[np.ndarray, ...],
                  cont: tuple[np.ndarray, ...] | None) -> None:
    """Refuse a model whose matrices overflow: finite but extreme coefficients (a denominator
    term of 1e200) realise or sample to inf/NaN, which the kernel would step silently."""
    for mats, what in ((cont, "its continuous realisation"),
                       (discrete, f"discretised by {el.method!r} at {Ts:g} s, its model")):
        if mats is None:
            continue
        bad = [n for n, m in zip("ABCD", mats, strict=True) if not np.all(np.isfinite(m))]
        if bad:
            biggest = max((float(np.max(np.abs(m[np.isfinite(m)]), initial=0.0))
                           for m in (cont or discrete)), default=0.0)
            raise TopologyError(
                f"element {el.name!r}: {what} has non-finite entries in {', '.join(bad)} "
                f"(coefficients too extreme: the largest finite entry of its continuous "
                f"matrices is {biggest:.3g}); rescale the model (units, time scale) or drop "
                "the negligible terms")


def _eigvals(a: np.ndarray, el: LTIElement, what: str) -> np.ndarray:
    try:
        return np.linalg.eigvals(a)
    except np.linalg.LinAlgError as exc:  # finite but too ill-conditioned to converge
        raise TopologyError(f"element {el.name!r}: the poles of {what} cannot be computed "
                            f"({exc}); its coefficients are too extreme — rescale the "
                            "model") from exc


def _lti_element(el: LTIElement, index: dict[str, int], dt: float,
                 warnings: list[str]) -> _Lti:
    every = el.every
    if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
        raise TopologyError(f"element {el.name!r}: every must be an integer >= 1, got {every!r}")
    every = int(every)
    sys = el.system
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TopologyError(f"element {el.name!r}: system must be a control.StateSpace or "
                            f"TransferFunction, got {type(sys).__name__}")
    if len(el.inputs) != sys.ninputs or len(el.outputs) != sys.noutputs:
        raise TopologyError(f"element {el.name!r}: the system has {sys.ninputs} input(s) and "
                            f"{sys.noutputs} output(s), but {len(el.inputs)} input sum(s) and "
                            f"{len(el.outputs)} output name(s) are wired")
    Ts = every * dt
    if isinstance(el, ScheduledLTIElement):
        return _scheduled_element(el, index, dt, every, warnings)
    (A, B, C, D), cont = _discretise(el, Ts)
    _check_finite(el, Ts, (A, B, C, D), cont)
    if cont is not None and A.shape[0]:
        re_max = float(np.max(_eigvals(cont[0], el, "its continuous model").real))
        z_max = float(np.max(np.abs(_eigvals(A, el, f"its model discretised at {Ts:g} s"))))
        if re_max < 0.0 and z_max > 1.0 + _STABILITY_MARGIN:
            warnings.append(
                f"element {el.name!r}: discretised by {el.method!r} at {Ts:g} s it is unstable "
                f"(max |z| = {z_max:.6g}) although its continuous model is stable "
                f"(max Re s = {re_max:.6g} rad/s)")
    ports = [_port(terms, index, f"element {el.name!r} input {j}")
             for j, terms in enumerate(el.inputs)]
    return _Lti(el.name, A, B, C, D, ports, [index[s] for s in el.outputs], every, cont)


def _scheduled_element(el: ScheduledLTIElement, index: dict[str, int], dt: float, every: int,
                       warnings: list[str]) -> _Lti:
    """A time-varying LTI element: each model realised as :func:`_as_ss` realises a transfer
    function (the companion form of ``delaycomp.blocks.lti.tf_to_ss``) and discretised like an
    LTI element; one model is an LTI element."""
    models = tuple(el.models)
    n_steps = None if el.index is None else np.asarray(el.index).shape
    idx = np.ascontiguousarray(np.asarray(el.index, np.int64)) if el.index is not None else None
    if not models or idx is None or idx.ndim != 1:
        raise TopologyError(f"scheduled element {el.name!r}: needs models and a per-step index, "
                            f"got {len(models)} model(s) and index of shape {n_steps}")
    if idx.size and (idx.min() < 0 or idx.max() >= len(models)):
        raise TopologyError(f"scheduled element {el.name!r}: index out of range 0 … "
                            f"{len(models) - 1}")
    shapes = {(len(num), len(den)) for num, den in models}
    if len(shapes) != 1:
        raise TopologyError(f"scheduled element {el.name!r}: the models must share numerator "
                            f"and denominator lengths (one realisation), found {sorted(shapes)}")
    mats, first = [], None
    Ts = every * dt
    zoh_ab: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    for m, (num, den) in enumerate(models):
        try:
            # exactly the realisation of an LTI block given as num/den (tf_to_ss)
            from ..blocks.lti import tf_to_ss
            A, B, C, D = _matrices(tf_to_ss(num, den))
        except ValueError as exc:  # improper
            raise TopologyError(f"scheduled element {el.name!r}: model {m}: {exc}") from exc
        if m == idx[0] or el.method not in ("zoh", "foh", "bilinear", "tustin",
                                            "backward_diff", "impulse"):
            # the first model (and any 'matched' one) by the LTI element's own path
            lti = _lti_element(LTIElement(el.name, control.ss(A, B, C, D), el.inputs,
                                          el.outputs, el.method, every),
                               index, dt, warnings if m == idx[0] else [])
            mats.append((lti.A, lti.B, lti.C, lti.D))
            if m == idx[0]:
                first = lti
            continue
        key = np.asarray(den, float).tobytes()
        if el.method == "zoh" and key in zoh_ab:
            # ZOH samples [A B] alone (C, D pass through): models sharing a denominator share
            # A_d, B_d — the same numbers cont2discrete returns, without the matrix exponential
            Ad, Bd = zoh_ab[key]
            mats.append((Ad, Bd, C, D))
            continue
        method = "bilinear" if el.method == "tustin" else el.method
        Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), Ts, method=method)
        _check_finite(el, Ts, (Ad, Bd, Cd, Dd), (A, B, C, D))
        if el.method == "zoh":
            zoh_ab[key] = (Ad, Bd)
        mats.append((Ad, Bd, Cd, Dd))
    if len({tuple(a.shape for a in mat) for mat in mats}) != 1:
        raise TopologyError(f"scheduled element {el.name!r}: the models' realisations differ "
                            "in order (a leading zero coefficient?)")
    if len(models) == 1 and el.select is None:
        return first  # constant: exactly the LTI element of that model
    first.models, first.index, first.select = mats, idx, el.select
    return first


def _delay_element(el: DelayElement, index: dict[str, int], dt: float, n_steps: int) -> _Delay:
    tau = np.asarray(el.tau, dtype=float)
    if tau.ndim == 0:
        tau = np.full(n_steps, float(tau))
    if tau.shape != (n_steps,):
        raise TopologyError(f"delay {el.name!r}: tau has shape {tau.shape}, expected a constant "
                            f"or ({n_steps},) (one value per step, s)")
    if not np.all(np.isfinite(tau)) or np.any(tau < 0):
        bad = int(np.argmax(~np.isfinite(tau) | (tau < 0)))
        raise TopologyError(f"delay {el.name!r}: tau[{bad}] = {tau[bad]} s, expected finite >= 0")
    samples = tau / dt
    whole = np.round(samples)
    snap = np.abs(samples - whole) <= _SNAP_RTOL * np.maximum(1.0, whole)
    samples = np.where(snap, whole, samples)
    port = _port(el.input, index, f"delay {el.name!r} input")
    return _Delay(el.name, port, index[el.output], np.ascontiguousarray(samples))


def _static_element(el: StaticElement, index: dict[str, int]) -> _Static:
    if el.kind not in STATIC_KINDS:
        raise TopologyError(f"static element {el.name!r}: unknown kind {el.kind!r}, expected "
                            f"one of {', '.join(STATIC_KINDS)}")
    _, n_par = STATIC_KINDS[el.kind]
    params = tuple(float(p) for p in el.params)
    if len(params) != n_par:
        raise TopologyError(f"static element {el.name!r}: {el.kind} takes {n_par} parameters, "
                            f"got {len(params)}")
    if el.kind == "saturation" and not params[0] <= params[1]:
        raise TopologyError(f"static element {el.name!r}: saturation needs lower <= upper, "
                            f"got {params}")
    port = _port(el.input, index, f"static element {el.name!r} input")
    return _Static(el.name, el.kind, port, index[el.output], params)


def _whole(value, what: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise TopologyError(f"{what} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _rls_element(el: RLSElement, index: dict[str, int], dt: float,
                 n_steps: int) -> list[_Rls | _RlsError]:
    where = f"RLS element {el.name!r}"
    every = _whole(el.every, f"{where}: every", 1)
    first_lag = _whole(el.first_lag, f"{where}: first_lag", 0)
    ar_taps = _whole(el.ar_taps, f"{where}: ar_taps", 0)
    theta_every = _whole(el.theta_every, f"{where}: theta_every", 0)
    regs = el.regressors
    if not isinstance(regs, (tuple, list)) or not regs:
        raise TopologyError(f"{where}: regressors must be a non-empty tuple of "
                            f"(signal sum, n_taps) pairs, got {regs!r}")
    ports, n_taps = [], []
    for r, reg in enumerate(regs):
        if not (isinstance(reg, (tuple, list)) and len(reg) == 2):
            raise TopologyError(f"{where}: regressor {r} must be a (signal sum, n_taps) pair, "
                                f"got {reg!r}")
        ports.append(_port(reg[0], index, f"{where} regressor {r}"))
        n_taps.append(_whole(reg[1], f"{where}: regressor {r} n_taps", 1))
    target = _port(el.target, index, f"{where} target")
    if not target:
        raise TopologyError(f"{where}: the target is an empty signal sum")
    n = sum(n_taps) + ar_taps
    T = every * dt
    if n > MAX_PARAMETERS:
        raise TooManyParametersError(max_parameters_message(
            n, T, what=f"{where} ({' + '.join(map(str, n_taps))} taps"
                       f"{f' + {ar_taps} ARX taps' if ar_taps else ''})", every=every))
    try:
        check_rls_settings(n, forgetting=el.forgetting, p0=el.p0, theta0=el.theta0,
                           trace_cap=el.trace_cap, dead_zone=el.dead_zone,
                           freeze_above=el.freeze_above, what=where)
        algorithm = resolve_algorithm(
            el.algorithm, n, forgetting=el.forgetting, trace_cap=el.trace_cap,
            dead_zone=el.dead_zone, freeze_above=el.freeze_above,
            fir=len(n_taps) == 1 and ar_taps == 0, what=where)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, TopologyError):
            raise
        raise TopologyError(str(exc)) from exc
    n_samples = -(-n_steps // every)  # estimator samples in the run
    hist_rows = -(-n_samples // theta_every) if theta_every else 0
    if hist_rows * n > RLS_HISTORY_LIMIT:
        least = -(-n_samples * n // RLS_HISTORY_LIMIT)
        raise TopologyError(f"{where}: theta_every = {theta_every} keeps {hist_rows} records of "
                            f"{n} parameters ({hist_rows * n * 8 / 1e6:.0f} MB), more than "
                            f"{RLS_HISTORY_LIMIT} values; use theta_every >= {least} (or 0: "
                            f"final θ only)")
    theta0 = (np.zeros(n) if el.theta0 is None
              else np.array(el.theta0, dtype=float).reshape(n))
    y_hat = index[el.y_hat]
    tau_hat = index[el.tau_hat] if el.tau_hat is not None else None
    if el.tau_confidence is not None and tau_hat is None:
        raise TopologyError(f"{where}: tau_confidence needs tau_hat (it is the confidence of "
                            "the delay estimate)")
    tau_conf = index[el.tau_confidence] if el.tau_confidence is not None else None
    lam_out = index[el.forgetting_out] if el.forgetting_out is not None else None
    sigma0 = 0.0
    if el.sigma0 is not None:
        # RLSWVF: λ(m) = 1 − e²/(Σ₀ (1 + φᵀPφ)) clamped to [forgetting_min, 1]
        if isinstance(el.sigma0, bool) or not (isinstance(el.sigma0, (int, float))
                                                and 0.0 < el.sigma0 < math.inf):
            raise TopologyError(f"{where}: sigma0 = {el.sigma0!r}, expected a finite Σ₀ > 0 "
                                "(or None: constant forgetting)")
        if isinstance(el.forgetting_min, bool) or not (
                isinstance(el.forgetting_min, (int, float)) and 0.0 < el.forgetting_min <= 1.0):
            raise TopologyError(f"{where}: forgetting_min = {el.forgetting_min!r}, expected "
                                "in (0, 1]")
        if algorithm == "fast":
            raise TopologyError(f"{where}: the variable forgetting law (sigma0 = "
                                f"{el.sigma0:g}) needs algorithm exact: the fast transversal "
                                "filter's shift structure holds for one constant λ only")
        sigma0 = float(el.sigma0)
    node = _Rls(
        name=el.name, ports=ports, n_taps=n_taps, target=target,
        outputs=[y_hat] + ([tau_hat] if tau_hat is not None else [])
        + ([tau_conf] if tau_conf is not None else [])
        + ([lam_out] if lam_out is not None else []), y_hat=y_hat,
        tau_hat=tau_hat, tau_confidence=tau_conf, forgetting_out=lam_out, sigma0=sigma0,
        forgetting_min=float(el.forgetting_min) if el.sigma0 is not None else 0.0,
        every=every, first_lag=first_lag, ar_taps=ar_taps,
        forgetting=float(el.forgetting), p0=float(el.p0), theta0=theta0,
        trace_cap=math.inf if el.trace_cap is None else float(el.trace_cap),
        dead_zone=float(el.dead_zone),
        freeze_above=math.inf if el.freeze_above is None else float(el.freeze_above),
        theta_every=theta_every, hist_rows=hist_rows, algorithm=algorithm)
    if el.error is None:
        return [node]
    # error = target − y_hat, as one sum: the kernel's update computes the same sum
    return [node, _RlsError(f"{el.name}/error", el.name, [*target, (y_hat, -1.0)],
                            index[el.error])]


def _bank_element(el: DelayBankElement, index: dict[str, int], dt: float) -> _Bank:
    where = f"delay bank {el.name!r}"
    n_grid = _whole(el.n_grid, f"{where}: n_grid", 2)
    step = _whole(el.grid_step, f"{where}: grid_step", 1)
    sep = _whole(el.separation, f"{where}: separation", 0)
    span = _whole(el.span, f"{where}: span", 1)
    checks = [("forgetting", el.forgetting, 0.0 < el.forgetting < 1.0, "in (0, 1)"),
              ("hysteresis", el.hysteresis, 0.0 <= el.hysteresis < 1.0, "in [0, 1)"),
              ("excitation_rate", el.excitation_rate,
               0.0 < el.excitation_rate < math.inf, "finite > 0"),
              ("hold_below", el.hold_below, 0.0 <= el.hold_below <= 1.0, "in [0, 1]"),
              ("tau_initial", el.tau_initial,
               0.0 <= el.tau_initial <= (n_grid - 1) * step * dt * (1 + 1e-12),
               f"in [0, {(n_grid - 1) * step * dt:g}] s (the grid)")]
    for what, value, ok, expected in checks:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not ok:
            raise TopologyError(f"{where}: {what} = {value!r}, expected {expected}")
    gains = {"fitted": kernel.BANK_GAIN_FITTED, "nominal": kernel.BANK_GAIN_NOMINAL}
    if el.gain not in gains:
        raise TopologyError(f"{where}: gain = {el.gain!r}, expected one of {', '.join(gains)}")
    lam = float(el.forgetting)
    rate = float(el.excitation_rate) * dt
    with np.errstate(over="ignore", under="ignore"):
        e0 = float(np.float64(rate) * rate / (1.0 - lam))  # overflows to inf, does not raise
    if not 0.0 < e0 < math.inf:
        raise TopologyError(f"{where}: excitation_rate = {el.excitation_rate!r} gives an "
                            f"excitation scale E0 = {e0:g} (with dt = {dt:g} s, forgetting = "
                            f"{lam:g}); expected a rate whose window energy is a positive "
                            "finite number")
    s0 = float(el.tau_initial) / dt
    if abs(s0 - round(s0)) <= _SNAP_RTOL * max(1.0, round(s0)):
        s0 = float(round(s0))
    x = _port(el.input, index, f"{where} input")
    y = _port(el.target, index, f"{where} target")
    if not y:
        raise TopologyError(f"{where}: the target is an empty signal sum")
    return _Bank(name=el.name, port=x, target=y, outputs=[index[s] for s in el.outputs],
                 n_grid=n_grid, grid_step=step, separation=sep, gain=gains[el.gain], span=span,
                 par=(lam, float(el.hysteresis), e0, float(el.hold_below), s0, dt))


# ------------------------------------------------------------------------------------------------
# Algebraic loops
# ------------------------------------------------------------------------------------------------


def _merge_lti(members: list[_Lti], name: str, which: str = "discrete") -> _Lti:
    """Merge LTI elements whose outputs feed each other through ``D`` into one element.

    With stacked states ``x``, stacked member outputs ``s`` (the internal signals), stacked
    member inputs ``u = G s + H e`` (``e``: the external signals read) and block-diagonal
    ``A, B, C, D``::

        s  = C x + D u        →  s  = M (C x + D H e),   M = (I − D G)⁻¹
        x⁺ = A x + B u        →  x⁺ = (A + B G M C) x + B (H + G M D H) e

    ``which="continuous"`` merges the continuous models instead (for the loop check). The merged
    element has one port per external signal, gain 1 (the gains live in ``H``).

    Raises
    ------
    TopologyError
        ``I − D G`` is singular: the loop is ill-posed (no unique solution).
    """
    mats = [m.cont if which == "continuous" else (m.A, m.B, m.C, m.D) for m in members]
    out_pos: dict[int, int] = {}
    for m in members:
        for sig in m.outputs:
            out_pos[sig] = len(out_pos)
    ext: list[int] = []
    for m in members:
        for port in m.ports:
            for sig, _ in port:
                if sig not in out_pos and sig not in ext:
                    ext.append(sig)
    ext_pos = {sig: i for i, sig in enumerate(ext)}
    n_u = sum(len(m.ports) for m in members)
    G = np.zeros((n_u, len(out_pos)))
    H = np.zeros((n_u, len(ext)))
    row = 0
    for m in members:
        for port in m.ports:
            for sig, gain in port:
                if sig in out_pos:
                    G[row, out_pos[sig]] += gain
                else:
                    H[row, ext_pos[sig]] += gain
            row += 1
    A, B, C, D = (_block_diag([mat[i] for mat in mats]) for i in range(4))
    M = np.eye(len(out_pos)) - D @ G
    if len(out_pos) and np.linalg.cond(M) > _ILL_POSED_COND:
        raise TopologyError(f"ill-posed algebraic loop through {name}: I − D·G is singular "
                            f"(the feedthrough gains around the loop sum to 1)")
    MC = np.linalg.solve(M, C)
    MDH = np.linalg.solve(M, D @ H)
    merged = _Lti(name, A + B @ G @ MC, B @ (H + G @ MDH), MC, MDH,
                  [[(sig, 1.0)] for sig in ext], list(out_pos), members[0].every)
    return merged


def _merge_scheduled(members: list[_Lti], name: str) -> _Lti:
    """:func:`_merge_lti`, once per model when one member is scheduled (a DOB whose Q follows
    the plant, docs/methods/online_nmp_dob.md): the merged element is scheduled with that
    member's step index; its step-0 model is the merge of the members as they are, so a
    schedule whose models are all equal merges to exactly the LTI merge."""
    merged = _merge_lti(members, name)
    varying = [j for j, m in enumerate(members) if m.models is not None]
    if not varying:
        return merged
    j = varying[0]
    sched = members[j]
    models = []
    for A, B, C, D in sched.models:
        one = dataclasses.replace(sched, A=A, B=B, C=C, D=D, models=None, index=None,
                                  select=None)
        m = _merge_lti([*members[:j], one, *members[j + 1:]], name)
        models.append((m.A, m.B, m.C, m.D))
    merged.models, merged.index, merged.select = models, sched.index, sched.select
    return merged


def _block_diag(blocks: list[np.ndarray]) -> np.ndarray:
    rows = sum(b.shape[0] for b in blocks)
    cols = sum(b.shape[1] for b in blocks)
    out = np.zeros((rows, cols))
    r = c = 0
    for b in blocks:
        out[r:r + b.shape[0], c:c + b.shape[1]] = b
        r += b.shape[0]
        c += b.shape[1]
    return out


def _dependencies(elements: list, n_exo: int) -> list[set[int]]:
    producer: dict[int, int] = {}
    for i, el in enumerate(elements):
        for sig in (el.outputs if isinstance(el, (_Lti, _Rls, _Bank)) else [el.output]):
            producer[sig] = i
    deps: list[set[int]] = []
    for el in elements:
        if isinstance(el, _Lti):
            ports = [el.ports[j] for j in el.feedthrough_inputs()]
        elif isinstance(el, _Delay):
            ports = [el.port] if el.feedthrough else []
        elif isinstance(el, _Rls):
            # the prediction reads tap 0 (the current sample) iff first_lag == 0; never the
            # target (the update reads it after all outputs)
            ports = el.ports if el.feedthrough else []
        else:  # static, RLS error, delay bank (y_delayed may read sample k of its input)
            ports = [el.port]
        deps.append({producer[sig] for port in ports for sig, _ in port if sig >= n_exo})
    return deps


def _cycle_path(start: int, members: set[int], deps: list[set[int]]) -> list[int]:
    """A shortest data-flow cycle through ``start`` inside one strongly connected component."""
    # BFS along "feeds" edges (producer → consumer) from start back to start
    feeds = {i: [j for j in members if i in deps[j]] for i in members}
    parent = {start: -1}
    queue = [start]
    while queue:
        nxt = []
        for i in queue:
            for j in sorted(feeds[i]):
                if j == start:
                    path = [i]
                    while parent[path[-1]] != -1:
                        path.append(parent[path[-1]])
                    return [*path[::-1], start]
                if j not in parent:
                    parent[j] = i
                    nxt.append(j)
        queue = nxt
    return [start, start]  # unreachable for a true SCC member


def _describe(el: _Lti | _Delay | _Static | _Rls | _RlsError | _Bank) -> str:
    if isinstance(el, _Delay):
        return f"delay {el.name!r} (tau < dt)"
    if isinstance(el, _Static):
        return f"static {el.kind} {el.name!r}"
    if isinstance(el, _Rls):
        return (f"RLS estimator {el.name!r} (its prediction reads the regressors' current "
                f"sample; first_lag = 1 removes that)")
    if isinstance(el, _RlsError):
        return f"the error output of RLS estimator {el.owner!r} (target − y_hat)"
    if isinstance(el, _Bank):
        return f"delay bank {el.name!r} (its delayed output may read the current sample)"
    return f"LTI {el.name!r}"


def _order(elements: list, n_exo: int) -> list:
    """Evaluation order; algebraic loops of LTI elements merged, any other one refused."""
    n = len(elements)
    deps = _dependencies(elements, n_exo)
    if n == 0:
        return []
    rows = [i for i in range(n) for _ in deps[i]]
    cols = [j for i in range(n) for j in deps[i]]
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    n_comp, labels = connected_components(graph, directed=True, connection="strong")
    comps: list[list[int]] = [[] for _ in range(n_comp)]
    for i in range(n):
        comps[labels[i]].append(i)

    nodes: list = []  # one per component, a merged element for an algebraic loop
    for members in comps:
        if len(members) == 1 and members[0] not in deps[members[0]]:
            nodes.append(elements[members[0]])
            continue
        bad = [i for i in members if not isinstance(elements[i], _Lti)]
        if bad:
            path = _cycle_path(bad[0], set(members), deps)
            cycle = " → ".join(elements[i].name for i in path)
            raise TopologyError(
                f"algebraic loop {cycle}: it passes through "
                f"{', '.join(_describe(elements[i]) for i in bad)}, which cannot be solved at "
                f"build time; break it with a delay of at least dt or a strictly proper block")
        varying = [elements[i].name for i in members if elements[i].models is not None]
        if len(varying) > 1:
            # the merged models would be every combination of the members' models
            raise TopologyError(
                f"algebraic loop through the time-varying element(s) {', '.join(varying)}: "
                f"{' → '.join(elements[i].name for i in members)}; at most one scheduled model "
                "with feedthrough can be part of one (make the others strictly proper)")
        rates = {elements[i].every for i in members}
        if len(rates) > 1:
            raise TopologyError(
                "algebraic loop between elements of different rates: "
                + ", ".join(f"{elements[i].name!r} (every {elements[i].every})" for i in members))
        group = [elements[i] for i in members]
        nodes.append(_merge_scheduled(group, "+".join(g.name for g in group)))

    # Kahn on the condensation; ties go to the earliest element of the diagram (stable order)
    comp_deps = [{labels[j] for i in members for j in deps[i]} - {c}
                 for c, members in enumerate(comps)]
    users: list[list[int]] = [[] for _ in range(n_comp)]
    for c, ds in enumerate(comp_deps):
        for d in ds:
            users[d].append(c)
    missing = [len(ds) for ds in comp_deps]
    ready = [(min(comps[c]), c) for c in range(n_comp) if missing[c] == 0]
    heapq.heapify(ready)
    ordered = []
    while ready:
        _, c = heapq.heappop(ready)
        ordered.append(nodes[c])
        for u in users[c]:
            missing[u] -= 1
            if missing[u] == 0:
                heapq.heappush(ready, (min(comps[u]), u))
    return ordered


# ------------------------------------------------------------------------------------------------
# Loop stability check (delay-free diagrams)
# ------------------------------------------------------------------------------------------------


def _loop_stability_warning(elements: list, dt: float, warnings: list[str]) -> None:
    """Warn when sampling destabilises a delay-free loop that is stable in continuous time.

    Runs only when every delay is zero, every LTI element was given continuous and all run at
    the loop rate (otherwise there is no single continuous/discrete pair to compare). Zero
    delays and static elements enter as unit gains (small-signal: a saturation inside its
    limits).
    """
    if any(isinstance(el, (_Rls, _RlsError, _Bank)) for el in elements):
        return  # an adaptive element has no fixed linearisation to compare
    lti = [el for el in elements if isinstance(el, _Lti)]
    if not lti or any(el.cont is None or el.every != 1 for el in lti):
        return
    if any(isinstance(el, _Delay) and np.any(el.samples != 0) for el in elements):
        return
    one = np.ones((1, 1))
    e0, e1 = np.zeros((0, 0)), np.zeros((0, 1))
    members = []
    for el in elements:
        if isinstance(el, _Lti):
            members.append(el)
        else:
            unit = (e0, e1, e1.T, one)
            members.append(_Lti(el.name, *unit, [el.port], [el.output], 1, unit))
    try:
        cont = _merge_lti(members, "loop", which="continuous")
        disc = _merge_lti(members, "loop")
    except TopologyError:
        return  # an ill-posed loop is reported by the ordering, with its elements' names
    if cont.A.shape[0] == 0:
        return
    re_max = float(np.max(np.linalg.eigvals(cont.A).real))
    z_max = float(np.max(np.abs(np.linalg.eigvals(disc.A))))
    if re_max < 0.0 and z_max > 1.0 + _STABILITY_MARGIN:
        warnings.append(
            f"discretisation at dt = {dt:g} s destabilises the loop: the continuous closed loop "
            f"is stable (max Re s = {re_max:.6g} rad/s) but the sampled one is not "
            f"(max |z| = {z_max:.6g})")


# ------------------------------------------------------------------------------------------------
# Flattening
# ------------------------------------------------------------------------------------------------


def _fold_stateless(ordered: list) -> list:
    """Replace each stateless LTI element (a gain or summing junction, nx = 0) by static sums.

    ``y_r = Σ_m D[r, m] Σ_t g_t s_t`` becomes one port ``Σ_m Σ_t (D[r, m] g_t) s_t`` per output,
    evaluated by the kernel's cheapest branch and skipped by the state update. Done after the
    ordering, so an algebraic loop through such a gain is still merged, not refused.
    """
    out = []
    for el in ordered:
        if (not isinstance(el, _Lti) or el.A.shape[0] or el.every != 1
                or el.models is not None):
            out.append(el)
            continue
        for r, sig in enumerate(el.outputs):
            port = [(s, g * float(el.D[r, m]))
                    for m, terms in enumerate(el.ports) if el.D[r, m] != 0.0
                    for s, g in terms]
            out.append(_Static(el.name, "sum", port, sig, ()))
    return out


def _flatten(ordered: list, diagram: Diagram, names: list[str], exo: np.ndarray,
             record_idx: np.ndarray, warnings: tuple[str, ...], dt: float,
             n_steps: int) -> CompiledLoop:
    port_ptr = [0]
    term_sig: list[int] = []
    term_gain: list[float] = []

    def add_port(port: _Port) -> int:
        for sig, gain in port:
            term_sig.append(sig)
            term_gain.append(gain)
        port_ptr.append(len(term_sig))
        return len(port_ptr) - 2

    order_kind, order_idx = [], []
    lti_rows, lti_mat, lti_out = [], [], []
    n_xu = n_mat = 0
    dl_rows, dl_samples = [], []
    n_buf = n_samples = 0
    st_rows, st_par = [], []
    rl_rows, rl_reg, rl_par, rl_theta0, rl_p0, rl_names = [], [], [], [], [], []
    rl_row_of: dict[str, int] = {}
    n_p = n_w = n_rbuf = n_hist = n_hrows = 0
    sc_rows, sc_mat, sc_idx = [], [], []
    n_sc_mat = 0
    selections = []  # (schedule row, ZeroSelection): filled in once the RLS rows exist
    bk_rows, bk_par, bk_names = [], [], []
    n_bbuf = n_bacc = 0

    for el in _fold_stateless(ordered):
        if isinstance(el, _Lti):
            nx, nu, ny = el.A.shape[0], el.B.shape[1], el.C.shape[0]
            ft_cols = el.feedthrough_inputs()
            row = np.zeros(kernel.LTI_NCOL, np.int64)
            row[kernel.LTI_EVERY] = el.every
            row[kernel.LTI_NX], row[kernel.LTI_NU], row[kernel.LTI_NY] = nx, nu, ny
            row[kernel.LTI_XU] = n_xu
            row[kernel.LTI_AB] = n_mat
            row[kernel.LTI_CD] = n_mat + nx * (nx + nu)
            if el.models is not None:
                if el.index.shape != (n_steps,):
                    raise TopologyError(f"scheduled element {el.name!r}: index has shape "
                                        f"{el.index.shape}, expected ({n_steps},)")
                size = (nx + ny) * (nx + nu)
                sc = np.zeros(kernel.SCHED_NCOL, np.int64)
                sc[kernel.SCHED_DST], sc[kernel.SCHED_SIZE] = n_mat, size
                sc[kernel.SCHED_MAT] = n_sc_mat
                sc[kernel.SCHED_IDX] = len(sc_idx) * n_steps
                for A, B, C, D in el.models:
                    sc_mat.append(np.concatenate([np.hstack([A, B]).ravel(),
                                                  np.hstack([C, D]).ravel()]).astype(float))
                    n_sc_mat += size
                sc_idx.append(el.index)
                sc_rows.append(sc)
                if el.select is not None:
                    selections.append((sc, el.select, len(el.models), ny, nx + nu, nu,
                                       row[kernel.LTI_XU]))
            for m in (np.hstack([el.A, el.B]), np.hstack([el.C, el.D])):
                lti_mat.append(np.ascontiguousarray(m, dtype=float).ravel())
                n_mat += m.size
            ports = [add_port(p) for p in el.ports]
            row[kernel.LTI_PORT] = ports[0] if ports else len(port_ptr) - 1
            row[kernel.LTI_OUT] = len(lti_out)
            row[kernel.LTI_FT] = bool(ft_cols)
            # inputs gathered for D u are final (their producers ran first) only on D's nonzero
            # columns; any other input is gathered again after all outputs, for the update
            row[kernel.LTI_LATE] = len(ft_cols) < nu
            lti_out.extend(el.outputs)
            n_xu += nx + nu
            order_kind.append(kernel.KIND_LTI)
            order_idx.append(len(lti_rows))
            lti_rows.append(row)
        elif isinstance(el, _Delay):
            row = np.zeros(kernel.DELAY_NCOL, np.int64)
            length = math.ceil(float(el.samples.max())) + 2
            row[kernel.DELAY_PORT] = add_port(el.port)
            row[kernel.DELAY_OUT] = el.output
            row[kernel.DELAY_BUF], row[kernel.DELAY_LEN] = n_buf, length
            # a constant delay stores one value (stride 0): no per-step schedule to stream
            const = bool(np.all(el.samples == el.samples[0]))
            row[kernel.DELAY_S] = n_samples
            row[kernel.DELAY_STRIDE] = 0 if const else 1
            row[kernel.DELAY_FT] = el.feedthrough
            n_buf += length
            dl_samples.append(el.samples[:1] if const else el.samples)
            n_samples += dl_samples[-1].size
            order_kind.append(kernel.KIND_DELAY)
            order_idx.append(len(dl_rows))
            dl_rows.append(row)
        elif isinstance(el, _Rls):
            n = el.n
            row = np.zeros(kernel.RLS_NCOL, np.int64)
            row[kernel.RLS_EVERY], row[kernel.RLS_N] = el.every, n
            row[kernel.RLS_TARGET] = add_port(el.target)
            row[kernel.RLS_YHAT] = el.y_hat
            if el.tau_hat is not None:
                row[kernel.RLS_TAU], row[kernel.RLS_TAU_N] = el.tau_hat, el.n_taps[0]
            row[kernel.RLS_TAUC] = -1 if el.tau_confidence is None else el.tau_confidence
            row[kernel.RLS_LAMO] = -1 if el.forgetting_out is None else el.forgetting_out
            row[kernel.RLS_LAG0] = el.first_lag
            # blocks and the row stride padded to 8 doubles: with a 64-byte aligned store every
            # row of P starts on a cache line
            n_pad = -(-n // 8) * 8
            row[kernel.RLS_P], row[kernel.RLS_LD], row[kernel.RLS_W] = n_p, n_pad, n_w
            fast = el.algorithm == "fast"
            row[kernel.RLS_ALG] = kernel.RLS_FAST if fast else kernel.RLS_EXACT
            row[kernel.RLS_REG] = len(rl_reg)
            # delay lines: the regressors at lags first_lag …, then −target at lags 1 … ar_taps
            lines = [(p, nt, el.first_lag) for p, nt in zip(el.ports, el.n_taps, strict=True)]
            if el.ar_taps:
                lines.append(([(sig, -gain) for sig, gain in el.target], el.ar_taps, 1))
            phi_at = 0
            for port, taps, lag in lines:
                reg = np.zeros(kernel.REG_NCOL, np.int64)
                reg[kernel.REG_PORT] = add_port(port)
                reg[kernel.REG_N] = taps
                # lag 0: sample k is pushed before the read, window[0] = x(m);
                # lag >= 1: pushed after the update, window[0] = x(m−1) at the read
                length = taps if lag == 0 else taps + lag - 1
                if fast:
                    length += 1  # the fast form also reads x(m−n), the sample leaving φ
                reg[kernel.REG_LEN], reg[kernel.REG_BUF] = length, n_rbuf
                reg[kernel.REG_READ] = 0 if lag == 0 else lag - 1
                reg[kernel.REG_LATE] = lag > 0
                reg[kernel.REG_PHI] = phi_at
                phi_at += taps
                n_rbuf += 2 * length
                rl_reg.append(reg)
            row[kernel.RLS_NREG] = len(lines)
            row[kernel.RLS_PAR] = len(rl_par)
            rl_par.extend((el.forgetting, el.trace_cap, el.dead_zone, el.freeze_above,
                           el.every * dt, el.p0, el.sigma0, el.forgetting_min))
            row[kernel.RLS_HIST], row[kernel.RLS_HROW] = n_hist, n_hrows
            row[kernel.RLS_HEVERY], row[kernel.RLS_HMAX] = el.theta_every, el.hist_rows
            n_p += (3 if fast else n) * n_pad  # fast: the vectors a, b, k̃; exact: P
            n_w += n_pad
            n_hist += el.hist_rows * n
            n_hrows += el.hist_rows
            rl_theta0.append(np.concatenate([el.theta0, np.zeros(n_pad - n)]))
            rl_p0.append(el.p0)
            rl_names.append(el.name)
            rl_row_of[el.name] = len(rl_rows)
            order_kind.append(kernel.KIND_RLS)
            order_idx.append(len(rl_rows))
            rl_rows.append(row)
        elif isinstance(el, _Bank):
            row = np.zeros(kernel.BANK_NCOL, np.int64)
            row[kernel.BANK_X] = add_port(el.port)
            row[kernel.BANK_TARGET] = add_port(el.target)
            (row[kernel.BANK_YD], row[kernel.BANK_TAU], row[kernel.BANK_CONF],
             row[kernel.BANK_HELD]) = el.outputs
            row[kernel.BANK_N], row[kernel.BANK_STEP] = el.n_grid, el.grid_step
            row[kernel.BANK_SEP] = el.separation
            row[kernel.BANK_GAIN] = el.gain
            row[kernel.BANK_SPAN] = el.span
            # x(k − d_max − span) is read for the last candidate's increment; the target's
            # ring (same length) follows x's
            length = (el.n_grid - 1) * el.grid_step + el.span + 1
            row[kernel.BANK_BUF], row[kernel.BANK_LEN] = n_bbuf, length
            row[kernel.BANK_ACC] = n_bacc
            row[kernel.BANK_PAR] = len(bk_par)
            bk_par.extend(el.par)
            n_bbuf += 2 * length
            n_bacc += kernel.BANK_ACC_STRIDE * el.n_grid
            bk_names.append(el.name)
            order_kind.append(kernel.KIND_DELAY_BANK)
            order_idx.append(len(bk_rows))
            bk_rows.append(row)
        elif isinstance(el, _RlsError):
            j = rl_row_of[el.owner]  # ordered after its estimator (it reads y_hat)
            rl_rows[j][kernel.RLS_ERR_PORT] = add_port(el.port)
            rl_rows[j][kernel.RLS_ERR] = el.output
            order_kind.append(kernel.KIND_RLS_ERROR)
            order_idx.append(j)
        else:
            row = np.zeros(kernel.STATIC_NCOL, np.int64)
            row[kernel.STATIC_KIND] = (kernel.STATIC_SUM if el.kind == "sum"
                                   else STATIC_KINDS[el.kind][0])
            row[kernel.STATIC_PORT] = add_port(el.port)
            row[kernel.STATIC_OUT] = el.output
            row[kernel.STATIC_PAR] = len(st_par)
            st_par.extend(el.params)
            order_kind.append(kernel.KIND_STATIC)
            order_idx.append(len(st_rows))
            st_rows.append(row)

    for sc, sel, n_models, n_out, n_in, n_u, xu_off in selections:
        # a model chosen at run time from the estimated zero −θ[b]/θ[a] (ZeroSelection)
        if sel.rls not in rl_row_of:
            raise TopologyError(f"zero selection reads the RLS element {sel.rls!r}, which is "
                                "not in the diagram")
        rl = rl_rows[rl_row_of[sel.rls]]
        if not (0 <= sel.a < rl[kernel.RLS_N] and 0 <= sel.b < rl[kernel.RLS_N]):
            raise TopologyError(f"zero selection: θ positions {sel.a}, {sel.b} outside the "
                                f"{rl[kernel.RLS_N]} parameters of {sel.rls!r}")
        if not (sel.ratio > 1.0 and sel.z_ref > 0.0 and 0 <= sel.m_ref < n_models
                and sel.every >= 1 and sel.start >= 1):
            raise TopologyError(f"zero selection: bad grid or rate {sel!r}")
        sc[kernel.SCHED_MODE] = 1
        sc[kernel.SCHED_TA] = rl[kernel.RLS_W] + sel.a
        sc[kernel.SCHED_TB] = rl[kernel.RLS_W] + sel.b
        sc[kernel.SCHED_EVERY], sc[kernel.SCHED_START] = sel.every, sel.start
        sc[kernel.SCHED_ZSIG] = names.index(sel.z_hat)
        sc[kernel.SCHED_PAR] = n_sc_mat
        sc[kernel.SCHED_GAIN] = int(bool(sel.gain))
        sc[kernel.SCHED_CD] = sc[kernel.SCHED_SIZE] - n_out * n_in
        sc[kernel.SCHED_BUMPLESS] = int(bool(sel.bumpless))
        sc[kernel.SCHED_XU], sc[kernel.SCHED_NX] = xu_off, n_in - n_u
        sc_mat.append(np.array([sel.z_ref, math.log(sel.ratio), float(sel.m_ref),
                                float(n_models - 1)]))
        n_sc_mat += 4

    def table(rows: list, ncol: int) -> np.ndarray:
        return np.ascontiguousarray(np.array(rows, np.int64).reshape(len(rows), ncol))

    def floats(parts: list) -> np.ndarray:
        return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(0))

    return CompiledLoop(
        dt=dt,
        n_steps=n_steps,
        signal_names=tuple(names),
        record=dict(diagram.record),
        order=tuple(el.name for el in ordered),
        warnings=warnings,
        compile_s=0.0,
        # an infinite bound still stops on inf/NaN: |inf| <= max float is false
        divergence_bound=min(float(diagram.divergence_bound), float(np.finfo(float).max)),
        exo=np.ascontiguousarray(exo),
        order_kind=np.asarray(order_kind, np.int64),
        order_idx=np.asarray(order_idx, np.int64),
        # index-only arrays are unsigned: numba then skips its negative-index wraparound
        port_ptr=np.asarray(port_ptr, np.uint64),
        term_sig=np.asarray(term_sig, np.uint64),
        term_gain=np.asarray(term_gain, np.float64),
        lti=LTITables(table(lti_rows, kernel.LTI_NCOL), floats(lti_mat),
                      np.asarray(lti_out, np.uint64), n_xu),
        delay=DelayTables(table(dl_rows, kernel.DELAY_NCOL), floats(dl_samples), n_buf),
        static=StaticTables(table(st_rows, kernel.STATIC_NCOL), np.asarray(st_par, np.float64)),
        record_idx=record_idx,
        rls=RLSTables(table(rl_rows, kernel.RLS_NCOL), table(rl_reg, kernel.REG_NCOL),
                      np.asarray(rl_par, np.float64), floats(rl_theta0),
                      np.asarray(rl_p0, np.float64), tuple(rl_names), n_p, n_w, n_rbuf, n_hist,
                      n_hrows),
        schedules=ScheduleTables(table(sc_rows, kernel.SCHED_NCOL), floats(sc_mat),
                                 np.ascontiguousarray(np.concatenate(sc_idx) if sc_idx
                                                      else np.zeros(0, np.int64), np.int64)),
        banks=BankTables(table(bk_rows, kernel.BANK_NCOL), np.asarray(bk_par, np.float64),
                         tuple(bk_names), n_bbuf, n_bacc),
    )
