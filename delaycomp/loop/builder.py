"""The loop topology, and the builder that turns one validated case into a :class:`Diagram`.

One documented loop (after the thesis's Fig 1.4, with delays)::

    r ─►(+)─e─► controller ─u─► [saturation] ─► input delay τ_i ─u_delayed─►(+)─u_plant─► plant
         ▲−                                                         d ──────┘+
         │                                                    y_plant ─► output delay τ_o
         └──── y_meas ◄─(+)── noise σ                              │
                          ▲                                        ▼
                          └─────────── y ◄──(+)── output disturbance

Compensators plug into named **slots** (:data:`SLOTS`) by rewriting the term lists of two summing
junctions, never the simulator:

* ``plant_input`` — the sum that forms the plant's input, ``u_delayed + d`` by default. A DOB at
  the plant subtracts its estimate here and reads ``u_delayed`` / ``y_meas``.
* ``feedback`` — the sum the controller sees, ``r − y_meas`` by default. A Smith predictor
  replaces ``y_meas`` by its prediction here.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # python-control is imported where a system is made, not to read a scenario
    import control

from ..errors import DelaycompError, TopologyError
from ..registry import suggest
from .diagram import DelayElement, Diagram, LTIElement, Term, signal_sum, summing_element

__all__ = [
    "PLANT_EXOGENOUS",
    "PLANT_SIDE",
    "SLOTS",
    "STANDARD_RECORD",
    "BuildContext",
    "BuiltLoop",
    "LoopBuilder",
    "LoopSpec",
    "build_case",
]

#: Slots a compensator can fill, see the module docstring.
SLOTS = ("plant_input", "feedback")

#: The elements :meth:`LoopBuilder.build` adds on the plant's side of the loop (after the
#: controller and the saturation): what a real loop's plant is (:mod:`delaycomp.loop.cut`).
PLANT_SIDE = ("input_delay", "plant", "output_delay", "y", "y_meas")

#: The exogenous signals that act on the plant's side (and the true delay τ_i(t), recorded):
#: no controller can read them.
PLANT_EXOGENOUS = ("d", "d_out", "noise", "tau")

#: Trace name → (diagram signal, unit) of the standard signals every case records.
STANDARD_RECORD = {
    "r": ("r", "plant output units"),
    "u": ("u", "plant input units"),
    "d": ("d", "plant input units"),
    "y": ("y", "plant output units"),
    "y_meas": ("y_meas", "plant output units"),
    "noise": ("noise", "plant output units"),
    "tau": ("tau", "s"),
}


@contextlib.contextmanager
def _at_key(key: str, block=None) -> Iterator[None]:
    """Give a build error raised inside the key path of the case it concerns (``error.key``),
    so ``validate`` can point at the line the user wrote; an error that starts with the block's
    name and one of its parameters (``adaptive_smith: sample_time …``) points at that parameter.
    """
    try:
        yield
    except DelaycompError as err:
        if getattr(err, "key", None) is None:
            where = key
            param = getattr(err, "param", None)  # a DesignInputError the block placed
            if param:
                where = f"{key}.{param}"
            params = getattr(getattr(block, "Params", None), "model_fields", {})
            head = str(err).split(" ", 2)
            if not param and len(head) > 1 and \
                    head[0] == f"{getattr(block, 'registry_name', '')}:" and head[1] in params:
                where = f"{key}.{head[1]}"
            err.key = where
        raise


class BuildContext:
    """What a block may know when it is turned into loop elements.

    Attributes
    ----------
    dt : float
        Loop step, seconds.
    plant : control.StateSpace or None
        The case's plant model (continuous), once built: a controller design needs it.
    plant_block : LTIBlock or None
        The plant block itself (its exact coefficients, for designs).
    cache_dir : str or None
        Where design steps cache their results.
    warn : callable
        ``warn(message)`` records a build warning shown by ``run`` and stored in the trace.
    design : dict
        Design records (JSON-able) a plant or controller block reports, stored with the case's
        trace under ``design`` beside the compensators' (e.g. an optimised MP approximation).
    """

    def __init__(self, dt: float, *, plant=None, plant_block=None, cache_dir: str | None = None,
                 warn=None):
        self.dt = dt
        self.plant = plant
        self.plant_block = plant_block
        self.cache_dir = cache_dir
        self.warnings: list[str] = []
        self.design: dict = {}
        self._warn = warn

    def warn(self, message: str) -> None:
        self.warnings.append(message)
        if self._warn is not None:
            self._warn(message)


@dataclass(frozen=True)
class LoopSpec:
    """An open loop to analyse: ``system`` (continuous LTI) times e^(−s·delay).

    ``margins=False`` stores its frequency response only (e.g. the improper polynomials of
    Fig 5.5, which have no loop to close).
    """

    system: control.LTI
    delay: float
    description: str
    margins: bool = True
    #: When the loop is ``P·factor·e^(−s·delay)`` with a plant-independent ``factor`` (a
    #: ``control.StateSpace``): a frequency sweep then evaluates every perturbed plant P at once.
    factor: control.StateSpace | None = None
    #: What ``factor`` is, in words (stored with a frequency sweep).
    factor_description: str = ""
    #: The loop's delay is the case's τ_i + τ_o, so a swept delay moves it (a DOB's inner loop
    #: sits inside the delay and keeps 0).
    case_delay: bool = False
    #: The loop as simulated, broken at the controller output. False: an idealisation (a CDOB's
    #: Q = 1 limit, the adaptive SP once converged) that the description names; a compensator
    #: that extends ``main`` (a Smith predictor) cannot form the real loop on top of it.
    exact: bool = True


@dataclass(frozen=True)
class BuiltLoop:
    """A case turned into elements, plus what the loop analysis needs.

    ``plant`` and ``controller`` are the continuous models; ``loop_delay`` is the delay used for
    margins (τ_i + τ_o at their maximum over the run: the conservative choice for a varying delay).
    """

    diagram: Diagram
    plant: control.StateSpace
    controller: control.StateSpace
    loop_delay: float
    warnings: tuple[str, ...]
    #: analysed loops by name; ``main`` is L = P·K·e^(−sτ) unless a compensator replaces it
    loops: dict[str, LoopSpec]
    #: what design steps chose (JSON-able), stored in the trace: e.g. ``{"dob": {"q_tau": …}}``
    design: dict


class LoopBuilder:
    """Builds the standard loop of one case; compensators call :meth:`add` and edit the slots."""

    def __init__(self, case, *, cache_dir: str | None = None):
        self.case = case
        self.dt = case.time.dt
        self.n_steps = case.time.n_steps
        self.t = np.arange(self.n_steps) * self.dt
        self.ctx = BuildContext(self.dt, cache_dir=cache_dir)
        self.elements: list = []
        self.exogenous: dict[str, np.ndarray] = {}
        self.record: dict[str, str] = {}
        self.units: dict[str, str] = {}
        #: slot term lists, see SLOTS
        self.slots: dict[str, list[Term]] = {
            "plant_input": [Term("u_delayed"), Term("d")],
            "feedback": [Term("r"), Term("y_meas", -1.0)],
        }
        self._used_names: set[str] = set()
        #: loops to analyse (see :class:`LoopSpec`); compensators may add or replace ``main``
        self.loops: dict[str, LoopSpec] = {}
        #: design results compensators report (JSON-able), stored with the case's trace; the
        #: same dict as the context's, so LTI blocks' records land there too
        self.design: dict = self.ctx.design

    # -- what compensators use ------------------------------------------------------------------
    def add(self, element) -> None:
        """Add an element; its name must be unique (``"<compensator>/<part>"`` by convention)."""
        if element.name in self._used_names:
            raise TopologyError(f"two elements are named {element.name!r}")
        self._used_names.add(element.name)
        self.elements.append(element)

    def record_signal(self, trace_name: str, signal: str, unit: str) -> None:
        """Store ``signal`` in the trace as ``trace_name`` (e.g. ``dob/d_hat``)."""
        self.record[trace_name] = signal
        self.units[trace_name] = unit

    def slot(self, name: str) -> list[Term]:
        """The term list of slot ``name`` (see :data:`SLOTS`), to append to or rewrite."""
        if name not in self.slots:
            raise TopologyError(f"unknown slot {name!r}; slots are {', '.join(SLOTS)}")
        return self.slots[name]

    @property
    def u_source(self) -> str:
        """The command the plant receives before its delay: ``u``, or ``u_sat`` after a
        saturation."""
        return "u_sat" if self.case.saturation is not None else "u"

    def model(self, block=None):
        """``(system, method, every, block)`` of a compensator's model, default the case's plant.

        ``system`` is the continuous ``control.StateSpace``; ``method`` and ``every`` are the
        block's own discretisation and rate, so a model equal to the plant is the *same* discrete
        system as the plant.
        """
        import control

        blk = block if block is not None else self.case.plant
        sys = control.ss(blk.system(self.ctx)) if block is not None else self.plant_model
        if sys.ninputs != 1 or sys.noutputs != 1:
            raise TopologyError(f"the model must be SISO, found {sys.noutputs}×{sys.ninputs}")
        return sys, blk.method, blk.every(self.dt), blk

    def coefficients(self, block=None) -> dict[str, list[float]]:
        """``{"num": [...], "den": [...]}`` of an lti block (default: the case's plant),
        descending powers of s: what a compensator records of its model in the design."""
        blk = block if block is not None else self.case.plant
        num, den = blk.coefficients(self.ctx)
        return {"num": [float(c) for c in num], "den": [float(c) for c in den]}

    def constant_loop_delay(self, what: str) -> float:
        """τ_i + τ_o when both are constant over the run; a clear error naming ``what`` otherwise."""
        taus = []
        for blk, key in ((self.case.delay, "delay"), (self.case.output_delay, "output_delay")):
            sched = np.asarray(blk.schedule(self.t), float)
            if sched.size and np.ptp(sched) > 0.0:
                raise TopologyError(f"{what}: the case's {key} varies ({blk.registry_name}); "
                                    "give the model delay `tau` explicitly")
            taus.append(float(sched[0]) if sched.size else 0.0)
        return taus[0] + taus[1]

    def keep_uncompensated(self) -> None:
        """Keep the default loop L = P K e^(−sτ) as ``uncompensated`` before a compensator
        replaces ``main`` (a reference, not the loop simulated: ``exact`` False)."""
        if "main" in self.loops:
            self.loops["uncompensated"] = dataclasses.replace(self.loops["main"], exact=False)

    # -- the standard loop ----------------------------------------------------------------------
    def prepare(self) -> None:
        """The case's exogenous signals, plant and controller models and default ``main`` loop:
        everything a compensator's :meth:`~delaycomp.blocks.Compensator.build` may read (a
        block can be built alone on a prepared builder, as the block tests do)."""
        import control  # loaded by the first build, not by reading a scenario

        case = self.case
        t = self.t
        rng = np.random.default_rng(np.random.SeedSequence(case.seed))
        with _at_key("reference", case.reference):
            self.exogenous["r"] = case.reference.sample(t, rng).astype(float)
        zeros = np.zeros(self.n_steps)
        with _at_key("disturbance", case.disturbance):
            self.exogenous["d"] = (case.disturbance.sample(t, rng).astype(float)
                                   if case.disturbance is not None else zeros.copy())
        with _at_key("output_disturbance", case.output_disturbance):
            self.exogenous["d_out"] = (case.output_disturbance.sample(t, rng).astype(float)
                                       if case.output_disturbance is not None else zeros.copy())
        with _at_key("noise", case.noise):
            self.exogenous["noise"] = (case.noise.sample(t, rng).astype(float)
                                       if case.noise is not None else zeros.copy())
        with _at_key("delay", case.delay):
            tau_i = case.delay.schedule(t).astype(float)
        with _at_key("output_delay", case.output_delay):
            tau_o = case.output_delay.schedule(t).astype(float)
        self.exogenous["tau"] = tau_i
        #: τ_i(t) and τ_o(t) on the loop's grid, s
        self.tau_i, self.tau_o = tau_i, tau_o

        with _at_key("plant", case.plant):
            plant = control.ss(case.plant.system(self.ctx))
        self.ctx.plant = plant
        self.ctx.plant_block = case.plant
        with _at_key("controller", case.controller):
            controller = control.ss(case.controller.system(self.ctx))
        for sys, what in ((plant, "plant"), (controller, "controller")):
            if sys.ninputs != 1 or sys.noutputs != 1:
                err = TopologyError(f"the {what} must be SISO, found {sys.noutputs}×{sys.ninputs}")
                err.key = what
                raise err

        # the plant's coefficients, for readers of the trace (DC ratios, integrator gains)
        self.design["plant"] = self.coefficients()
        loop_delay = float(np.max(tau_i) + np.max(tau_o))
        self.plant_model, self.controller_model, self.loop_delay = plant, controller, loop_delay
        self.loops["main"] = LoopSpec(control.series(controller, plant), loop_delay,
                                      "L = P·K·e^(−sτ), τ = τ_i + τ_o at their maximum",
                                      factor=controller, case_delay=True,
                                      factor_description="F = K, the controller designed for "
                                                         "the nominal plant")

    def build(self) -> BuiltLoop:
        """The case's whole loop: :meth:`prepare`, each compensator's ``build``, then the
        controller, saturation, delays, plant and output sums (module docstring)."""
        case = self.case
        self.prepare()
        plant, controller = self.plant_model, self.controller_model
        tau_i, tau_o = self.tau_i, self.tau_o
        for i, comp in enumerate(case.compensators):
            with _at_key(f"compensators.{i}", comp):
                comp.build(self)

        # controller: e → u (the feedback slot decides what e is)
        with _at_key("controller", case.controller):
            every = case.controller.every(self.dt)
        self.add(LTIElement("controller", controller, (tuple(self.slots["feedback"]),), ("u",),
                            method=case.controller.method, every=every))
        u_out = "u"
        if case.saturation is not None:
            self.add(case.saturation.element("saturation", signal_sum("u"), "u_sat"))
            u_out = "u_sat"
        if case.delay.is_zero():
            self.add(summing_element("input_delay", signal_sum(u_out), "u_delayed"))
        else:
            self.add(DelayElement("input_delay", signal_sum(u_out), "u_delayed", tau_i))
        # the plant block makes its own element (a scheduled plant: a time-varying one)
        with _at_key("plant", case.plant):
            element = case.plant.loop_element(self, "plant", plant,
                                              (tuple(self.slots["plant_input"]),), ("y_plant",))
        self.add(element)
        if case.output_delay.is_zero():
            y_after = "y_plant"
        else:
            self.add(DelayElement("output_delay", signal_sum("y_plant"), "y_plant_delayed", tau_o))
            y_after = "y_plant_delayed"
        self.add(summing_element("y", signal_sum(y_after, "d_out"), "y"))
        self.add(summing_element("y_meas", signal_sum("y", "noise"), "y_meas"))

        for trace, (signal, unit) in STANDARD_RECORD.items():
            self.record.setdefault(trace, signal)
            self.units.setdefault(trace, unit)
        wanted = set(case.record.signals) - {"t"}
        unknown = [s for s in case.record.signals if s != "t" and s not in self.record]
        if unknown:
            err = TopologyError(f"no signal named {', '.join(sorted(unknown))} in "
                                f"this loop{suggest(unknown[0], self.record)}; available: "
                                f"{', '.join(sorted(self.record))}")
            added = tuple(getattr(case.record, "add", ()))
            err.key = (f"record.add.{added.index(unknown[0])}" if unknown[0] in added else
                       f"record.signals.{case.record.signals.index(unknown[0])}")
            err.signal = unknown[0]
            raise err
        # the standard signals are always kept (the trace layout is pinned); extra block
        # signals only when asked for
        record = {k: v for k, v in self.record.items() if k in STANDARD_RECORD or k in wanted}
        diagram = Diagram(dt=self.dt, n_steps=self.n_steps, exogenous=self.exogenous,
                          elements=self.elements, record=record,
                          units={k: self.units[k] for k in record},
                          divergence_bound=case.divergence.bound)
        return BuiltLoop(diagram, plant, controller, self.loop_delay, tuple(self.ctx.warnings),
                         dict(self.loops), dict(self.design))


def build_case(case, *, cache_dir: str | None = None) -> BuiltLoop:
    """Turn one validated case into a diagram (designs such as H∞ run here, cached)."""
    return LoopBuilder(case, cache_dir=cache_dir).build()
