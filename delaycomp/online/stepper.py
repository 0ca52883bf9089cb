"""Step objects: one side of a cut loop stepped one sample at a time by the simulation kernel.

:class:`Controller` (``step(r, y) -> u``) and :class:`Plant` (``measure() -> y``,
``apply(u)``) run :func:`delaycomp.sim.kernel.step_loop` over a window of one step, on the
state :func:`delaycomp.sim.run.allocate_state` allocates: the same updates as a whole run.

Method: docs/methods/online.md
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import blocks  # noqa: F401  (registers the built-in blocks)
from ..errors import OnlineError
from ..loop import OnlineCutError, build_case, cut_loop
from ..scenario import load_scenario
from ..sim import KERNEL_STATE, CompiledLoop, aligned_zeros, allocate_state, compile_diagram
from ..sim.kernel import (
    DELAY_FT,
    DELAY_STRIDE,
    KIND_DELAY,
    KIND_LTI,
    KIND_STATIC,
    LTI_FT,
    RLS_HEVERY,
    RLS_N,
    RLS_W,
    SCHED_MODE,
    STATUS_DIVERGED,
    STATUS_OK,
    STEP_FULL,
    STEP_OUTPUTS,
    step_loop,
)

__all__ = ["FORMAT", "Controller", "Plant", "pair"]

#: The ``format`` of a saved step object (:meth:`Controller.to_json`).
FORMAT = "delaycomp.online/1"


def _override_list(overrides: Sequence[str] | Mapping[str, Any] | None) -> tuple[str, ...]:
    """``--set`` strings from a list of them or a mapping ``{"key.path": value}`` (each value
    written as JSON, which the override parser reads as YAML flow)."""
    if overrides is None:
        return ()
    if isinstance(overrides, Mapping):
        return tuple(f"{k}={json.dumps(v)}" for k, v in overrides.items())
    if isinstance(overrides, str):
        return (overrides,)
    return tuple(overrides)


def _cut(source, case: str | None, overrides, cache_dir: str | None):
    """Load the scenario, build one case as the simulator does, cut it."""
    scenario = load_scenario(source, overrides=_override_list(overrides))
    names = list(scenario.cases)
    if case is None:
        if len(names) != 1:
            raise OnlineCutError(f"scenario {scenario.name!r} has {len(names)} cases "
                                 f"({', '.join(names)}): name one with case=")
        case = names[0]
    if case not in scenario.cases:
        raise OnlineCutError(f"scenario {scenario.name!r} has no case {case!r}; its cases: "
                             f"{', '.join(names)}")
    built = build_case(scenario.cases[case], cache_dir=cache_dir)
    return cut_loop(built, case), f"{scenario.name}/{case}"


def _encode(value) -> dict:
    a = np.asarray(value)
    return {"dtype": a.dtype.name, "shape": list(a.shape), "data": a.ravel().tolist()}


def _decode(item: dict):
    dtype = np.dtype(item["dtype"])
    shape = tuple(item["shape"])
    if not shape:
        return dtype.type(item["data"][0]) if isinstance(item["data"], list) else \
            dtype.type(item["data"])
    if dtype == np.float64 and len(shape) == 1:
        a = aligned_zeros(shape[0])  # the RLS sweeps' rows stay 64-byte aligned
        a[:] = item["data"]
        return a
    return np.array(item["data"], dtype=dtype).reshape(shape)


class _Stepped:
    """One side of a cut loop and its kernel state (generic over the element families: it
    carries whatever arrays :func:`allocate_state` allocates)."""

    #: the input signals the caller gives per step (the rest of exo comes from the scenario)
    _inputs: tuple[str, ...] = ()

    def __init__(self, meta: dict, state: dict, initial: dict | None = None):
        self._meta = meta
        self._state = state
        # the state of step 0, for reset(): only the arrays that changed since are stored
        self._initial = initial if initial is not None else {
            k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state.items()}
        self._bind()

    @classmethod
    def _from_compiled(cls, c: CompiledLoop, name: str, command: str, actuator_side: bool):
        state = {k: (v.copy() if isinstance(v, np.ndarray) else v)
                 for k, v in allocate_state(c, steps=1).items()}
        for k in ("rls_theta", "rls_P", "rls_phi", "rls_g", "rls_h"):
            a = aligned_zeros(state[k].size)  # copies keep the kernel's alignment
            a[:] = state[k]
            state[k] = a
        # no θ history online: its block is sized for the scenario's horizon only
        state["rls_tab"][:, RLS_HEVERY] = 0
        n_exo = c.exo.shape[1]
        inputs = cls._inputs_of(command)
        idx = {s: i for i, s in enumerate(c.signal_names)}
        others = [i for i in range(n_exo) if c.signal_names[i] not in inputs]
        varying = any(np.ptp(c.exo[:, i]) > 0.0 for i in others) if c.n_steps else False
        bounded = (varying or bool((c.delay.tab[:, DELAY_STRIDE] != 0).any())
                   or c.schedules.tab.shape[0] > 0)
        meta = {
            "kind": cls.__name__, "name": name, "dt": c.dt, "k": 0, "n_steps": c.n_steps,
            "horizon": c.n_steps if bounded else None,
            "signal_names": list(c.signal_names), "record": dict(c.record),
            "inputs": [idx[s] for s in inputs], "command": command,
            "actuator_side": actuator_side, "stopped": None, "last_command": 0.0,
            "exo": c.exo.tolist() if (others or cls is Controller) else None,
            "order": list(c.order),
            # estimator name → (offset, n) of its θ in rls_theta
            "estimators": {name: [int(c.rls.tab[j, RLS_W]), int(c.rls.tab[j, RLS_N])]
                           for j, name in enumerate(c.rls.names)},
        }
        return cls(meta, state)

    @staticmethod
    def _inputs_of(command: str) -> tuple[str, ...]:  # pragma: no cover - overridden
        raise NotImplementedError

    def _bind(self) -> None:
        m = self._meta
        self._args = tuple(self._state[k] for k in KERNEL_STATE)
        self._row = self._state["exo"][0]
        self._sig = self._state["sig"]
        self._exo = np.asarray(m["exo"], float) if m["exo"] is not None else None
        self._in = list(m["inputs"])
        names = m["signal_names"]
        self._record = {tr: names.index(s) for tr, s in m["record"].items()}
        self._out = names.index(m["out"]) if "out" in m else None

    # -- what every step object has ------------------------------------------------------------
    @property
    def dt(self) -> float:
        """The loop step, s."""
        return float(self._meta["dt"])

    @property
    def k(self) -> int:
        """The step about to be run (0 after construction or :meth:`reset`)."""
        return int(self._meta["k"])

    @property
    def horizon(self) -> int | None:
        """Steps it can run: the scenario's ``n_steps`` when it reads per-step data of the
        scenario (a disturbance, noise, a dither, a delay or model schedule); None: unbounded."""
        h = self._meta["horizon"]
        return None if h is None else int(h)

    @property
    def signals(self) -> dict[str, float]:
        """The signals of the last step run, by their trace names (``u``, ``smith/y_hat``,
        ``smith/tau_hat``, ``dob/d_hat`` …; what the case records on this side)."""
        return {tr: float(self._sig[i]) for tr, i in self._record.items()}

    @property
    def theta(self) -> dict[str, np.ndarray]:
        """Each estimator's current θ by element name (``smith/rls``, ``dob/rls``), a copy."""
        th = self._state["rls_theta"]
        return {name: th[o:o + n].copy() for name, (o, n) in self._meta["estimators"].items()}

    @property
    def name(self) -> str:
        """``<scenario>/<case>``."""
        return str(self._meta["name"])

    def reset(self) -> None:
        """Back to step 0 with the state of a fresh object."""
        for key, value in self._initial.items():
            cur = self._state[key]
            if isinstance(cur, np.ndarray):
                cur[...] = value
            else:
                self._state[key] = value
        self._meta.update(k=0, stopped=None, last_command=0.0)
        self._bind()

    def state_dict(self) -> dict:
        """Everything that defines the object, JSON-able: coefficients (the compiled tables),
        state (LTI states, delay lines, θ, P …) and where it is (``k``)."""
        changed = {k: _encode(v) for k, v in self._initial.items()
                   if not np.array_equal(v, self._state[k], equal_nan=True)}
        return {"format": FORMAT, "meta": self._meta,
                "state": {k: _encode(v) for k, v in self._state.items()}, "initial": changed}

    def to_json(self) -> str:
        """:meth:`state_dict` as JSON text; :meth:`from_json` continues bit-identically (float64
        values round-trip exactly through Python's JSON; NaN/inf are written as such)."""
        return json.dumps(self.state_dict())

    @classmethod
    def from_json(cls, text: str):
        """An object from :meth:`to_json`'s text (or its :meth:`state_dict`)."""
        data = json.loads(text) if isinstance(text, str) else text
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise OnlineError(f"not a saved step object: expected format {FORMAT!r}, found "
                              f"{data.get('format') if isinstance(data, dict) else type(data)}")
        if data["meta"].get("kind") != cls.__name__:
            raise OnlineError(f"the saved object is a {data['meta'].get('kind')}, not a "
                              f"{cls.__name__}")
        missing = set(KERNEL_STATE) - set(data["state"])
        if missing:
            raise OnlineError(f"the saved state lacks {', '.join(sorted(missing))} (saved by "
                              "another version of the kernel?)")
        state = {k: _decode(data["state"][k]) for k in KERNEL_STATE}
        initial = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state.items()}
        for k, item in data["initial"].items():
            initial[k] = _decode(item)
        return cls(dict(data["meta"]), state, initial)

    # -- stepping ------------------------------------------------------------------------------
    def _run(self, values: tuple[float, ...], phase: int) -> None:
        m = self._meta
        k = m["k"]
        if m["stopped"]:
            raise OnlineError(f"{m['kind']} {m['name']}: stopped at step {k} ({m['stopped']}); "
                              "reset() to start again")
        h = m["horizon"]
        if h is not None and k >= h:
            raise OnlineError(f"{m['kind']} {m['name']}: step {k} is beyond the scenario's "
                              f"horizon ({h} steps, t_end = {h * m['dt']:g} s): it reads "
                              "per-step data of the scenario; lengthen time.t_end")
        for v in values:
            if not math.isfinite(v):  # the kernel trusts its exogenous signals to be finite
                raise OnlineError(f"{m['kind']} {m['name']}: step {k}: an input is {v!r}; "
                                  "expected a finite number (the state is unchanged)")
        row = self._row
        if self._exo is not None and self._exo.shape[0]:
            row[:] = self._exo[k if k < self._exo.shape[0] else -1]
        for i, v in zip(self._in, values, strict=True):
            row[i] = v
        status, _, fault = step_loop(k, k + 1, phase, *self._args)
        if status != STATUS_OK:
            m["stopped"] = self._fault(status, fault)
            raise OnlineError(f"{m['kind']} {m['name']}: step {k} (t = {k * m['dt']:g} s) "
                              f"{m['stopped']}")
        if phase == STEP_FULL:
            m["k"] = k + 1

    def _fault(self, status: int, fault: int) -> str:
        names = self._meta["signal_names"]
        if status == STATUS_DIVERGED:
            bound = float(self._state["bound"])
            bad = [names[i] for i in range(len(names)) if not abs(self._sig[i]) <= bound
                   or not math.isfinite(self._sig[i])]
            return f"diverged ({', '.join(bad[:3]) or 'a signal'} beyond ±{bound:g})"
        return f"failed: an estimator's state became non-finite (row {fault})"


class Controller(_Stepped):
    """The controller side of a case: every compensator and the controller, ``u = step(r, y)``.

    Build it with :meth:`from_scenario` (or :meth:`from_json`). Per step ``k``: :meth:`step`
    runs the kernel's step ``k`` on the controller's elements with ``r(k)`` and ``y_meas(k)``
    as inputs and returns the command the plant side receives (:attr:`command`).
    """

    @staticmethod
    def _inputs_of(command: str) -> tuple[str, ...]:
        return ("r", "y_meas")

    @classmethod
    def from_scenario(cls, source, case: str | None = None, *,
                      overrides: Sequence[str] | Mapping[str, Any] | None = None,
                      cache_dir: str | None = None) -> Controller:
        """The controller of one case of a scenario.

        Parameters
        ----------
        source : path-like, str or mapping
            A scenario file, YAML text or mapping (:func:`~delaycomp.scenario.load_scenario`).
        case : str, optional
            The case; may be omitted when the scenario has one.
        overrides : list of str or mapping, optional
            ``--set`` overrides (``"time.t_end=50"``), or ``{"time.t_end": 50}``.
        cache_dir : str, optional
            Design cache (H∞, MP approximation).

        Raises
        ------
        OnlineCutError
            The controller reads what a real controller cannot (docs/methods/online.md).
        """
        cut, name = _cut(source, case, overrides, cache_dir)
        obj = cls._from_compiled(compile_diagram(cut.controller), name, cut.command,
                                 cut.actuator_side)
        obj._meta["out"] = cut.command
        obj._bind()
        return obj

    @property
    def command(self) -> str:
        """The signal :meth:`step` returns: ``u`` (``u_sat``), or ``u_actuator`` when the
        controller holds the input delay (:attr:`actuator_side`)."""
        return str(self._meta["command"])

    @property
    def actuator_side(self) -> bool:
        """The controller holds the case's (constant) input delay: a DOB at the plant, which
        subtracts d̂ after the delay, runs at the actuator; the plant side then has none."""
        return bool(self._meta["actuator_side"])

    def reference(self) -> float:
        """``r(k)`` of the scenario's reference at the current step (no side effect)."""
        k, exo = self.k, self._exo
        if exo is None or k >= exo.shape[0]:
            raise OnlineError(f"Controller {self.name}: the scenario's reference ends at step "
                              f"{0 if exo is None else exo.shape[0]}; give r yourself")
        return float(exo[k, self._in[0]])

    def step(self, r: float, y: float) -> float:
        """Run step ``k``: outputs and updates with reference ``r`` and measurement ``y``;
        ``k += 1``.

        Returns
        -------
        float
            The command of step ``k`` (:attr:`command`).
        """
        self._run((r, y), STEP_FULL)
        return float(self._sig[self._out])


class Plant(_Stepped):
    """The plant side of a case: input delay, plant, output delay, disturbances and noise, as the
    simulator has them (the same seeded samples).

    Per step ``k``: :meth:`measure` gives ``y_meas(k)`` (it needs no ``u(k)``), :meth:`apply`
    finishes step ``k`` with the command ``u(k)``.
    """

    @staticmethod
    def _inputs_of(command: str) -> tuple[str, ...]:
        return (command,)

    @classmethod
    def from_scenario(cls, source, case: str | None = None, *,
                      overrides: Sequence[str] | Mapping[str, Any] | None = None,
                      cache_dir: str | None = None) -> Plant:
        """The plant side of one case; arguments as :meth:`Controller.from_scenario`.

        Raises
        ------
        OnlineCutError
            ``y_meas(k)`` depends on ``u(k)`` (no input or output delay of a whole step and a
            biproper plant): a loop that sends y before it knows u cannot run it.
        """
        cut, name = _cut(source, case, overrides, cache_dir)
        c = compile_diagram(cut.plant)
        _check_causal(c, name, cut.actuator_side)
        obj = cls._from_compiled(c, name, cut.command, cut.actuator_side)
        obj._meta["out"] = "y_meas"
        obj._bind()
        return obj

    def measure(self) -> float:
        """``y_meas(k)`` (no side effect: the output phase of step ``k`` alone)."""
        self._run((self._meta["last_command"],), STEP_OUTPUTS)
        return float(self._sig[self._out])

    def apply(self, u: float) -> None:
        """Finish step ``k`` with the command ``u(k)`` (its outputs, then its updates);
        ``k += 1``."""
        self._run((u,), STEP_FULL)
        self._meta["last_command"] = float(u)


def _check_causal(c: CompiledLoop, name: str, actuator_side: bool) -> None:
    """Refuse a plant side whose ``y_meas(k)`` depends on the command of step ``k``: every link
    of the chain input delay → plant → output delay has feedthrough."""
    if c.rls.tab.shape[0] or c.banks.tab.shape[0] or (
            c.schedules.tab.shape[0] and (c.schedules.tab[:, SCHED_MODE] != 0).any()):
        raise OnlineCutError(f"case {name}: an estimator on the plant's side")  # pragma: no cover
    rows = dict(zip(c.order, zip(c.order_kind.tolist(), c.order_idx.tolist(), strict=True),
                    strict=True))

    def through(element: str) -> bool:
        if element not in rows:
            return True  # absent: the signal passes as it is
        kind, j = rows[element]
        if kind == KIND_STATIC:
            return True
        if kind == KIND_DELAY:
            return bool(c.delay.tab[j, DELAY_FT])
        if kind == KIND_LTI:
            return bool(c.lti.tab[j, LTI_FT])
        return True  # pragma: no cover

    chain = ("plant", "output_delay") if actuator_side else ("input_delay", "plant",
                                                             "output_delay")
    if all(through(e) for e in chain):
        raise OnlineCutError(
            f"case {name}: y_meas(k) depends on u(k) — no delay of a whole step between them "
            "and the plant has feedthrough (biproper); a loop that sends y before it receives "
            "u cannot run it (give the case an input or output delay, or a strictly proper "
            "plant)")


def pair(source, case: str | None = None, *,
         overrides: Sequence[str] | Mapping[str, Any] | None = None,
         cache_dir: str | None = None) -> tuple[Controller, Plant]:
    """The :class:`Controller` and :class:`Plant` of one case from one build of it."""
    cut, name = _cut(source, case, overrides, cache_dir)
    ctrl = Controller._from_compiled(compile_diagram(cut.controller), name, cut.command,
                                     cut.actuator_side)
    ctrl._meta["out"] = cut.command
    ctrl._bind()
    c = compile_diagram(cut.plant)
    _check_causal(c, name, cut.actuator_side)
    plant = Plant._from_compiled(c, name, cut.command, cut.actuator_side)
    plant._meta["out"] = "y_meas"
    plant._bind()
    return ctrl, plant
