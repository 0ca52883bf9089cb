"""Transport delays τ(t): constant, piecewise-constant, piecewise-linear and sinusoidal schedules.

A schedule gives τ in seconds at each loop time; the kernel reads its delay line at t − τ(t),
interpolating linearly between stored samples, and never reads the future.

Method: docs/methods/simulation_kernel.md
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from ..registry import register
from .base import DelayBlock, Params

__all__ = ["ConstantDelay", "PiecewiseConstantDelay", "PiecewiseLinearDelay", "SinusoidalDelay"]

_S = {"unit": "s"}


@register("constant", kind="delay")
class ConstantDelay(DelayBlock):
    summary = "constant delay `tau`"

    class Params(Params):
        tau: float = Field(0.0, ge=0, description="delay", json_schema_extra=_S,
                           allow_inf_nan=False)

    def schedule(self, t):
        return np.full(np.shape(t), self.params.tau)

    def max_tau(self, t_end):
        return self.params.tau

    def is_zero(self):
        return self.params.tau == 0.0

    def constant_tau(self):
        return float(self.params.tau)


class _Breakpoints(Params):
    times: tuple[float, ...] = Field(..., min_length=1, description="breakpoint times, increasing",
                                     json_schema_extra=_S)
    values: tuple[float, ...] = Field(..., min_length=1, description="delay at each breakpoint",
                                      json_schema_extra=_S)

    @model_validator(mode="after")
    def _check(self):
        if len(self.times) != len(self.values):
            raise ValueError(f"times and values need the same length, found {len(self.times)} "
                             f"and {len(self.values)}")
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError(f"times must increase strictly, found {list(self.times)}")
        if min(self.values) < 0 or not np.all(np.isfinite(self.values)):
            raise ValueError(f"delays must be finite and >= 0, found {list(self.values)}")
        return self


@register("piecewise_constant", kind="delay")
class PiecewiseConstantDelay(DelayBlock):
    summary = "delay `values[i]` from `times[i]` on (values[0] before times[0])"
    Params = _Breakpoints

    def schedule(self, t):
        p = self.params
        idx = np.searchsorted(np.asarray(p.times), t, side="right") - 1
        return np.asarray(p.values)[np.clip(idx, 0, None)]

    def max_tau(self, t_end):
        return float(max(self.params.values))


@register("piecewise_linear", kind="delay")
class PiecewiseLinearDelay(DelayBlock):
    summary = "delay interpolated linearly between (times, values), held outside"

    class Params(_Breakpoints):
        pass

    def schedule(self, t):
        return np.interp(t, self.params.times, self.params.values)

    def max_tau(self, t_end):
        return float(max(self.params.values))


@register("sinusoidal", kind="delay")
class SinusoidalDelay(DelayBlock):
    summary = "mean + amplitude·sin(2π t / period + phase), e.g. 8 + 2 sin(2πt/80) s"

    class Params(Params):
        mean: float = Field(..., ge=0, description="mean delay", json_schema_extra=_S)
        amplitude: float = Field(..., ge=0, description="amplitude", json_schema_extra=_S)
        period: float = Field(..., gt=0, description="period", json_schema_extra=_S)
        phase: float = Field(0.0, description="phase", json_schema_extra={"unit": "rad"})

        @model_validator(mode="after")
        def _nonneg(self):
            if self.amplitude > self.mean:
                raise ValueError(f"amplitude ({self.amplitude}) > mean ({self.mean}) would make "
                                 "the delay negative")
            return self

    def schedule(self, t):
        p = self.params
        return p.mean + p.amplitude * np.sin(2 * np.pi * np.asarray(t) / p.period + p.phase)

    def max_tau(self, t_end):
        return self.params.mean + self.params.amplitude
