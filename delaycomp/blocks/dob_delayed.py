"""The DOB on the controller side, modified for time-delayed systems (Figs 1.6, 7.1; Kato et al.
[12] in the thesis).

The classical DOB (Fig 2.1, :mod:`delaycomp.blocks.dob`) sits next to the plant and compares y
with the model's response to the command the plant receives *now*. On the controller side that
command only reaches the plant τ later, so the modified DOB compares y with the *delayed* model
response: it keeps a delayed copy of its own command::

    u_cmd = u − d̂                                  (before the input delay; the plant gets
                                                    u_cmd(t − τ) + d)
    d̂     = Q·Pm⁻¹ · y_meas − Q · e^(−sτ_m) · u_cmd   (Fig 1.6)

With ``Pm = P`` and ``τ_m = τ``: ``Q·Pm⁻¹·y = Q·e^(−sτ)·u_cmd + Q·d``, so ``d̂ = Q·d`` and the
plant's input is ``u(t − τ) + d(t) − (Q·d)(t − τ)``: a constant disturbance is removed at steady
state (Q(0) = 1), whatever the delay (tests/test_combined.py); a disturbance faster than ≈ 1/τ is
not — the estimate arrives τ late, which no placement on the controller side can avoid.

``Pm`` and ``Q`` are designed exactly as for the DOB at the plant, by
:meth:`delaycomp.blocks.dob.DisturbanceObserver.design` (imported, not copied): ``inverse:
exact`` is the classical inverse (unstable on an NMP plant, eq. 2-6), ``inverse: mp_approx`` the
NMP-DOB's MP approximation of the RHP-zero factor (ch. 5.3). With an approximate model the
estimator's loop closes through the delay, ``d̂ = Q(Pm⁻¹P − 1)·e^(−sτ)·u_cmd + …``: it is stable
when ``|Q·(Pm⁻¹P − 1)| < 1`` at every frequency (small gain), which a slow enough Q gives. ``q_tau:
auto`` still picks τ_Q by the plant-side DOB's inner-loop criterion; the small-gain number is
stored in the design (``small_gain``, 0.45 for eq. 5-9 on the Tower Trainer 60) and a value ≥ 1
warns.

The loop builder has no slot between the controller and the input delay, so ``−d̂`` enters the
``plant_input`` slot through its own copy of the case's input delay τ_i(t): the delay line is
linear, so ``delay(u) − delay(d̂) = delay(u − d̂)`` exactly, on a varying schedule too.
``u`` is the controller output (the saturated u when a saturation acts: the DOB then corrects
after the saturation). A Smith predictor in the same case keeps reading ``u``, the controller's
own command (Fig 7.1: the SP predicts the controller's loop, the DOB removes d).

Recorded: ``dob_delayed/d_hat``. Design details under the case's design ``dob_delayed``.
"""

from __future__ import annotations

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
