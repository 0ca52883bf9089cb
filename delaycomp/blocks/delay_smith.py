"""A Smith predictor whose model delay is estimated online (thesis Fig 3.4).

``delay_estimating_smith`` keeps the known nominal model P_n (as ``adaptive_smith`` does) and
makes the delay an explicit parameter: a bank of one-gain models over a grid of candidate
delays (:class:`~delaycomp.loop.DelayBankElement`) chooses τ̂(t) by prediction error with
hysteresis, with a confidence, holding its last confident value when the confidence is low;
the SP's delayed branch is y_n(t − τ̂(t)).

Method: docs/methods/delay_estimation.md
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from ..errors import ScenarioError, TopologyError
from ..loop import DelayBankElement, LTIElement, Term, signal_sum
from ..registry import register
from .base import Compensator, Params
from .parameters import LTIModel

__all__ = ["DelayEstimatingSmithPredictor"]


@register("delay_estimating_smith", kind="compensator")
class DelayEstimatingSmithPredictor(Compensator):
    summary = ("Smith predictor with an online delay estimate (Fig 3.4): a bank of one-gain "
               "models on Δy_n over a delay grid, chosen by prediction error with hysteresis; "
               "e = r − y_meas + y_n(t − τ̂) − y_n; records smith/tau_hat, "
               "smith/tau_confidence, smith/tau_held, smith/y_hat, smith/y_n")
    slot = "feedback"

    class Params(Params):
        model: LTIModel = Field(None, description="nominal model P_n as an lti block (default: "
                                                  "the case's plant)")
        tau_max: float = Field(..., gt=0, allow_inf_nan=False,
                               description="largest candidate delay (the grid spans 0 … "
                                           "tau_max)", json_schema_extra={"unit": "s"})
        grid: float | None = Field(None, gt=0, allow_inf_nan=False,
                                   description="spacing of the candidate delays, a whole "
                                               "multiple of dt (default: dt)",
                                   json_schema_extra={"unit": "s"})
        forgetting: float = Field(0.98, gt=0, lt=1,
                                  description="forgetting factor λ of the candidates' fits "
                                              "(window ≈ dt/(1 − λ))")
        hysteresis: float = Field(0.1, ge=0, lt=1,
                                  description="switch candidate only when its residual is "
                                              "below (1 − hysteresis) × the current one's")
        resolution: float = Field(1.0, ge=0, allow_inf_nan=False,
                                  description="the confidence's runner-up is the best "
                                              "candidate more than this from the chosen one",
                                  json_schema_extra={"unit": "s"})
        excitation_rate: float = Field(1e-3, ge=1e-100, le=1e100, allow_inf_nan=False,
                                       description="RMS rate of change of y_n (in the window) "
                                                   "at which the excitation factor is 1/2",
                                       json_schema_extra={"unit": "plant output units/s"})
        hold_below: float = Field(0.5, ge=0, le=1,
                                  description="below this confidence the estimate holds its "
                                              "last confident value")
        gain: Literal["fitted", "nominal"] = Field(
            "fitted", description="the candidates' gain: fitted (g > 0 per candidate, robust "
                                  "to a model gain error) or nominal (g = 1, the model's: a "
                                  "decaying response still tells the delays apart)")
        span: float | None = Field(None, gt=0, allow_inf_nan=False,
                                   description="span of the increments Δy_n(k) = y_n(k) − "
                                               "y_n(k − span), a whole multiple of dt "
                                               "(default: dt); longer: more signal against "
                                               "measurement noise and its feedback through "
                                               "the loop",
                                   json_schema_extra={"unit": "s"})
        tau_initial: float | None = Field(None, ge=0, allow_inf_nan=False,
                                          description="delay before the first confident "
                                                      "estimate (default: tau_max/2)",
                                          json_schema_extra={"unit": "s"})

        @model_validator(mode="after")
        def _check(self):
            if self.tau_initial is not None and self.tau_initial > self.tau_max:
                raise ValueError(f"tau_initial = {self.tau_initial} s exceeds tau_max = "
                                 f"{self.tau_max} s")
            return self

    def check_timing(self, dt: float) -> None:
        """The grid must be a whole multiple of dt (:meth:`sizing`)."""
        super().check_timing(dt)
        try:
            self.sizing(dt)
        except TopologyError as err:
            raise ScenarioError(str(err), key="span" if "span" in str(err) else "grid") from None

    def sizing(self, dt: float) -> tuple[int, int, int]:
        """``(grid_step, n_grid, span)``: the candidates' spacing in loop steps, their number,
        and the increments' span in loop steps."""
        p = self.params
        span = 1 if p.span is None else round(p.span / dt)
        if p.span is not None and (span < 1 or abs(span * dt - p.span) > 1e-9 * max(p.span,
                                                                                      1.0)):
            raise TopologyError(f"delay_estimating_smith: span {p.span:g} s is not a whole "
                                f"multiple of the loop's dt = {dt:g} s")
        grid = dt if p.grid is None else p.grid
        step = round(grid / dt)
        if step < 1 or abs(step * dt - grid) > 1e-9 * max(grid, 1.0):
            raise TopologyError(f"delay_estimating_smith: grid {grid:g} s is not a whole "
                                f"multiple of the loop's dt = {dt:g} s")
        n_grid = math.floor(p.tau_max / (step * dt) + 1e-9) + 1
        if n_grid < 2:
            raise TopologyError(f"delay_estimating_smith: tau_max = {p.tau_max:g} s holds no "
                                f"second candidate at grid {grid:g} s")
        return step, n_grid, span

    def build(self, loop) -> None:
        import control

        from ..loop import LoopSpec

        p = self.params
        sys, method, m_every, blk = loop.model(p.model)
        step, n_grid, span = self.sizing(loop.dt)
        reach = (n_grid - 1) * step * loop.dt  # the largest candidate
        tau0 = min(p.tau_max / 2.0 if p.tau_initial is None else p.tau_initial, reach)
        sep = math.floor(p.resolution / (step * loop.dt) + 1e-9)
        loop.add(LTIElement("smith/nominal", sys, ((Term(loop.u_source),),), ("smith/y_n",),
                            method=method, every=m_every))
        loop.add(DelayBankElement(
            "smith/delay_bank", signal_sum("smith/y_n"), signal_sum("y_meas"), "smith/y_hat",
            "smith/tau_hat", "smith/tau_confidence", "smith/tau_held", n_grid=n_grid,
            grid_step=step, forgetting=p.forgetting, hysteresis=p.hysteresis, separation=sep,
            excitation_rate=p.excitation_rate, hold_below=p.hold_below, tau_initial=tau0,
            gain=p.gain, span=span))
        # e = r − y_meas + y_n(t − τ̂) − y_n   (eq. 3-1 with the estimated delay)
        loop.slot("feedback").extend([Term("smith/y_hat", 1.0), Term("smith/y_n", -1.0)])
        for name, unit in (("smith/y_hat", "plant output units"), ("smith/tau_hat", "s"),
                           ("smith/tau_confidence", "1"), ("smith/tau_held", "1"),
                           ("smith/y_n", "plant output units")):
            loop.record_signal(name, name, unit)
        loop.keep_uncompensated()
        loop.loops["main"] = LoopSpec(
            control.series(loop.controller_model, sys), 0.0,
            "L = K·P_n, no delay: the loop of the exact SP (eq. 3-2), reached when τ̂ = τ and "
            "P = P_n; the delay estimate varies in time, judge it by the simulation",
            exact=False)
        loop.design["smith"] = {
            "kind": "delay_bank", "delay_estimate": "bank", "tau_max": p.tau_max,
            "grid": step * loop.dt, "n_grid": n_grid, "forgetting": p.forgetting,
            "hysteresis": p.hysteresis, "separation": sep, "resolution": p.resolution,
            "excitation_rate": p.excitation_rate, "hold_below": p.hold_below,
            "tau_initial": tau0, "gain": p.gain, "span": span * loop.dt, "u_source": loop.u_source, "model": blk.spec(),
            "model_tf": loop.coefficients(blk)}
