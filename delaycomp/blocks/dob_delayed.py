"""The DOB on the controller side for time-delayed systems (Figs 1.6, 7.1; Kato et al. [12]).

It compares y with the model's response to a delayed copy of its own command,
``d̂ = Q·Pm⁻¹·y_meas − Q·e^(−sτ_m)·u_cmd``, with ``Pm`` and ``Q`` designed as for the ``dob``.

Method: docs/methods/nmp_dob.md
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pydantic import Field

from ..errors import TopologyError
from ..loop import DelayElement, LTIElement, Term, signal_sum, summing_element
from ..registry import register
from .dob import DisturbanceObserver
from .lti import tf_to_ss

__all__ = ["DelayedDisturbanceObserver"]


@register("dob_delayed", kind="compensator")
class DelayedDisturbanceObserver(DisturbanceObserver):
    summary = ("DOB on the controller side for time-delayed systems (Figs 1.6/7.1, Kato et al.): "
               "d̂ = Q·Pm⁻¹·y − Q·e^(−sτ_m)·(u − d̂), subtracted from u before the delay; "
               "Pm/Q as the `dob` (exact or MP approximation); records dob_delayed/d_hat")
    slot = "plant_input"

    class Params(DisturbanceObserver.Params):
        tau: float | None = Field(None, ge=0, strict=True, allow_inf_nan=False,
                                  description="model delay τ_m of the delayed command copy "
                                              "(default: the case's constant input + output "
                                              "delay)", json_schema_extra={"unit": "s"})

    def build(self, loop) -> None:
        p = self.params
        ctx = loop.ctx
        (plant_num, plant_den), _, (n_pm, d_pm), (nq, dq), r_pm, description, _ = \
            self.designed(loop, "dob_delayed")
        pm, q = (tuple(n_pm), tuple(d_pm)), (tuple(nq), tuple(dq))
        tau_m = p.tau if p.tau is not None else loop.constant_loop_delay("dob_delayed")
        if tau_m < loop.dt:
            raise TopologyError(f"dob_delayed: the model delay {tau_m:g} s is shorter than one "
                                f"step ({loop.dt:g} s): use the `dob` at the plant instead")
        if tau_m >= loop.case.time.t_end:
            raise TopologyError(f"dob_delayed: the model delay {tau_m:g} s is not shorter than "
                                f"the run ({loop.case.time.t_end:g} s)")
        u_src = loop.u_source
        # u_cmd = u − d̂, and its delayed copy (the model delay breaks the loop through d̂)
        loop.add(summing_element("dob_delayed/u_cmd",
                                 (Term(u_src), Term("dob_delayed/d_hat", -1.0)),
                                 "dob_delayed/u_cmd"))
        loop.add(DelayElement("dob_delayed/model_delay", signal_sum("dob_delayed/u_cmd"),
                              "dob_delayed/u_cmd_delayed", float(tau_m)))
        q_inv = tf_to_ss(np.polymul(nq, d_pm), np.polymul(dq, n_pm))
        loop.add(LTIElement("dob_delayed/q_inverse", q_inv, ((Term("y_meas"),),),
                            ("dob_delayed/q_y",), method=p.discretization))
        loop.add(LTIElement("dob_delayed/q_filter", tf_to_ss(nq, dq),
                            ((Term("dob_delayed/u_cmd_delayed"),),), ("dob_delayed/q_u",),
                            method=p.discretization))
        loop.add(summing_element("dob_delayed/d_hat",
                                 (Term("dob_delayed/q_y"), Term("dob_delayed/q_u", -1.0)),
                                 "dob_delayed/d_hat"))
        # −d̂ through the plant's own input delay τ_i(t) (linear: the same as delaying u − d̂)
        case = loop.case
        if case.delay.is_zero():
            d_in = "dob_delayed/d_hat"
        else:
            loop.add(DelayElement("dob_delayed/channel_delay", signal_sum("dob_delayed/d_hat"),
                                  "dob_delayed/d_hat_delayed",
                                  np.asarray(case.delay.schedule(loop.t), float)))
            d_in = "dob_delayed/d_hat_delayed"
        loop.slot("plant_input").append(Term(d_in, -1.0))
        loop.record_signal("dob_delayed/d_hat", "dob_delayed/d_hat", "plant input units")
        info: dict[str, Any] = {"inverse": p.inverse, "description": description,
                                "placement": "controller side, before the input delay",
                                "tau_model": float(tau_m), "u_source": u_src,
                                "pm_num": list(pm[0]), "pm_den": list(pm[1]),
                                "q_num": list(q[0]), "q_den": list(q[1]),
                                "pm_relative_degree": r_pm}
        # small-gain reading of the estimator loop through the delay: max |Q·(Pm⁻¹P − 1)|
        w = np.logspace(-4, 4, 4000)
        s = 1j * w
        ratio = (np.polyval(plant_num, s) * np.polyval(d_pm, s)
                 / (np.polyval(plant_den, s) * np.polyval(n_pm, s)))
        qv = np.polyval(nq, s) / np.polyval(dq, s)
        sg = float(np.max(np.abs(qv * (ratio - 1.0))))
        info["small_gain"] = sg
        if sg >= 1.0:
            ctx.warn(f"dob_delayed: max |Q·(Pm⁻¹P − 1)| = {sg:.3g} ≥ 1: the estimator loop "
                     f"through the model delay may be unstable; {description}")
        loop.design["dob_delayed"] = info
        # the estimator loop runs through the model delay: the loop without it is no longer
        # the real one, and a Smith predictor after this block must not build on it
        main = loop.loops.get("main")
        if main is not None:
            loop.loops["main"] = dataclasses.replace(
                main, exact=False, description=f"{main.description} — without the "
                "controller-side DOB, which this loop does not include")
