"""A third-party compensator for delaycomp, as docs/extending.md builds it: the filtered Smith
predictor (a robustness filter F on the predictor's model error), registered through the
entry-point group ``delaycomp.blocks`` of this distribution's metadata. It uses only the public
toolkit: the block base classes, the shared parameter types and :mod:`delaycomp.loop`."""

from __future__ import annotations

import control
from pydantic import Field

from delaycomp.blocks import Compensator, Params
from delaycomp.blocks.parameters import LTIModel
from delaycomp.loop import DelayElement, LoopSpec, LTIElement, Term, signal_sum
from delaycomp.registry import register

__all__ = ["FilteredSmithPredictor"]


@register("filtered_smith", kind="compensator")
class FilteredSmithPredictor(Compensator):
    summary = ("filtered Smith predictor: e = r − P_m·u − F·(y_meas − P_m·e^(−sτ)·u), "
               "F = 1/(T_f·s + 1); records filtered_smith/y_pred")
    slot = "feedback"

    class Params(Params):
        model: LTIModel = Field(None, description="model P_m (default: the case's plant)")
        t_f: float = Field(1.0, gt=0, description="time constant of the robustness filter F",
                           json_schema_extra={"unit": "s"})

    def build(self, loop) -> None:
        p = self.params
        sys, method, every, blk = loop.model(p.model)
        tau = loop.constant_loop_delay("filtered_smith")
        u = loop.u_source
        loop.add(LTIElement("filtered_smith/model", sys, ((Term(u),),),
                            ("filtered_smith/y_model",), method=method, every=every))
        loop.add(DelayElement("filtered_smith/model_delay", signal_sum(u),
                              "filtered_smith/u_delayed", tau))
        loop.add(LTIElement("filtered_smith/delayed_model", sys,
                            ((Term("filtered_smith/u_delayed"),),), ("filtered_smith/y_hat",),
                            method=method, every=every))
        # F acts on the model error y_meas − ŷ (zero when model and delay are exact)
        f = control.ss(control.tf([1.0], [p.t_f, 1.0]))
        loop.add(LTIElement("filtered_smith/filter", f,
                            ((Term("y_meas"), Term("filtered_smith/y_hat", -1.0)),),
                            ("filtered_smith/correction",), method="tustin"))
        # e = r − [y_model + F·(y_meas − ŷ)]: the feedback slot's −y_meas is replaced
        slot = loop.slot("feedback")
        slot.remove(Term("y_meas", -1.0))
        slot.extend([Term("filtered_smith/y_model", -1.0),
                     Term("filtered_smith/correction", -1.0)])
        loop.record_signal("filtered_smith/correction", "filtered_smith/correction",
                           "plant output units")
        loop.keep_uncompensated()
        loop.loops["main"] = LoopSpec(control.series(loop.controller_model, sys), 0.0,
                                      "L = K·P_m, no delay: the loop the controller closes "
                                      "when the model is exact")
        loop.design["filtered_smith"] = {"tau_model": tau, "t_f": p.t_f,
                                         "model": loop.coefficients(blk)}
