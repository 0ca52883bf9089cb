"""Value ranges of scenario parameters: one annotated type per concept, used where each parameter
is declared (block ``Params``, sections, figure options) and shown in ``docs/scenarios.md``.

Every number of a scenario is finite (the section and block models refuse ``.inf`` and ``.nan``);
the types below add the range of each concept. Ranges that depend on the case's loop step
(a multiple of ``time.dt``, at least ``time.dt``) are declared with :data:`MultipleOfDt` and
:data:`AtLeastDt` and checked when the case is validated, at the parameter's key path and line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import AfterValidator, Field

__all__ = [
    "MAX_AXIS_LIMIT",
    "MAX_COEFFICIENT",
    "MAX_INT64",
    "MAX_MODEL_ORDER",
    "MAX_POLYNOMIAL_LENGTH",
    "MAX_SEED",
    "AtLeastDt",
    "AxisLimits",
    "Coefficient",
    "DtRule",
    "Finite",
    "Fraction01",
    "MultipleOfDt",
    "NonNegative",
    "Polynomial",
    "Positive",
    "Range",
    "check_coefficient",
    "dt_rule",
    "range_text",
]

#: Largest magnitude of a polynomial coefficient, a zero, pole or gain, or a state-space entry
#: in a scenario. Far beyond any physical model (the Tower Trainer 60's largest is 7047), and
#: small enough that products of a few coefficients (realisations, designs, discretisation)
#: stay far from float overflow: 1.8e308 in a denominator is refused here, not in scipy.
MAX_COEFFICIENT = 1e12

#: Highest order of a model written in a scenario (a transfer function's degree, the number of
#: zeros or poles, a state-space model's states). Far beyond the thesis's models (order <= 5 in
#: the shipped configs; a designed H-infinity controller's is the plant's + W_S's + 1), and low
#: enough that ``validate`` (realisation, discretisation, the O(n³) eigenvalue checks of every element)
#: stays within a few seconds: measured 3.0 s for an order-200 plant against 2.9 s for order 50
#: and 4.4 s for order 500 (docs/scenarios.md, "Value ranges").
MAX_MODEL_ORDER = 100
#: Most coefficients of a polynomial (``num``, ``den``): order :data:`MAX_MODEL_ORDER`.
MAX_POLYNOMIAL_LENGTH = MAX_MODEL_ORDER + 1

#: Largest integer stored as an int64 attribute of a trace or sweep file (a seed, a sweep's
#: sample count, a stride).
MAX_INT64 = 2**63 - 1
#: Largest seed (``seed``, ``sweep.seed``, ``optimise.seed``): 2**63 − 1, an int64 attribute.
MAX_SEED = MAX_INT64

#: Largest magnitude of a figure's axis limit: matplotlib's tick locator overflows near 1.8e308.
MAX_AXIS_LIMIT = 1e100


@dataclass(frozen=True)
class Range:
    """``Annotated`` metadata: a range in words for the docs, where no bound says it."""

    text: str


@dataclass(frozen=True)
class DtRule:
    """``Annotated`` metadata of a time parameter (s) whose range depends on the loop step
    ``time.dt``; checked when the case is validated (:func:`dt_rule`)."""

    rule: str  # "multiple" or "at_least"

    @property
    def text(self) -> str:
        return ("a whole multiple of time.dt" if self.rule == "multiple"
                else ">= time.dt")


#: The parameter must be a whole multiple k·dt (k >= 1) of the loop step: a block's own rate.
MultipleOfDt = DtRule("multiple")
#: The parameter must be at least the loop step: a hold time.
AtLeastDt = DtRule("at_least")


def dt_rule(rule: DtRule, name: str, value: float, dt: float) -> str | None:
    """The error message when ``value`` (parameter ``name``, s) breaks ``rule`` for the loop
    step ``dt``, else None. A multiple is accepted within 1e-9 (the builder's tolerance)."""
    if rule.rule == "at_least":
        if value >= dt * (1 - 1e-9):
            return None
        return (f"{name} = {value:g} s is shorter than the loop step time.dt = {dt:g} s; "
                f"expected {name} >= dt")
    k = round(value / dt)
    if k >= 1 and abs(k * dt - value) <= 1e-9 * max(value, 1.0):
        return None
    below = max(1, math.floor(value / dt)) * dt
    return (f"{name} = {value:g} s is not a whole multiple of the loop step time.dt = {dt:g} s; "
            f"expected k·dt with k >= 1 (e.g. {below:g} or {below + dt:g})")


def check_coefficient(v: float) -> float:
    """A coefficient within :data:`MAX_COEFFICIENT` in magnitude (finite is checked before)."""
    if abs(v) > MAX_COEFFICIENT:
        raise ValueError(f"expected a coefficient with |c| <= {MAX_COEFFICIENT:g}, found {v!r}")
    return v


def _ordered(v: tuple[float, float]) -> tuple[float, float]:
    if not v[0] < v[1]:
        raise ValueError(f"expected limits [low, high] with low < high, found [{v[0]!r}, "
                         f"{v[1]!r}]")
    return v


#: A finite number.
Finite = Annotated[float, Field(allow_inf_nan=False)]
#: A finite number > 0 (a time constant, a period, a gain that must be positive).
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
#: A finite number >= 0 (an amplitude, a standard deviation, a delay).
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
#: A fraction in [0, 1] (a damping ratio, a forgetting factor's lower bound).
Fraction01 = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]
#: A polynomial coefficient, zero, pole, gain or matrix entry: finite, |c| <= MAX_COEFFICIENT.
Coefficient = Annotated[float, Field(allow_inf_nan=False), AfterValidator(check_coefficient),
                        Range(f"|c| <= {MAX_COEFFICIENT:g}")]
#: Polynomial coefficients, descending powers of s, as blocks take them (checked by the block's
#: validator: numbers, finite, not all zero, each |c| <= MAX_COEFFICIENT).
Polynomial = Annotated[tuple[float, ...], Field(max_length=MAX_POLYNOMIAL_LENGTH),
                       Range(f"coefficients finite, not all zero, |c| <= {MAX_COEFFICIENT:g}")]
_AxisValue = Annotated[float, Field(ge=-MAX_AXIS_LIMIT, le=MAX_AXIS_LIMIT,
                                    allow_inf_nan=False)]
#: Axis limits ``[low, high]``: finite, |v| <= MAX_AXIS_LIMIT, low < high.
AxisLimits = Annotated[tuple[_AxisValue, _AxisValue], AfterValidator(_ordered),
                       Range(f"[low, high], low < high, |v| <= {MAX_AXIS_LIMIT:g}")]


def range_text(metadata: Any) -> str | None:
    """The words of a :class:`Range` or :class:`DtRule` metadata item (None for others)."""
    if isinstance(metadata, Range | DtRule):
        return metadata.text
    return None
