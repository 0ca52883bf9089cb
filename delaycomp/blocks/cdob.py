"""Communication disturbance observer, CDOB (thesis ch. 2.2.3, Figs 2.4–2.6, eq. 2-18, 2-19).

Estimates the network disturbance ND = u − u·e^(−sτ) through the plant inverse and a Q-filter
and feeds back the delay-free model's response to it; no delay value is used.

Method: docs/methods/cdob.md
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..errors import DesignError
from ..loop import LTIElement, Term, summing_element
from ..registry import register
from .base import Compensator, Params
from .lti import tf_to_ss
from .parameters import Approximation, LTIModel, approximation_of

__all__ = ["CommunicationDisturbanceObserver"]


@register("cdob", kind="compensator")
class CommunicationDisturbanceObserver(Compensator):
    summary = ("communication disturbance observer (Figs 2.4–2.6, eq. 2-19): estimates the "
               "network disturbance ND = u − u·e^(−sτ) through the plant inverse and a Q-filter, "
               "feeds back P_n·ND̂; no delay value; records cdob/nd_hat")
    slot = "feedback"

    class Params(Params):
        model: LTIModel = Field(None, description="nominal model P_n as an lti block (default: "
                                                  "the case's plant)")
        inverse: Literal["auto", "exact", "mp_approx"] = Field(
            "auto", description="exact: Pm = P_n (unstable on an NMP plant); mp_approx: the "
                                "NMP-DOB's modified model (RHP-zero factor replaced by an MP "
                                "approximation); auto: exact when P_n is minimum phase")
        approximation: Approximation = Field("5-9", description="mp_approx: a thesis equation (\"5-9\") "
                                                      "or {num, den}")
        q_tau: float = Field(..., gt=0, allow_inf_nan=False,
                             description="binomial Q = 1/(q_tau·s + 1)^q_order time constant",
                             json_schema_extra={"unit": "s"})
        q_order: int = Field(2, ge=1, le=8, description="binomial order of Q (≥ relative "
                                                         "degree of Pm)")
        discretization: str = Field("tustin", description="discretisation of Q and Q·Pm⁻¹")


    def design(self, num, den):
        """``(inverse used, Pm (num, den), Q (num, den), Q·Pm⁻¹ (num, den), warnings)``."""
        from ..design import qfilter

        p = self.params
        z = np.roots(num)
        nmp = bool(z.size and np.max(z.real) >= 0)
        inverse = p.inverse if p.inverse != "auto" else ("mp_approx" if nmp else "exact")
        warnings = []
        if inverse == "exact":
            pm = (tuple(num), tuple(den))
            if nmp:
                warnings.append(f"cdob: exact inverse of a non-minimum-phase model (zeros "
                                f"{np.round(z[z.real >= 0], 6)}): Q·Pm⁻¹ is unstable, so is the "
                                "observer (thesis ch. 2.2.3)")
        else:
            approx = approximation_of(p.approximation)
            try:
                nm = qfilter.modified_nominal_model(num, den, approx)
            except ValueError as err:
                raise DesignError(f"cdob: {err}") from None
            pm = (nm.num, nm.den)
        qtf = qfilter.binomial_q(p.q_tau, p.q_order)
        q = (tuple(np.ravel(qtf.num[0][0])), tuple(np.ravel(qtf.den[0][0])))
        r_pm = qfilter.relative_degree(*pm)
        if p.q_order < r_pm:
            raise DesignError(f"cdob: Q·Pm⁻¹ is improper: Pm has relative degree {r_pm}, so "
                              f"q_order must be ≥ {r_pm} (found {p.q_order})")
        # polynomial products (not q_times_inverse's MP check): the exact inverse of an NMP
        # model keeps its unstable poles, the point of that case
        qi = (tuple(np.polymul(q[0], pm[1])), tuple(np.polymul(q[1], pm[0])))
        return inverse, pm, q, qi, warnings

    def build(self, loop) -> None:
        import control

        from ..loop import LoopSpec

        p = self.params
        sys, method, every, blk = loop.model(p.model)
        tf = control.tf(sys)
        num, den = np.ravel(tf.num[0][0]), np.ravel(tf.den[0][0])
        if p.model is None:
            num, den = (np.asarray(c, float) for c in loop.case.plant.coefficients(loop.ctx))
        inverse, pm, q, qi, warnings = self.design(num, den)
        for w in warnings:
            loop.ctx.warn(w)
        u_src = loop.u_source
        loop.add(LTIElement("cdob/q_filter", tf_to_ss(*q), ((Term(u_src),),), ("cdob/q_u",),
                            method=p.discretization))
        loop.add(LTIElement("cdob/q_inverse", tf_to_ss(*qi), ((Term("y_meas"),),),
                            ("cdob/q_y",), method=p.discretization))
        loop.add(summing_element("cdob/nd_hat", (Term("cdob/q_u"), Term("cdob/q_y", -1.0))))
        loop.add(LTIElement("cdob/model", sys, ((Term("cdob/nd_hat"),),), ("cdob/y_nd",),
                            method=method, every=every))
        loop.slot("feedback").append(Term("cdob/y_nd", -1.0))
        loop.record_signal("cdob/nd_hat", "cdob/nd_hat", "plant input units")
        loop.record_signal("cdob/y_nd", "cdob/y_nd", "plant output units")
        loop.keep_uncompensated()
        loop.loops["main"] = LoopSpec(
            control.series(loop.controller_model, sys), 0.0,
            "L = K·P_n, no delay: the CDOB's ideal limit (Q = 1, exact inverse); with the real "
            "Q the loop K·(Q·P_n + (1 − Q·P_n/Pm)·P·e^(−sτ)) is judged by the simulation",
            exact=False)
        s0 = 1e-9  # P_n/Pm at DC (the integrators of both cancel)
        pn_over_pm_dc = float(np.real(np.polyval(num, s0) * np.polyval(pm[1], s0)
                                      / (np.polyval(den, s0) * np.polyval(pm[0], s0))))
        loop.design["cdob"] = {"inverse": inverse, "pm_num": list(pm[0]), "pm_den": list(pm[1]),
                               "q_num": list(q[0]), "q_den": list(q[1]), "q_tau": p.q_tau,
                               "q_order": p.q_order, "u_source": u_src, "model": blk.spec(),
                               "model_tf": loop.coefficients(blk),
                               "pn_over_pm_dc": pn_over_pm_dc}
