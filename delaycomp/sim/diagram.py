"""The block diagram handed from the loop builder to the compiler.

A :class:`Diagram` is a flat list of *elements* wired by named *signals*. It is what the blocks of a
scenario (plant, controller, delays, compensators) turn into; the simulator knows elements, never
blocks. There are three element families:

* :class:`LTIElement` — any linear time-invariant system (continuous: discretised at build time by
  its own method; or already discrete). Plants, controllers, Q-filters, models, sums and gains.
* :class:`DelayElement` — a transport delay with a per-step schedule tau[k] (seconds).
* :class:`StaticElement` — a memoryless nonlinearity (saturation).

Exogenous signals (reference, disturbances, noise) are open-loop: they are sampled into arrays
before the kernel runs. Every element input is a weighted sum of signals (:class:`Term`), so
summing junctions need no element of their own.

Algebraic loops: a cycle through the feedthrough (D ≠ 0) of LTI elements only is solved exactly at
compile time; a cycle through a delay with tau < dt or a static nonlinearity is refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

__all__ = [
    "DISCRETISATION_METHODS",
    "DelayElement",
    "Diagram",
    "LTIElement",
    "StaticElement",
    "Term",
    "signal_sum",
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


Element = LTIElement | DelayElement | StaticElement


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
        LTI, delay and static elements.
    record : dict[str, str]
        Trace name → signal name for every signal to store (e.g. ``{"y": "y", "dob/d_hat": ...}``).
    units : dict[str, str]
        Trace name → unit string, written as HDF5 attributes.
    divergence_bound : float
        A recorded or internal signal whose magnitude exceeds this (or turns non-finite) stops
        the case with status ``diverged``.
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
            names.extend(el.outputs if isinstance(el, LTIElement) else (el.output,))
        return names
