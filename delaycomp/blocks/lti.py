"""Linear time-invariant blocks for the plant and controller slots (and filters).

Polynomials are coefficient lists in descending powers of s: ``[1, 2, 3]`` is s² + 2s + 3. A block
is continuous; it is discretised at build time with its ``discretization`` method (plant default:
exact ZOH; the H∞ controller: Tustin).

Method: docs/methods/simulation_kernel.md; ``hinf_mixsyn``: docs/methods/hinf.md
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

import numpy as np

if TYPE_CHECKING:  # python-control is imported where a system is made, not to read a scenario
    import control
from pydantic import Field, field_validator, model_validator

from ..design.plants import TOWER_TRAINER_60_DEN, TOWER_TRAINER_60_NUM
from ..design.polynomials import as_polynomial, companion_form
from ..errors import DesignInputError, ScenarioError
from ..loop import DISCRETISATION_METHODS
from ..registry import register
from ..scenario.ranges import (
    MAX_COEFFICIENT,
    MAX_MODEL_ORDER,
    Coefficient,
    MultipleOfDt,
    Polynomial,
)
from .base import LTIBlock, Params

__all__ = [
    "HinfMixsyn",
    "StateSpaceBlock",
    "TowerTrainer60",
    "TransferFunction",
    "ZerosPolesGain",
    "check_polynomial",
]


_METHOD = Field(None, description="discretisation method: " + ", ".join(DISCRETISATION_METHODS)
                + " (default: the block's own)")
#: A block's own sample time, s: a whole multiple of the loop's dt (None: dt).
SampleTime = Annotated[float | None, MultipleOfDt]
_SAMPLE_TIME = Field(None, gt=0, description="run this block at its own, slower sample time (a "
                     "whole multiple of the loop's dt; input sampled, output held); default: dt",
                     json_schema_extra={"unit": "s"})


def check_polynomial(v: Any, what: str) -> tuple[float, ...]:
    """A block's coefficient list, validated (:func:`delaycomp.design.polynomials.as_polynomial`):
    numbers, finite, not all zero, each within ``MAX_COEFFICIENT`` in magnitude."""
    coefficients = tuple(as_polynomial(v, what).tolist())
    # the values as written (leading zeros kept), so the index is the key
    for i, c in enumerate(np.atleast_1d(np.asarray(v, float)).tolist()):
        if abs(c) > MAX_COEFFICIENT:
            # a ScenarioError: its key (the index) is appended to the field's key path
            raise ScenarioError(f"expected a coefficient with |c| <= {MAX_COEFFICIENT:g} "
                                f"(MAX_COEFFICIENT), found {c!r}", key=str(i))
    return coefficients


def tf_to_ss(num, den) -> control.StateSpace:
    """An exact (controller-canonical) realisation of num/den.

    python-control's conversion goes through a minimal-realisation routine that leaves 1e-15
    round-off where the companion form has exact zeros (the integrator of eq. 5-1 among them);
    scipy's companion form keeps the coefficients as given.

    Parameters
    ----------
    num, den : sequence of float
        Numerator and denominator, descending powers of s (proper: ``len(num) <= len(den)``).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> from delaycomp.blocks.lti import tf_to_ss
    >>> sys = tf_to_ss([1.0], [1.0, 3.0, 2.0])                  # 1/(s² + 3s + 2)
    >>> sys.A.tolist(), sys.B.tolist(), sys.C.tolist(), sys.D.tolist()
    ([[-3.0, -2.0], [1.0, 0.0]], [[1.0], [0.0]], [[0.0, 1.0]], [[0.0]])
    """
    import control

    given = f"num {list(num)} / den {list(den)}"
    A, B, C, D = companion_form(num, den)
    if A.shape[0] == 0:  # a static gain: one state that nothing drives or reads, as scipy gives
        A, B, C = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1))
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(C)) and np.all(np.isfinite(D))):
        raise DesignInputError(f"{given}: the leading "
                               "denominator coefficient is too small against the others "
                               "(the realisation overflows); rescale the model")
    return control.ss(A, B, C, D)


def _check_method(v):
    if v is not None and v not in DISCRETISATION_METHODS:
        raise ValueError(f"unknown discretisation {v!r}; expected one of "
                         + ", ".join(DISCRETISATION_METHODS))
    return v


class _TFParams(Params):
    num: Polynomial = Field(..., description="numerator, descending powers of s")
    den: Polynomial = Field(..., description="denominator, descending powers of s")
    discretization: str | None = _METHOD
    sample_time: SampleTime = _SAMPLE_TIME

    @field_validator("num", "den", mode="before")
    @classmethod
    def _poly(cls, v, info):
        return check_polynomial(v, info.field_name)

    _method = field_validator("discretization")(_check_method)

    @model_validator(mode="after")
    def _proper(self):
        if len(self.num) > len(self.den):
            raise ValueError(f"improper transfer function: numerator degree {len(self.num) - 1} "
                             f"> denominator degree {len(self.den) - 1}; a simulated block must "
                             "be proper")
        return self


@register("tf", kind="lti")
class TransferFunction(LTIBlock):
    summary = "transfer function num(s)/den(s)"
    Params = _TFParams

    def coefficients(self, ctx):
        return self.params.num, self.params.den

    def system(self, ctx):
        return tf_to_ss(self.params.num, self.params.den)


@register("zpk", kind="lti")
class ZerosPolesGain(LTIBlock):
    summary = "zeros, poles (numbers or [re, im] pairs, conjugates added) and gain"

    class Params(Params):
        zeros: tuple[Any, ...] = Field((), max_length=MAX_MODEL_ORDER,
                                       description="zeros, rad/s; complex as [re, im]")
        poles: tuple[Any, ...] = Field(..., max_length=MAX_MODEL_ORDER,
                                       description="poles, rad/s; complex as [re, im]")
        gain: Coefficient = Field(..., description="gain k in k·Π(s − z)/Π(s − p)")
        discretization: str | None = _METHOD
        sample_time: SampleTime = _SAMPLE_TIME

        @field_validator("zeros", "poles", mode="before")
        @classmethod
        def _roots(cls, v, info):
            if not isinstance(v, list | tuple):
                raise ValueError(f"{info.field_name} must be a list, found {v!r}")
            out = []
            for i, r in enumerate(v):
                if isinstance(r, list | tuple) and len(r) == 2 and all(
                        isinstance(c, int | float) and not isinstance(c, bool) for c in r):
                    root = (float(r[0]), float(r[1]))
                elif isinstance(r, int | float) and not isinstance(r, bool):
                    root = (float(r), 0.0)
                else:
                    raise ValueError(f"{info.field_name}[{i}] must be a number or [re, im], "
                                     f"found {r!r}")
                if not all(math.isfinite(c) and abs(c) <= MAX_COEFFICIENT for c in root):
                    raise ScenarioError(f"expected a finite root with |re|, |im| <= "
                                        f"{MAX_COEFFICIENT:g} (MAX_COEFFICIENT), found {r!r}",
                                        key=str(i))
                out.append(root)
            return tuple(out)

        _method = field_validator("discretization")(_check_method)

        @model_validator(mode="after")
        def _proper(self):
            if len(self._expand(self.zeros)) > len(self._expand(self.poles)):
                raise ValueError("improper: more zeros than poles")
            return self

        @staticmethod
        def _expand(roots):
            out = []
            for re, im in roots:
                out.append(complex(re, im))
                if im != 0.0:
                    out.append(complex(re, -im))  # conjugate, so the polynomial is real
            return out

    def system(self, ctx):
        return tf_to_ss(*self.coefficients(ctx))

    def coefficients(self, ctx):
        p = self.params
        num = np.real(np.poly(p._expand(p.zeros))) * p.gain if p.zeros else np.array([p.gain])
        return tuple(num), tuple(np.real(np.poly(p._expand(p.poles))))


@register("ss", kind="lti")
class StateSpaceBlock(LTIBlock):
    summary = "state space A, B, C, D (SISO); loads a controller exported by `design hinf`"

    class Params(Params):
        A: tuple[tuple[Coefficient, ...], ...] = Field(..., max_length=MAX_MODEL_ORDER,
                                                       description="n×n state matrix")
        B: tuple[tuple[Coefficient, ...], ...] = Field(..., description="n×1 input matrix")
        C: tuple[tuple[Coefficient, ...], ...] = Field(..., description="1×n output matrix")
        D: tuple[tuple[Coefficient, ...], ...] = Field(((0.0,),), description="1×1 feedthrough")
        discretization: str | None = _METHOD
        sample_time: SampleTime = _SAMPLE_TIME

        _method = field_validator("discretization")(_check_method)

        @model_validator(mode="after")
        def _shapes(self):
            n = len(self.A)
            if any(len(row) != n for row in self.A):
                raise ValueError(f"A must be square, found rows of lengths "
                                 f"{[len(r) for r in self.A]}")
            if len(self.B) != n or any(len(r) != 1 for r in self.B):
                raise ValueError(f"B must be {n}×1")
            if len(self.C) != 1 or len(self.C[0]) != n:
                raise ValueError(f"C must be 1×{n}")
            if len(self.D) != 1 or len(self.D[0]) != 1:
                raise ValueError("D must be 1×1")
            if not all(np.isfinite(np.concatenate([np.ravel(m) for m in
                                                   (self.A, self.B, self.C, self.D) if len(m)]))):
                raise ValueError("matrices must be finite")
            return self

    def system(self, ctx):
        import control

        p = self.params
        return control.ss(np.array(p.A, float).reshape(len(p.A), len(p.A)),
                          np.array(p.B, float).reshape(len(p.A), 1),
                          np.array(p.C, float).reshape(1, len(p.A)), np.array(p.D, float))


@register("tower_trainer_60", kind="lti")
class TowerTrainer60(LTIBlock):
    summary = ("Tower Trainer 60 altitude/elevator model, eq. 5-1 (RHP zero ≈ 12.449 rad/s; "
               "units not stated in the thesis)")

    class Params(Params):
        discretization: str | None = _METHOD
        sample_time: SampleTime = _SAMPLE_TIME
        _method = field_validator("discretization")(_check_method)

    num: ClassVar = TOWER_TRAINER_60_NUM
    den: ClassVar = TOWER_TRAINER_60_DEN

    def coefficients(self, ctx):
        return self.num, self.den

    def system(self, ctx):
        return tf_to_ss(self.num, self.den)


# eq. 5-5
_WS_NUM = (1.0, 1.84, 0.846)
_WS_DEN = (0.001, 1.002, 1.84, 1.84e-06)


@register("hinf_mixsyn", kind="lti")
class HinfMixsyn(LTIBlock):
    """H∞ mixed-sensitivity controller designed against the case's plant (eq. 5-2…5-5)."""

    summary = ("H∞ mixed-sensitivity controller for the case's plant (eq. 5-5 weights; "
               "W_T pole at −0.001, see docs); designed at build time and cached")
    default_method = "tustin"

    class Params(Params):
        ws_num: Polynomial = Field(_WS_NUM, description="W_S numerator (eq. 5-5)")
        ws_den: Polynomial = Field(_WS_DEN, description="W_S denominator (eq. 5-5)")
        wt_gain: float = Field(0.2, gt=0, description="W_T = wt_gain·s·s/(s − wt_pole): 1/5")
        wt_pole: float = Field(-0.001, lt=0, description="W_T's pole; the thesis prints +0.001, "
                               "which no controller can stabilise", json_schema_extra={
                                   "unit": "rad/s"})
        eps_u: float = Field(1e-2, gt=0, description="constant control weight z3 = eps_u·u")
        shift: float = Field(1e-4, gt=0, description="design model's integrator s → s + shift",
                             json_schema_extra={"unit": "rad/s"})
        backoff: float = Field(0.0013, ge=0, description="γ = γ_opt·(1 + backoff)")
        timeout: float = Field(120.0, gt=0, description="synthesis time limit",
                               json_schema_extra={"unit": "s"})
        reduce_above: float | None = Field(
            None, gt=0, description="residualise controller poles faster than this (matchdc); "
                                    "margins before and after are reported",
            json_schema_extra={"unit": "rad/s"})
        discretization: str | None = _METHOD
        sample_time: SampleTime = _SAMPLE_TIME

        @field_validator("ws_num", "ws_den", mode="before")
        @classmethod
        def _poly(cls, v, info):
            return check_polynomial(v, info.field_name)

        _method = field_validator("discretization")(_check_method)

    def design(self, ctx):
        from ..design.hinf import design_mixsyn

        if ctx.plant_block is None:
            raise ValueError("hinf_mixsyn needs the case's plant")
        num, den = ctx.plant_block.coefficients(ctx)
        p = self.params
        return design_mixsyn(num, den, p.ws_num, p.ws_den, wt_gain=p.wt_gain, wt_pole=p.wt_pole,
                             eps_u=p.eps_u, shift=p.shift, backoff=p.backoff, timeout=p.timeout,
                             cache_dir=ctx.cache_dir)

    def system(self, ctx):
        design = self.design(ctx)
        controller = design.controller
        if self.params.reduce_above is not None:
            from ..design.reduction import compare_margins, residualize_fast_poles

            red = residualize_fast_poles(controller, self.params.reduce_above)
            # never reduce silently: say what went and how the loop's margins moved
            cmp = compare_margins(ctx.plant, controller, red.reduced)
            ctx.warn(f"controller reduced from order {controller.nstates} to "
                     f"{red.reduced.nstates} by residualising {len(red.removed)} poles faster "
                     f"than {self.params.reduce_above:g} rad/s (matchdc); GM "
                     f"{cmp.full.gm_db:.2f} → {cmp.reduced.gm_db:.2f} dB, PM "
                     f"{cmp.full.pm_deg:.2f} → {cmp.reduced.pm_deg:.2f} deg, reduced loop "
                     f"{'stable' if cmp.reduced.stable else 'UNSTABLE'}")
            controller = red.reduced
        return controller
