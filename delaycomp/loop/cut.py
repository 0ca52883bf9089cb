"""Cutting a case's loop into the controller's side and the plant's side, two diagrams a real
loop can step apart (the step objects of :mod:`delaycomp.online`).

The controller side is every element of the built loop but the plant's (:data:`PLANT_SIDE`),
with ``r`` and ``y_meas`` as its inputs; its output is the one command the plant side receives.
Both diagrams hold the very elements :func:`~delaycomp.loop.build_case` made, so the compiler
and the kernel run the same updates as for the whole case.

Method: docs/methods/online.md
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import TopologyError
from .builder import PLANT_EXOGENOUS, PLANT_SIDE, BuiltLoop
from .diagram import (
    DelayElement,
    Diagram,
    LTIElement,
    RLSElement,
    StaticElement,
    Term,
    summing_element,
)
from .scheduled import ScheduledLTIElement

__all__ = ["ACTUATOR_COMMAND", "LoopCut", "OnlineCutError", "cut_loop"]

#: The command signal of an actuator-side cut: the plant's input without the disturbance d.
ACTUATOR_COMMAND = "u_actuator"


class OnlineCutError(TopologyError):
    """A case's loop cannot be cut into a controller and a plant a real loop could run."""


@dataclass(frozen=True)
class LoopCut:
    """A case's loop cut in two.

    Attributes
    ----------
    controller : Diagram
        Inputs (exogenous) ``r`` and ``y_meas`` first, then any signal the compensators
        generate themselves (a dither); output :attr:`command`.
    plant : Diagram
        Input (exogenous) :attr:`command` first, then ``d``, ``d_out``, ``noise``, …; output
        ``y_meas``.
    command : str
        The signal the controller sends: the case's ``u`` (``u_sat`` after a saturation); or,
        when the controller holds the input delay (:attr:`actuator_side`), ``u_actuator``, the
        plant's input without ``d``.
    actuator_side : bool
        The controller holds the input delay (a DOB subtracting its estimate after the delay).
    """

    controller: Diagram
    plant: Diagram
    command: str
    actuator_side: bool


def _reads(el) -> set[str]:
    """The signals an element reads (a model selection's ẑ, which it writes, included)."""
    if isinstance(el, LTIElement):
        terms = [t for port in el.inputs for t in port]
    elif isinstance(el, (DelayElement, StaticElement)):
        terms = list(el.input)
    elif isinstance(el, RLSElement):
        terms = [t for port, _ in el.regressors for t in port] + list(el.target)
    else:  # pragma: no cover - the four families are all there are
        raise TypeError(f"unknown element {el!r}")
    names = {t.signal for t in terms}
    if isinstance(el, ScheduledLTIElement) and el.select is not None:
        names.add(el.select.z_hat)
    return names


def _outputs(el) -> tuple[str, ...]:
    return el.outputs if isinstance(el, (LTIElement, RLSElement)) else (el.output,)


def cut_loop(built: BuiltLoop, case_name: str = "") -> LoopCut:
    """Cut a built case (:func:`~delaycomp.loop.build_case`) into its controller and plant.

    Parameters
    ----------
    built : BuiltLoop
        The whole case, as the simulator runs it.
    case_name : str
        Named in the errors.

    Returns
    -------
    LoopCut

    Raises
    ------
    OnlineCutError
        A controller element reads what a real controller cannot know: the plant's output
        before the noise, the disturbances, the true delay; or it needs the command after a
        time-varying input delay (a DOB at the plant, its d̂ subtracted after τ_i(t)).
    """
    d = built.diagram
    where = f"case {case_name!r}: " if case_name else ""
    plant_els = {el.name: el for el in d.elements if el.name in PLANT_SIDE}
    ctrl_els = [el for el in d.elements if el.name not in PLANT_SIDE]
    plant_made = {s for el in plant_els.values() for s in _outputs(el)}
    ctrl_made = {s for el in ctrl_els for s in _outputs(el)}
    plant_el = plant_els["plant"]
    u_src = next(t.signal for t in plant_els["input_delay"].inputs[0]) \
        if isinstance(plant_els["input_delay"], LTIElement) \
        else next(t.signal for t in plant_els["input_delay"].input)
    plant_input = list(plant_el.inputs[0])
    # terms of the plant's input the controller makes (a DOB's −d̂, a dither), beside u_delayed
    after_delay = [t for t in plant_input if t.signal not in plant_made
                   and t.signal not in PLANT_EXOGENOUS]
    ctrl_reads: set[str] = set()
    for el in ctrl_els:
        for s in _reads(el):
            if s in ctrl_made:
                continue
            if s in PLANT_EXOGENOUS or (s in plant_made and s not in ("y_meas", "u_delayed")):
                what = {"tau": "the true delay τ(t)", "d": "the input disturbance d",
                        "d_out": "the output disturbance", "noise": "the measurement noise"}
                raise OnlineCutError(
                    f"{where}the controller element {el.name!r} reads {s!r} "
                    f"({what.get(s, 'a plant signal before the measurement')}), which a real "
                    "controller cannot know; it may read r and y_meas only")
            ctrl_reads.add(s)
    actuator = bool(after_delay) or "u_delayed" in ctrl_reads
    if actuator:
        delay = plant_els["input_delay"]
        if isinstance(delay, DelayElement) and np.ptp(np.asarray(delay.tau, float)) > 0.0:
            raise OnlineCutError(
                f"{where}the plant's input is formed after the input delay with controller "
                f"signals ({', '.join(sorted({t.signal for t in after_delay} or {'u_delayed'}))}"
                "), and the input delay varies: a real controller cannot know the command "
                "after a time-varying delay (a constant delay can be held in the controller "
                "as an actuator-side DOB)")
        ctrl_els.append(delay)
        ctrl_made.add("u_delayed")
        ctrl_reads.discard("u_delayed")
        command = ACTUATOR_COMMAND
        ctrl_els.append(summing_element(
            ACTUATOR_COMMAND, tuple(t for t in plant_input if t.signal not in PLANT_EXOGENOUS),
            ACTUATOR_COMMAND))
        plant_input = [Term(ACTUATOR_COMMAND)] + [t for t in plant_input
                                                   if t.signal in PLANT_EXOGENOUS]
        plant_els.pop("input_delay")
        plant_els["plant"] = dataclasses.replace(plant_el, inputs=(tuple(plant_input),))
    else:
        command = u_src
    # the controller: r and y_meas, then what its elements read of the case's exogenous signals
    ctrl_exo = {"r": d.exogenous["r"], "y_meas": np.zeros(d.n_steps)}
    for s in d.exogenous:
        if s in ctrl_reads and s not in ctrl_exo:
            ctrl_exo[s] = d.exogenous[s]
    missing = ctrl_reads - set(ctrl_exo) - ctrl_made
    if missing:  # pragma: no cover - the builder wires every signal it reads
        raise OnlineCutError(f"{where}no signal {', '.join(sorted(missing))} for the controller")
    plant_list = [el for el in d.elements if el.name in plant_els]
    plant_list = [plant_els[el.name] for el in plant_list]
    plant_reads = {s for el in plant_list for s in _reads(el)}
    plant_exo = {command: np.zeros(d.n_steps)}
    for s in d.exogenous:  # the plant's disturbances, noise; what it records (τ_i, its zero)
        if (s not in ctrl_exo or s in PLANT_EXOGENOUS) and (
                s in plant_reads or s in d.record.values()):
            plant_exo.setdefault(s, d.exogenous[s])

    def record(signals: set[str]) -> dict[str, str]:
        return {tr: s for tr, s in d.record.items() if s in signals}

    c_sig = set(ctrl_exo) | ctrl_made
    p_sig = set(plant_exo) | {s for el in plant_list for s in _outputs(el)}
    c_rec = record(c_sig)
    c_rec.setdefault(command, command)
    p_rec = record(p_sig)
    controller = Diagram(dt=d.dt, n_steps=d.n_steps, exogenous=ctrl_exo, elements=ctrl_els,
                         record=c_rec, units={k: d.units.get(k, "") for k in c_rec},
                         divergence_bound=d.divergence_bound)
    plant = Diagram(dt=d.dt, n_steps=d.n_steps, exogenous=plant_exo, elements=plant_list,
                    record=p_rec, units={k: d.units.get(k, "") for k in p_rec},
                    divergence_bound=d.divergence_bound)
    return LoopCut(controller, plant, command, actuator)
