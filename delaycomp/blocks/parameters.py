"""Parameter types several blocks share, one annotated pydantic type per concept: a nested lti
``model``, a model delay, polynomial coefficients, an MP approximation of the RHP-zero factor."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, ValidationError

from ..registry import names
from ..scenario import build_block, describe_value, pydantic_error_to_scenario_error
from ..scenario.ranges import MAX_SEED, Finite, Fraction01, NonNegative, Polynomial, Positive
from ..scenario.sections import TypeName
from .base import Params
from .lti import check_polynomial

__all__ = [
    "MP_OPTION_NAMES",
    "THESIS_EQUATIONS",
    "Approximation",
    "ApproximationOrOptimise",
    "Coefficients",
    "LTIModel",
    "MPOptionValues",
    "MPOptions",
    "ModelDelay",
    "TimeConstantOrAuto",
    "approximation_of",
    "mp_design",
]

#: The thesis's MP approximations a block may name (eq. 5-9, 5-13, 5-14).
THESIS_EQUATIONS = ("5-9", "5-13", "5-14")


class Coefficients(Params):
    """An MP approximation given as coefficients: ``{num, den}``."""

    num: Annotated[Polynomial, BeforeValidator(lambda v: check_polynomial(v, "num"))] = \
        Field(..., description="N_approx, descending powers of s")
    den: Annotated[Polynomial, BeforeValidator(lambda v: check_polynomial(v, "den"))] = \
        Field(..., description="D_approx, descending powers of s")


def _lti_model(v: Any) -> Any:
    # a nested block spec is validated through the registry like a top-level one
    return None if v is None else build_block("lti", v)


def _model_delay(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, bool):
        raise ValueError(f"expected a delay in s or a delay block, found {v!r}")
    if isinstance(v, int | float):
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"the model delay must be finite and >= 0 s, found {v!r}")
        return float(v)
    if not isinstance(v, dict | str) or (isinstance(v, str) and v not in names("delay")):
        # a quoted number is not the shorthand for a delay block's name
        raise ValueError("expected a delay in s (a number) or a delay block mapping such as "
                         f"{{type: constant, tau: 0.1}}, found {describe_value(v)}")
    return build_block("delay", v)


def _time_constant_or_auto(v: Any) -> Any:
    if v == "auto" and isinstance(v, str):
        return v
    if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0:
        return float(v)
    raise ValueError(f"expected a number > 0 (s) or 'auto', found {v!r}")


def _approximation(allow_optimise: bool):
    def check(v: Any) -> Any:
        if isinstance(v, Coefficients):
            return v
        if isinstance(v, dict):
            return Coefficients.model_validate(v)
        if isinstance(v, str) and (v in THESIS_EQUATIONS or (allow_optimise and v == "optimise")):
            return v
        choices = ", ".join(f'"{e}"' for e in THESIS_EQUATIONS) + (
            ', "optimise"' if allow_optimise else "")
        raise ValueError(f"expected a thesis equation ({choices}) or {{num: [...], den: [...]}}, "
                         f"found {v!r}")
    return check


#: A nested lti block (a compensator's nominal model, an inverse's plant); None stays None.
LTIModel = Annotated[Any, BeforeValidator(_lti_model), TypeName("lti block")]
#: A model delay τ_m: seconds (finite, >= 0), or a delay block (a schedule: an oracle).
ModelDelay = Annotated[Any, BeforeValidator(_model_delay),
                       TypeName("number (s) or delay block")]
#: A time constant in s (finite, > 0), or ``"auto"`` (the block chooses it).
TimeConstantOrAuto = Annotated[Any, BeforeValidator(_time_constant_or_auto),
                               TypeName("number > 0 (s) or auto")]
#: An MP approximation: a thesis equation (``"5-9"``) or ``{num, den}``.
Approximation = Annotated[Any, BeforeValidator(_approximation(False)),
                          TypeName("thesis equation or {num, den}")]
#: The same, or ``"optimise"`` (our constrained optimum).
ApproximationOrOptimise = Annotated[Any, BeforeValidator(_approximation(True)),
                                    TypeName("thesis equation, {num, den} or optimise")]


def approximation_of(value: str | Coefficients):
    """What :func:`delaycomp.design.qfilter.modified_nominal_model` takes for an
    :data:`Approximation` value: the thesis's printed approximation (which carries the N_P it
    approximates, so a mismatched plant is refused), or ``(num, den)``."""
    if isinstance(value, str):
        from ..design.mp_approx import THESIS_APPROXIMATIONS

        return THESIS_APPROXIMATIONS[value]
    return value.num, value.den


#: Largest ``optimise.n_omega``: 100× the default 200. The solver's time is about linear in
#: n_omega × starts (docs/methods/mp_approximation_solver.md): measured 0.06 s at the defaults
#: (200 points, 8 starts), 1.0 s at 20 000 points, 7.7 s at 1000 starts.
MAX_MP_GRID = 20_000
#: Largest ``optimise.starts``: 25× the default 8 (1.5 s at 200 points, ≈ 40 s with n_omega at
#: its bound).
MAX_MP_STARTS = 200
#: Largest ``optimise.maxiter``: 20× the default 500 (designs converge in 20 – a few hundred).
MAX_MP_ITERATIONS = 10_000

#: Options `approximation: optimise` passes to :func:`delaycomp.design.mp_approx.mp_approximation`.
MP_OPTION_NAMES = ("num_degree", "den_degree", "cost", "x_amp", "x_phase", "omega_max",
                   "n_omega", "min_leading", "min_damping", "min_root_real", "fixed", "starts",
                   "seed", "maxiter", "max_magnitude_error_db")


def _mp_options(v: Any) -> dict[str, Any]:
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise ValueError("expected a mapping of MP-approximation options")
    unknown = sorted(set(v) - set(MP_OPTION_NAMES))
    if unknown:
        raise ValueError(f"unknown option{'s' if len(unknown) > 1 else ''} "
                         f"{', '.join(map(repr, unknown))}; expected any of "
                         f"{', '.join(MP_OPTION_NAMES)}")
    try:
        MPOptionValues.model_validate(v)
    except ValidationError as err:
        # a ScenarioError is a ValueError: pydantic keeps it, and its key (``num_degree``) is
        # appended to the field's (``compensators.0.optimise``)
        raise pydantic_error_to_scenario_error(err, key=None, model=MPOptionValues,
                                               data=v) from None
    return dict(v)


class MPOptionValues(Params):
    """The types and ranges of the ``optimise`` options, the arguments of
    :func:`delaycomp.design.mp_approx.mp_approximation` (which checks them again), checked at
    validate time: a quoted ``"2"`` is refused at ``optimise.num_degree``, ``min_damping: 10``
    at ``optimise.min_damping``."""

    num_degree: int | None = Field(None, ge=0, description="degree of N_approx")
    den_degree: int | None = Field(None, ge=0, description="degree of D_approx (monic)")
    cost: Literal["literal", "phase_difference", "wrapped_phase_difference"] | None = Field(
        None, description="the cost (delaycomp.design.mp_approx.COSTS)")
    x_amp: NonNegative | str | None = Field(None, description="amplitude weight: a number "
                                            ">= 0 or a named weight such as 'exp(-0.1*w)'")
    x_phase: NonNegative | str | None = Field(None, description="phase weight, as x_amp")
    omega_max: Positive | None = Field(None, description="end of the frequency grid, rad/s")
    n_omega: int | None = Field(None, ge=2, le=MAX_MP_GRID,
                                description="grid points (cost ∝ n_omega × starts)")
    min_leading: NonNegative | None = Field(None, description="least non-causal leading "
                                                              "coefficient")
    min_damping: Fraction01 | None = Field(None, description="least damping ratio of the "
                                                             "roots, in [0, 1]")
    min_root_real: NonNegative | None = Field(None, description="least |Re| of the roots")
    fixed: dict[str, Finite] | None = Field(None, description="coefficient name → value")
    starts: int | None = Field(None, ge=1, le=MAX_MP_STARTS,
                               description="starting points of the solve")
    seed: int | None = Field(None, ge=0, le=MAX_SEED, description="seed of the starting points")
    maxiter: int | None = Field(None, ge=1, le=MAX_MP_ITERATIONS,
                                description="iterations per start")
    max_magnitude_error_db: Positive | None = Field(None, description="magnitude error bound, "
                                                                      "dB")


#: The ``optimise`` options of a block with ``approximation: optimise``, names checked at
#: validate time.
MPOptions = Annotated[dict[str, Any], BeforeValidator(_mp_options),
                      TypeName("mapping of MP-approximation options", MPOptionValues)]


def mp_design(block: str, n_p, options: dict[str, Any], cache_dir=None):
    """Our MP approximation of ``n_p`` for a block's ``approximation: optimise``; a bad option
    value is a :class:`~delaycomp.errors.DesignError` naming the block."""
    from ..design import mp_approx as mpa
    from ..errors import DesignError, DesignInputError

    try:
        return mpa.mp_approximation(n_p, cache_dir=cache_dir, **options)
    except DesignInputError as err:
        # at the option's key (optimise.min_damping) when it is one
        out = DesignInputError(f"{block}: optimise: {err}", argument=err.argument)
        out.param = ("optimise" if err.argument not in MP_OPTION_NAMES
                     else f"optimise.{err.argument}")
        raise out from None
    except (TypeError, ValueError) as err:
        raise DesignError(f"{block}: optimise: {err}") from None
