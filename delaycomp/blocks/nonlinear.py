"""Memoryless nonlinearities on the control signal u."""

from __future__ import annotations

from pydantic import Field, model_validator

from ..loop import StaticElement
from ..registry import register
from .base import Nonlinearity, Params

__all__ = ["Saturation"]


@register("saturation", kind="nonlinearity")
class Saturation(Nonlinearity):
    summary = "clip u to [lower, upper] (plant input units)"

    class Params(Params):
        lower: float = Field(..., description="lower limit")
        upper: float = Field(..., description="upper limit")

        @model_validator(mode="after")
        def _order(self):
            if not self.lower < self.upper:
                raise ValueError(f"lower ({self.lower}) must be below upper ({self.upper})")
            return self

    def element(self, name, input_, output):
        return StaticElement(name, "saturation", input_, output,
                             (self.params.lower, self.params.upper))
