"""The block diagram handed from the loop builder to the compiler.

A :class:`Diagram` is a flat list of *elements* wired by named *signals*. It is what the blocks of a
scenario (plant, controller, delays, compensators) turn into; the simulator knows elements, never
blocks. There are four element families:

* :class:`LTIElement` — any linear time-invariant system (continuous: discretised at build time by
  its own method; or already discrete). Plants, controllers, Q-filters, models, sums and gains.
* :class:`DelayElement` — a transport delay with a per-step schedule tau[k] (seconds).
* :class:`StaticElement` — a memoryless nonlinearity (saturation).
* :class:`RLSElement` — an online recursive-least-squares estimator (thesis ch. 4.3) over tapped
  delay lines of its inputs, with its prediction, error and delay estimate as output signals.
* :class:`DelayBankElement` — an online delay estimator (thesis Fig 3.4): a bank of one-gain
  models over a grid of candidate delays, its delay estimate, confidence and hold flag, and its
  input delayed by the estimate.

Exogenous signals (reference, disturbances, noise) are open-loop: they are sampled into arrays
before the kernel runs. Every element input is a weighted sum of signals (:class:`Term`), so
summing junctions need no element of their own.

Algebraic loops: a cycle through the feedthrough (D ≠ 0) of LTI elements only is solved exactly at
compile time; a cycle through a delay with tau < dt or a static nonlinearity is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # python-control is imported where a system is made, not to read a scenario
    import control

__all__ = [
    "DISCRETISATION_METHODS",
    "DelayBankElement",
    "DelayElement",
    "Diagram",
    "Element",
    "LTIElement",
    "RLSElement",
    "StaticElement",
    "Term",
    "signal_sum",
    "summing_element",
]

#: Discretisation methods an LTI element may ask for (python-control / scipy names).
DISCRETISATION_METHODS = ("zoh", "foh", "tustin", "bilinear", "backward_diff", "impulse", "matched")


@dataclass(frozen=True)
class Term:
    """``gain * signal``: one term of an element input."""

    signal: str
    gain: float = 1.0


def signal_sum(*terms: str | tuple[str, float] | Term) -> tuple[Term, ...]:
    """Build an input sum: ``signal_sum("r", ("y_meas", -1.0))`` is r − y_meas."""
    out = []
    for t in terms:
        if isinstance(t, Term):
            out.append(t)
        elif isinstance(t, str):
            out.append(Term(t))
        else:
            out.append(Term(t[0], float(t[1])))
    return tuple(out)


def summing_element(name: str, terms: tuple[Term, ...], output: str | None = None) -> LTIElement:
    """A stateless element whose output (default: a signal named like the element) is the sum of
    ``terms``: lets a sum be a named signal (to record it, or to feed several elements); the
    compiler turns it into a static sum."""
    import control  # here, not at the top: `validate --no-build` never loads python-control

    sys = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)))
    return LTIElement(name, sys, (tuple(terms),), (output if output is not None else name,))


@dataclass(frozen=True)
class LTIElement:
    """A linear time-invariant system in the loop.

    Parameters
    ----------
    name : str
        Unique element name, e.g. ``"plant"`` or ``"dob/q_filter"``; used in error messages.
    system : control.StateSpace or control.TransferFunction
        Continuous (``dt == 0``, discretised at compile time with ``method``) or discrete with a
        sample time equal to ``every * loop dt``.
    inputs : tuple of tuple of Term
        One signal sum per system input.
    outputs : tuple of str
        One signal name per system output.
    method : str
        Discretisation method for a continuous system (see :data:`DISCRETISATION_METHODS`).
    every : int
        The element runs at ``every * dt``: its input is sampled and its output updated on steps
        ``k % every == 0`` and held in between (a slower block inside a faster loop).
    """

    name: str
    system: control.LTI
    inputs: tuple[tuple[Term, ...], ...]
    outputs: tuple[str, ...]
    method: str = "zoh"
    every: int = 1


@dataclass(frozen=True)
class DelayElement:
    """A transport delay ``out(t) = in(t - tau(t))``.

    ``tau`` is a per-step array (seconds, length n_steps) or a constant. The value at a fractional
    delay is linearly interpolated between the two neighbouring stored samples; a whole-sample
    delay is exact. The buffer holds ``ceil(max tau / dt) + 2`` samples, and a read never reaches a
    sample later than the current step (never the future). Before t = tau the output is the
    input's initial value, 0.
    """

    name: str
    input: tuple[Term, ...]
    output: str
    tau: float | np.ndarray


@dataclass(frozen=True)
class StaticElement:
    """A memoryless nonlinearity ``out = f(in)``; kinds: ``"saturation"`` (params: lower, upper)."""

    name: str
    kind: str
    input: tuple[Term, ...]
    output: str
    params: tuple[float, ...] = ()


@dataclass(frozen=True)
class RLSElement:
    """An online RLS estimator (with forgetting factor, thesis eq. 4-12, 4-14, 4-15) in the loop.

    The estimator runs every ``every`` loop steps (period ``T = every · dt``); its regressor
    ``φ`` is the tapped delay lines of its inputs, sampled at those steps, followed by the
    target's own past when ``ar_taps > 0`` (ARX)::

        φ(m) = [x_0(m−L) … x_0(m−L−n_0+1), x_1(m−L) …, −y(m−1) … −y(m−ar_taps)]

    with ``L = first_lag``, ``x_r`` the input sums of :attr:`regressors` and ``y`` the
    :attr:`target`; ``θ`` follows the same layout. Samples before ``t = 0`` are 0.

    Order on an estimator step ``k`` (sample ``m``), and on no other step:

    1. *output phase*, at the element's place in the feedthrough order: the inputs' samples
       ``x_r(k)`` are pushed into the delay lines (when ``first_lag = 0``), then
       ``y_hat = φ(m)ᵀ θ(m−1)`` — the **prior** prediction, made before ``y(k)`` is used — and
       ``tau_hat = delay_from_taps(θ(m−1)[regressor 0's taps], T, first_lag)``;
       ``error = y(k) − y_hat`` is evaluated right after the target's producers;
    2. *update phase*, after every output of step ``k`` (and the divergence test and the
       recording): ``e = y(k) − y_hat``; unless skipped (dead zone, freeze, a non-positive
       denominator) ``θ(m), P(m)`` from ``(φ(m), y(k))`` by eq. 4-15, 4-12, 4-14, with
       ``trace_cap`` applied; then the delay lines read with a lag (``first_lag >= 1``, and the
       target's for ``ar_taps``) push their step-``k`` samples.

    Between estimator steps all outputs hold, so the held prediction is that of the last
    estimator sample, made with the θ before it: the output never uses θ fitted to the very
    sample it predicts (a posterior "prediction" would read zero error as soon as θ fits).

    Same-step dependencies (for the ordering and algebraic loops): ``y_hat`` and ``tau_hat``
    depend on the regressor inputs iff ``first_lag == 0`` (tap 0 is the current sample), never
    on the target; ``error`` depends on the target and on ``y_hat``. A regressor that is a
    strictly proper output (the undelayed nominal model ``y_n``) or ``first_lag >= 1`` therefore
    never forms an algebraic loop; one that is the output of a controller with feedthrough
    which reads ``error`` does, and is refused.

    Parameters
    ----------
    name : str
        Unique element name.
    regressors : tuple of (tuple of Term, int)
        Per input its signal sum and number of taps ``n_r`` (lags ``first_lag …
        first_lag + n_r − 1`` estimator samples). At least one.
    target : tuple of Term
        The measured signal to predict, ``y``.
    y_hat : str
        Output signal: the prior prediction ``φᵀθ(m−1)``, held between estimator samples.
    error : str, optional
        Output signal: ``target − y_hat`` at the estimator sample, held.
    tau_hat : str, optional
        Output signal: the delay estimate from regressor 0's taps (s,
        :func:`~delaycomp.estimation.rls.delay_from_taps`), held. Not a loop signal (seconds,
        up to the FIR's length, whatever the loop's amplitude): the divergence bound does not
        apply to it; a non-finite value still stops the run. ``y_hat`` and ``error`` are in
        the target's units and are bounded like every loop signal.
    every : int
        Estimator period in loop steps (e.g. 5: 50 ms in a 10 ms loop).
    forgetting : float
        Forgetting factor ``λ`` in (0, 1]; 1 is plain RLS.
    p0 : float
        Initial covariance ``P(0) = p0 · I``.
    theta0 : tuple of float, optional
        Prior ``θ(0)`` (e.g. a unit tap at the nominal delay); default zeros.
    trace_cap : float, optional
        Wind-up protection: ``P`` is scaled down to this trace whenever an update leaves it
        above (see :class:`~delaycomp.estimation.rls.RLS`).
    dead_zone : float
        No update while ``|error| <= dead_zone``; 0 disables it.
    freeze_above : float, optional
        No update while ``|error| > freeze_above`` (the model is not to be trusted, e.g. while
        a disturbance acts).
    ar_taps : int
        ARX: also regress on the target's own past ``−y(m−1) … −y(m−ar_taps)``.
    theta_every : int
        Record θ (and trace P) after every this many estimator samples, from sample 0; 0 keeps
        only the final θ. Bounds the memory of ``KernelResult.estimates``.
    first_lag : int
        Lag of tap 0 of every regressor, estimator samples. 0 uses the current sample (the
        element then reads its regressor inputs at the same step); 1 or more removes that
        dependency (e.g. regressing on a controller output ``u`` that reads ``error``).
    algorithm : {"exact", "fast", "auto"}
        The covariance form (:data:`~delaycomp.estimation.rls.ALGORITHMS`): ``exact``, eq.
        4-14 on the full P, O(n²) per sample; ``fast``, the stabilised fast transversal filter,
        O(n) — one regressor, no ``ar_taps``, no ``trace_cap``, ``dead_zone`` nor
        ``freeze_above``, and ``forgetting >= 1 − 1/(2n)`` (refused otherwise, naming the
        setting); its prior is ``P(0) = p0·diag(1, λ, …, λ^(n−1))`` (equal to ``p0·I`` at
        λ = 1) and it holds no P (``P_final`` and the recorded trace are NaN); ``auto``, fast
        where allowed. See :func:`~delaycomp.estimation.rls.resolve_algorithm`.
    tau_confidence : str, optional
        Output signal (needs ``tau_hat``): the confidence of the delay estimate, 0 … 1,
        ``1 − |θ_r|/|θ_i*|`` — the dominant tap of regressor 0 against the runner-up lag (the
        largest tap two or more lags from it), held. No loop signal, like ``tau_hat``.
    sigma0 : float, optional
        RLSWVF (thesis ch. 4.4): the variable forgetting factor of Fortescue, Kershenbaum &
        Ydstie (1981), ``λ(m) = 1 − (1 − φᵀK)·e²/Σ₀``, ``K = Pφ/(1 + φᵀPφ)``, clamped to
        ``[forgetting_min, 1]`` and used in place of ``forgetting`` in eq. 4-14, 4-15 (``Σ₀``:
        the expected noise energy times the memory, target units²). None: the constant λ
        (``algorithm: fast`` needs that).
    forgetting_min : float
        Lower clamp of the variable λ, in (0, 1].
    forgetting_out : str, optional
        Output signal: the λ of the last update (``forgetting`` before the first), held; no
        loop signal.
    """

    name: str
    regressors: tuple[tuple[tuple[Term, ...], int], ...]
    target: tuple[Term, ...]
    y_hat: str
    error: str | None = None
    tau_hat: str | None = None
    every: int = 1
    forgetting: float = 1.0
    p0: float = 1e4
    theta0: tuple[float, ...] | None = None
    trace_cap: float | None = None
    dead_zone: float = 0.0
    freeze_above: float | None = None
    ar_taps: int = 0
    theta_every: int = 0
    first_lag: int = 0
    algorithm: str = "exact"
    tau_confidence: str | None = None
    sigma0: float | None = None
    forgetting_min: float = 0.5
    forgetting_out: str | None = None

    @property
    def outputs(self) -> tuple[str, ...]:
        """Output signal names: ``y_hat``, then ``error``, ``tau_hat``, ``tau_confidence`` and
        ``forgetting_out`` when wired."""
        return tuple(s for s in (self.y_hat, self.error, self.tau_hat, self.tau_confidence,
                                 self.forgetting_out) if s is not None)

    @property
    def n_parameters(self) -> int:
        """Length of θ: all regressor taps plus ``ar_taps``."""
        return sum(int(n) for _, n in self.regressors) + int(self.ar_taps)


@dataclass(frozen=True)
class DelayBankElement:
    """An online delay estimator with an explicit delay parameter (thesis Fig 3.4).

    Runs every loop step (``dt``). It keeps the last samples of its input ``x`` (e.g. the
    undelayed nominal model output ``y_n``) and, for each candidate delay ``d_j = j·grid_step``
    samples (``j = 0 … n_grid − 1``), the exponentially weighted least-squares fit of one gain
    on the increments, ``Δy(k) ≈ g_j·Δx(k − d_j)`` (``Δ`` over ``span`` steps, so a level offset
    does not matter; ``g_j > 0``), with its weighted residual ``J_j``. The chosen candidate
    changes only when another one's ``J`` is below ``(1 − hysteresis)·J_current``; the delay
    is refined between it and its better neighbour by the two-tap fit ``Δy ≈ a·Δx(k − d_c)
    + b·Δx(k − d_nb)`` (``f = b/(a + b)``: exact for a delay read by linear interpolation).

    The confidence is ``(1 − J_current/J_runner_up)·E/(E + E0)``: the contrast with the best
    candidate more than ``separation`` grid steps away, times the excitation, ``E`` the
    weighted energy of ``Δx`` at the chosen lag and ``E0 = (excitation_rate·dt)²/(1 − λ)``
    (an RMS rate of change of ``x`` of ``excitation_rate`` per second gives 1/2). Below
    ``hold_below`` the estimate holds its last confident value (``tau_initial`` before the
    first one) and ``held`` is 1.

    Order: in the output phase the element pushes ``x(k)`` and writes ``y_delayed = x(k −
    τ̂/dt)`` (linear interpolation, never the future) with the estimate of the previous update,
    and ``tau_hat``, ``confidence``, ``held``; after every output of step ``k`` it reads the
    target ``y(k)`` and updates. Same-step dependency: on ``x`` only.

    Parameters
    ----------
    name : str
        Unique element name.
    input : tuple of Term
        ``x``, the undelayed signal.
    target : tuple of Term
        ``y``, the delayed measurement.
    y_delayed, tau_hat, confidence, held : str
        Output signals: ``x`` delayed by the estimate (a loop signal, bounded), the estimate
        τ̂ (s), its confidence (0 … 1) and the hold flag (0 or 1) — these three are no loop
        signals: only a non-finite value stops the run.
    n_grid : int
        Number of candidate delays (at least 2).
    grid_step : int
        Spacing of the candidates, loop steps.
    forgetting : float
        λ of the weighted fits, in (0, 1).
    hysteresis : float
        ``h`` in [0, 1).
    separation : int
        Runner-up: the best candidate more than this many grid steps from the chosen one.
    excitation_rate : float
        ``x`` units per second (> 0).
    hold_below : float
        Confidence threshold in [0, 1].
    tau_initial : float
        Delay before the first confident estimate, s.
    gain : {"fitted", "nominal"}
        ``fitted``: each candidate fits its gain ``g_j > 0`` (robust to a model gain error);
        ``nominal``: ``g = 1``, the nominal model's gain (``J_j = Σλ (Δy − Δx(k − d_j))²``;
        then a decaying exponential tail of ``x`` still tells the delays apart, where a fitted
        gain would absorb any shift of it). The two-tap refinement is then constrained to
        ``a + b = 1``.
    span : int
        The increments' span, loop steps: ``Δx(k) = x(k) − x(k − span)`` (and ``Δy``). A
        longer span raises the signal against white measurement noise (the signal's increment
        grows with it, the noise's does not), and against the noise the loop feeds back into
        ``x`` within a step or two (which makes lag 0 look like the delay).
    """

    name: str
    input: tuple[Term, ...]
    target: tuple[Term, ...]
    y_delayed: str
    tau_hat: str
    confidence: str
    held: str
    n_grid: int
    grid_step: int = 1
    forgetting: float = 0.98
    hysteresis: float = 0.1
    separation: int = 10
    excitation_rate: float = 1e-3
    hold_below: float = 0.5
    tau_initial: float = 0.0
    gain: str = "fitted"
    span: int = 1

    @property
    def outputs(self) -> tuple[str, ...]:
        """Output signal names: ``y_delayed``, ``tau_hat``, ``confidence``, ``held``."""
        return (self.y_delayed, self.tau_hat, self.confidence, self.held)

    @property
    def unbounded(self) -> tuple[str, ...]:
        """The outputs the divergence bound does not apply to (seconds, 0 … 1, a flag)."""
        return (self.tau_hat, self.confidence, self.held)


Element = LTIElement | DelayElement | StaticElement | RLSElement | DelayBankElement


@dataclass
class Diagram:
    """Everything the compiler needs for one case of a scenario.

    Parameters
    ----------
    dt : float
        Loop step, seconds.
    n_steps : int
        Number of steps; the time grid is ``t = k * dt`` for ``k = 0 .. n_steps - 1``.
    exogenous : dict[str, ndarray]
        Open-loop signals, each of length ``n_steps`` (reference ``r``, disturbance ``d``, ...).
    elements : list
        LTI, delay, static and RLS elements.
    record : dict[str, str]
        Trace name → signal name for every signal to store (e.g. ``{"y": "y", "dob/d_hat": ...}``).
    units : dict[str, str]
        Trace name → unit string, written as HDF5 attributes.
    divergence_bound : float
        A loop signal (recorded or internal) whose magnitude exceeds this, or any element
        output that turns non-finite, stops the case with status ``diverged``. Exogenous
        signals are open loop and not tested; an RLS element's ``tau_hat`` is no loop signal
        and is tested for finiteness only.
    """

    dt: float
    n_steps: int
    exogenous: dict[str, np.ndarray]
    elements: list = field(default_factory=list)
    record: dict[str, str] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    divergence_bound: float = 1e6

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.n_steps) * self.dt

    def signals(self) -> list[str]:
        """All signal names: exogenous first, then element outputs in element order."""
        names = list(self.exogenous)
        for el in self.elements:
            names.extend(el.outputs if isinstance(el, (LTIElement, RLSElement,
                                                       DelayBankElement))
                         else (el.output,))
        return names
