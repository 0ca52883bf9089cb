"""The scenario's sections other than blocks: pydantic models with units, ranges and docs."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    SerializeAsAny,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ..registry import suggest
from ..traces.layout import MAX_FIGURE_ITEMS, MAX_LABEL_CHARS
from .ranges import MAX_INT64, MAX_SEED

__all__ = [
    "AXIS_KEYS",
    "DIST_KEYS",
    "FIGURE_COMMON_KEYS",
    "MAX_STEPS",
    "STANDARD_SIGNALS",
    "SWEEP_FIGURE_DEFAULTS",
    "AnalysisConfig",
    "DivergenceConfig",
    "FigureConfig",
    "FigureOptions",
    "MetricsConfig",
    "RecordConfig",
    "Section",
    "SignalName",
    "StrictSection",
    "SweepConfig",
    "SweepDistribution",
    "SweepGridAxis",
    "SweepRecordConfig",
    "TimeConfig",
    "TypeName",
    "UncertaintyConfig",
    "flatten_paths",
    "grid_axis",
]

#: Longest run, in steps (t_end / dt), a scenario may ask for.
MAX_STEPS = 100_000_000

#: Signals every case can record (``t`` is the time grid); block signals are named ``block/sig``.
STANDARD_SIGNALS = ("t", "r", "u", "d", "y", "y_meas", "noise", "tau")

_BLOCK_SIGNAL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)+$")


# ---------------------------------------------------------------------------------------------
# Schema of the non-block sections
# ---------------------------------------------------------------------------------------------

def _signal_name(v: str) -> str:
    if v in STANDARD_SIGNALS or _BLOCK_SIGNAL.fullmatch(v):
        return v
    raise ValueError(f"unknown signal: expected one of {', '.join(STANDARD_SIGNALS)} or a block "
                     f"signal such as 'dob/d_hat', found {v!r}{suggest(v, STANDARD_SIGNALS)}")


SignalName = Annotated[str, Field(strict=True), AfterValidator(_signal_name)]


#: A number in a list (a quoted "0.1" refused; an int is a valid float).
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]


def _no_duplicates(v: tuple[str, ...]) -> tuple[str, ...]:
    seen = [s for i, s in enumerate(v) if s in v[:i]]
    if seen:
        raise ValueError(f"signal {seen[0]!r} is listed twice, found {list(v)!r}")
    return v


@dataclass(frozen=True)
class TypeName:
    """``Annotated`` metadata naming a parameter type for the docs (``"lti block or null"``)
    where the annotation itself is ``Any`` (a validator builds the value); ``options``: the
    model a mapping's keys are validated with, tabled in the docs beside the block."""

    name: str
    options: Any = None


class Section(BaseModel):
    """Base of the section models: frozen, unknown keys refused, defaults validated."""

    # every number finite (.inf, .nan refused); each field's range comes on top
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True,
                              allow_inf_nan=False)


class TimeConfig(Section):
    """``time``: the loop's fixed step and the run length.

    The time grid is ``t_k = k·dt`` for ``k = 0 … n_steps − 1``, covering ``[0, t_end]``.
    """

    dt: float = Field(..., gt=0, strict=True, allow_inf_nan=False,
                      description="loop sample time (fixed step of the simulation)",
                      json_schema_extra={"unit": "s"})
    t_end: float = Field(..., gt=0, strict=True, allow_inf_nan=False,
                         description="run length; must exceed dt, and t_end / dt must not exceed "
                         f"{MAX_STEPS:.0e} steps", json_schema_extra={"unit": "s"})

    @model_validator(mode="after")
    def _order(self):
        if not self.dt < self.t_end:
            raise PydanticCustomError(
                "order", "dt ({dt} s) must be smaller than t_end ({t_end} s)",
                {"dt": self.dt, "t_end": self.t_end, "fields": ("dt", "t_end")})
        if self.t_end / self.dt > MAX_STEPS:
            # every signal is stored per step: a typo such as dt: 1e-9 must not exhaust memory
            raise PydanticCustomError(
                "order", "t_end / dt = {steps} steps; expected at most {limit} (make dt larger "
                "or t_end smaller)",
                {"steps": f"{self.t_end / self.dt:.3g}", "limit": f"{MAX_STEPS:.0e}",
                 "fields": ("dt", "t_end")})
        return self

    @property
    def n_steps(self) -> int:
        """Number of samples of the time grid, ``floor(t_end / dt) + 1`` (1e-9 tolerance)."""
        # the tolerance keeps 30 / 0.01 = 2999.9999999999995 from losing the last sample
        return math.floor(self.t_end / self.dt + 1e-9) + 1


def _extend_signals(record: Any) -> Any:
    """``add: [...]`` appends to ``signals`` (its default when not given), so a block's signal
    is recorded without relisting the others; ``signals`` ends up as the whole list.

    Merged after both lists are validated, so a bad name is reported where it was written
    (``record.add.1``, not at its place in the merged list)."""
    extra = tuple(a for a in record.add if a not in record.signals)
    if extra:
        object.__setattr__(record, "signals", (*record.signals, *extra))  # frozen model
    return record


class RecordConfig(Section):
    """``record``: which block signals the trace file stores besides the standard ones, and
    how often.

    The standard loop signals (``t``, ``r``, ``d``, ``y``, ``y_meas``, ``u``, ``noise``,
    ``tau``) are always stored, whatever ``signals`` lists (the trace layout is pinned); listing
    them is allowed. A block signal ``block/signal`` is stored only when ``signals`` or ``add``
    names it.
    """

    signals: Annotated[tuple[SignalName, ...], AfterValidator(_no_duplicates)] = Field(
        STANDARD_SIGNALS, min_length=1,
        description="signals to store: block signals `block/signal` (checked when the loop is "
                    "built) are stored only when listed; the standard "
        + ", ".join(STANDARD_SIGNALS) + " are always stored, listed or not")
    add: tuple[SignalName, ...] = Field(
        (), description="signals stored besides `signals` (its default when not given): "
                        "`record: {add: [dob/d_hat]}` keeps every standard signal too")
    every: int = Field(1, ge=1, le=MAX_INT64, strict=True, description="store every n-th sample")

    @model_validator(mode="after")
    def _add(self):
        return _extend_signals(self)


class DivergenceConfig(Section):
    """``divergence``: when a run counts as diverged (it stops, status ``diverged``)."""

    bound: float = Field(1e6, gt=0, strict=True, allow_inf_nan=False,
                         description="a run diverges once any loop signal exceeds this magnitude",
                         json_schema_extra={"unit": "signal units"})


class AnalysisConfig(Section):
    """``analysis``: loop margins and the frequency grid of the loop's frequency response."""

    margins: bool = Field(True, strict=True,
                          description="compute gain/phase/delay margins of L = P·K·e^(−sτ)")
    omega_min: float = Field(1e-4, gt=0, strict=True, allow_inf_nan=False,
                             description="lowest frequency of the log-spaced grid",
                             json_schema_extra={"unit": "rad/s"})
    omega_max: float = Field(1e4, gt=0, strict=True, allow_inf_nan=False,
                             description="highest frequency; must exceed omega_min",
                             json_schema_extra={"unit": "rad/s"})
    n_omega: int = Field(2000, ge=2, strict=True, description="number of grid frequencies")
    loop: str = Field("main", strict=True, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
                      description="which analysed loop the case's `margins`/`frequency` hold: "
                                  "`main` (the loop the controller closes) or one a compensator "
                                  "adds (e.g. `dob_inner`); every loop is stored under `loops/`")

    @model_validator(mode="after")
    def _order(self):
        if not self.omega_min < self.omega_max:
            raise PydanticCustomError(
                "order", "omega_min ({omega_min} rad/s) must be smaller than omega_max "
                "({omega_max} rad/s)",
                {"omega_min": self.omega_min, "omega_max": self.omega_max,
                 "fields": ("omega_min", "omega_max")})
        return self


class MetricsConfig(Section):
    """``metrics``: step-response metrics, and the case the others are compared with."""

    reference_case: str | None = Field(
        None, strict=True,
        description="case the others are compared with (RMS of y against it); must name a case")
    band: float = Field(0.02, gt=0, lt=1, strict=True, allow_inf_nan=False,
                        description="settling band as a fraction of the final value (0.02 = ±2 %)",
                        json_schema_extra={"unit": "1"})


#: Colours matplotlib accepts, recognised without importing it (`validate` stays fast): hex,
#: the cycle "C0".."C9", a grey level "0".."1", and common names; anything else asks matplotlib.
_PLAIN_COLOR = re.compile(r"^(#[0-9a-fA-F]{6}([0-9a-fA-F]{2})?|#[0-9a-fA-F]{3,4}|C[0-9]|"
                          r"(0(\.[0-9]*)?|1(\.0*)?|\.[0-9]+)|[bgrcmykw]|"
                          r"tab:(blue|orange|green|red|purple|brown|pink|gray|grey|olive|cyan)|"
                          r"red|blue|green|black|white|gray|grey|orange|purple|brown|pink|olive|"
                          r"cyan|magenta|yellow|navy|teal|gold)$")


def _color(v: str) -> str:
    if _PLAIN_COLOR.fullmatch(v):
        return v
    import matplotlib.colors  # lazily: only unusual colour names pay for matplotlib

    if not matplotlib.colors.is_color_like(v):
        raise ValueError(f"not a matplotlib colour: expected a name such as 'red', 'tab:blue' or "
                         f"'#1f77b4', found {v!r}")
    return v


Color = Annotated[str, Field(strict=True), AfterValidator(_color)]


class StrictSection(Section):
    """A section whose types are strict, as a block's parameters are: a quoted ``"5"`` is
    refused where a number is expected (an int is still a valid float); a YAML list is read as
    the tuple a field declares."""

    model_config = ConfigDict(strict=True)

    @model_validator(mode="before")
    @classmethod
    def _lists_as_tuples(cls, values: Any) -> Any:
        # strict mode takes a tuple field from a tuple only; YAML gives lists
        if isinstance(values, dict):
            return {k: _as_tuples(v) for k, v in values.items()}
        return values


def _as_tuples(v: Any) -> Any:
    # into mappings too: an option may be a mapping of lists (`panels: {a: [main]}`)
    if isinstance(v, list):
        return tuple(_as_tuples(x) for x in v)
    if isinstance(v, dict):
        return {k: _as_tuples(x) for k, x in v.items()}
    return v


class FigureOptions(StrictSection):
    """Base of a figure kind's own options: each kind declares its model with its builder
    (:func:`delaycomp.registry.register_figure_kind`); the keys common to every kind are
    :class:`FigureConfig`'s. Strictly typed (:class:`StrictSection`)."""


#: The figure kind a sweep draws when ``sweep.figure`` does not choose one, by ``sweep.kind``.
SWEEP_FIGURE_DEFAULTS = {"frequency": "nyquist_overlay", "time": "sweep_time"}

#: matplotlib's legend locations (``Axes.legend(loc=...)``), listed so that ``validate`` does
#: not import matplotlib.
LEGEND_LOCATIONS = ("best", "upper right", "upper left", "lower left", "lower right", "right",
                    "center left", "center right", "lower center", "upper center", "center")


def figure_text_problem(v: Any, path: tuple[str, ...] = ()) -> tuple[tuple[str, ...], str] | None:
    """The key path and the problem of the first text in a figure section the trace reader
    would refuse (``delaycomp.traces.layout.small_texts``): a string (a key too) longer than
    :data:`~delaycomp.traces.layout.MAX_LABEL_CHARS` or not valid UTF-8 (a lone surrogate), a
    list or mapping of more than :data:`~delaycomp.traces.layout.MAX_FIGURE_ITEMS` items; None
    when there is none."""
    if isinstance(v, str):
        if len(v) > MAX_LABEL_CHARS:
            return path, (f"expected a text of at most {MAX_LABEL_CHARS} characters "
                          f"(MAX_LABEL_CHARS), found {len(v)} characters")
        try:
            v.encode("utf-8")
        except UnicodeEncodeError:
            return path, ("expected text (valid UTF-8), found a lone surrogate escape "
                          f"{v!r:.60}")
        return None
    if isinstance(v, (list, tuple, dict)):
        if len(v) > MAX_FIGURE_ITEMS:
            return path, (f"expected at most {MAX_FIGURE_ITEMS} items (MAX_FIGURE_ITEMS), "
                          f"found {len(v)}")
        items = v.items() if isinstance(v, dict) else enumerate(v)
        for k, x in items:
            at = (*path, str(k))
            problem = (figure_text_problem(k, at) if isinstance(k, str) else None) \
                or figure_text_problem(x, at)
            if problem:
                return problem
    return None


def _legend_loc(v: str | None) -> str | None:
    if v is not None and v not in LEGEND_LOCATIONS:
        raise ValueError(f"expected a matplotlib legend location ({', '.join(LEGEND_LOCATIONS)})"
                         f", found {v!r:.80}{suggest(v, LEGEND_LOCATIONS)}")
    return v


#: The keys every figure kind takes (:class:`FigureConfig`'s fields but the options).
FIGURE_COMMON_KEYS = ("kind", "title", "colors", "labels", "legend_loc", "palette")


class FigureConfig(Section):
    """``figure``: what ``delaycomp run``/``plot`` draws from the trace file.

    The section is written flat (``figure: {kind: time, signals: [y], title: ...}``): the keys
    of :data:`FIGURE_COMMON_KEYS` here, the others are the kind's :attr:`options`.
    """

    kind: str = Field("time", strict=True, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
                      description="figure kind, with its own options (see the figure kinds "
                                  "below)")
    title: str | None = Field(None, strict=True, max_length=MAX_LABEL_CHARS,
                              description="figure title (every text of the figure section at "
                                          f"most {MAX_LABEL_CHARS} characters, every list at "
                                          f"most {MAX_FIGURE_ITEMS} items)")
    colors: dict[str, Color] = Field(
        default_factory=dict,
        description="case → matplotlib colour, as the thesis captions say "
                    "(e.g. {no_delay: green, tau10: red}); must name cases")
    labels: dict[str, str] = Field(default_factory=dict,
                                   description="case → legend label (default: the case name)")
    legend_loc: Annotated[str | None, AfterValidator(_legend_loc)] = Field(
        None, strict=True, description="matplotlib legend location: "
                                       + ", ".join(LEGEND_LOCATIONS))
    palette: Literal["okabe_ito", "thesis"] = Field(
        "okabe_ito", description="`okabe_ito`: colour-blind-safe colours (a thesis colour word "
                                 "such as red is drawn as its Okabe–Ito counterpart) with line "
                                 "styles cycling; `thesis`: the colours as written, solid lines")
    options: SerializeAsAny[FigureOptions] = Field(default_factory=FigureOptions,
                                   description="the kind's own options (written beside the "
                                               "common keys)")
    sweep_options: SerializeAsAny[FigureOptions] | None = Field(
        None, description="with a sweep section: the options of the sweep's figure kind "
                          "(written beside the others)")

    def to_json(self) -> dict[str, Any]:
        """The flat section as written (common keys, then the kinds' options): what the trace
        file's ``figure_json`` and the resolved scenario hold."""
        out = self.model_dump(mode="json", exclude={"options", "sweep_options"})
        if self.sweep_options is not None:
            out.update(self.sweep_options.model_dump(mode="json"))
        out.update(self.options.model_dump(mode="json"))
        return out


# ---------------------------------------------------------------------------------------------
# `sweep`: Monte Carlo and grid studies (read by delaycomp.sweeps, not by the loop builder)
# ---------------------------------------------------------------------------------------------

#: Keys that make a mapping under ``sweep.parameters`` one distribution (else it nests a path).
DIST_KEYS = frozenset({"dist", "low", "high", "relative", "mean", "std", "values", "value"})
#: Keys that make a mapping under ``sweep.grid`` one axis.
AXIS_KEYS = frozenset({"values", "start", "stop", "num", "log"})


def flatten_paths(value: Any, leaf_keys: frozenset) -> Any:
    """``{delay: {tau: {...}}}`` and ``{delay.tau: {...}}`` → ``{"delay.tau": {...}}``.

    Both spellings are accepted so that ``--set sweep.parameters.delay.tau.high=12`` (which
    nests) reaches an entry the file wrote as ``delay.tau:``; for the same path, later entries
    merge over earlier ones.
    """
    if value is None:
        return {}
    if not isinstance(value, dict):
        return value  # pydantic reports "expected a mapping"
    out: dict[str, Any] = {}

    def walk(node: dict, prefix: str) -> None:
        for k, v in node.items():
            path = f"{prefix}.{k}" if prefix else str(k)
            # a leaf names its distribution (axis), or holds only their keys with plain values:
            # `reference: {value: {...}}` (a constant's `value`) is a path, not a leaf
            is_leaf = (not isinstance(v, dict) or not v or "dist" in v
                       or (set(v) <= leaf_keys and not any(isinstance(x, dict)
                                                           for x in v.values())))
            if is_leaf:
                if isinstance(out.get(path), dict) and isinstance(v, dict):
                    out[path] = {**out[path], **v}
                else:
                    out[path] = v
            else:
                walk(v, path)

    walk(value, "")
    return out


class SweepDistribution(Section):
    """One swept scalar: how its value is drawn per Monte Carlo sample.

    ``uniform`` between ``low`` and ``high``, or ``relative`` (± fraction) around the nominal
    value; ``normal`` with ``mean`` (default: the nominal value) and ``std``, or ``relative``
    (standard deviation as a fraction of the nominal value); ``loguniform`` between ``low`` and
    ``high`` (> 0); ``choice`` among ``values``; ``constant`` ``value``; ``seed``: a fresh integer
    seed per sample from the sample's own random stream.
    """

    dist: Literal["uniform", "normal", "loguniform", "choice", "constant", "seed"] = Field(
        "uniform", description="distribution of the value")
    low: float | None = Field(None, strict=True, allow_inf_nan=False,
                              description="uniform/loguniform: lower bound (absolute)")
    high: float | None = Field(None, strict=True, allow_inf_nan=False,
                               description="uniform/loguniform: upper bound (absolute)")
    relative: float | None = Field(None, ge=0, strict=True, allow_inf_nan=False,
                                   description="uniform: ± this fraction of the nominal value; "
                                               "normal: standard deviation as a fraction of it",
                                   json_schema_extra={"unit": "1"})
    mean: float | None = Field(None, strict=True, allow_inf_nan=False,
                               description="normal: mean (default: the nominal value)")
    std: float | None = Field(None, ge=0, strict=True, allow_inf_nan=False,
                              description="normal: standard deviation (absolute)")
    values: tuple[Number, ...] | None = Field(None, min_length=1,
                                              description="choice: the values, equally likely")
    value: float | None = Field(None, strict=True, allow_inf_nan=False,
                                description="constant: the value")

    @model_validator(mode="after")
    def _complete(self):
        d = self.dist
        given = {k for k in ("low", "high", "relative", "mean", "std", "values", "value")
                 if getattr(self, k) is not None}
        allowed = {"uniform": ({"low", "high"}, {"relative"}),
                   "normal": ({"std"}, {"mean", "std"}, {"relative"}),
                   "loguniform": ({"low", "high"},),
                   "choice": ({"values"},), "constant": ({"value"},), "seed": (set(),)}[d]
        if given not in allowed:
            spell = " or ".join("{" + ", ".join(["dist: " + d, *sorted(a)]) + "}"
                                for a in allowed)
            raise PydanticCustomError(
                "order", "a {dist} distribution takes {spell}; found keys {found}",
                {"dist": d, "spell": spell, "found": ", ".join(sorted(given)) or "none",
                 "fields": tuple(sorted(given)) or ("dist",)})
        if d in ("uniform", "loguniform") and self.low is not None and not self.low < self.high:
            raise PydanticCustomError(
                "order", "low ({low}) must be smaller than high ({high})",
                {"low": self.low, "high": self.high, "fields": ("low", "high")})
        if d == "loguniform" and self.low <= 0:
            raise PydanticCustomError(
                "order", "a loguniform distribution needs low > 0, found {low}",
                {"low": self.low, "fields": ("low",)})
        return self

    @property
    def is_relative(self) -> bool:
        """The value is drawn as a relative deviation δ (value = nominal·(1 + δ))."""
        return self.relative is not None


class SweepGridAxis(Section):
    """One axis of a grid study: explicit ``values``, or ``num`` points from ``start`` to
    ``stop`` (``log: true`` for log spacing)."""

    values: tuple[Number, ...] | None = Field(None, min_length=1, description="the grid values")
    start: float | None = Field(None, strict=True, allow_inf_nan=False,
                                description="first value")
    stop: float | None = Field(None, strict=True, allow_inf_nan=False, description="last value")
    num: int | None = Field(None, ge=1, strict=True, description="number of values")
    log: bool = Field(False, strict=True, description="log-spaced between start and stop (> 0)")

    @model_validator(mode="after")
    def _complete(self):
        ranged = (self.start, self.stop, self.num)
        if self.values is None and None in ranged:
            raise PydanticCustomError(
                "order", "a grid axis is a list of values, a mapping with values, or one "
                "with start, stop and num", {"fields": ("values",)})
        if self.values is not None and any(v is not None for v in ranged):
            raise PydanticCustomError(
                "order", "give either values or start/stop/num, not both",
                {"fields": ("values",)})
        if self.log and self.values is None and not (self.start > 0 and self.stop > 0):
            raise PydanticCustomError(
                "order", "log spacing needs start > 0 and stop > 0", {"fields": ("start",)})
        return self

    def points(self) -> tuple[float, ...]:
        """The axis's values, in order."""
        if self.values is not None:
            return tuple(float(v) for v in self.values)
        if self.log:
            return tuple(np.geomspace(self.start, self.stop, self.num).tolist())
        return tuple(np.linspace(self.start, self.stop, self.num).tolist())


def grid_axis(v: Any) -> Any:
    return {"values": v} if isinstance(v, list | tuple) else v


class UncertaintyConfig(Section):
    """``sweep.uncertainty``: relative perturbation of the plant's coefficients (figs 5.4, 5.8).

    Every selected coefficient c of the plant's numerator and denominator (descending powers of
    s, as the plant block gives them) becomes c·(1 + δ), δ ~ U(−relative, relative) (uniform) or
    N(0, relative²) (normal), drawn independently per coefficient and sample. Zero coefficients
    (the plant's integrator) stay zero, so the perturbed plant keeps its structure.
    """

    relative: float = Field(0.1, ge=0, strict=True, allow_inf_nan=False,
                            description="size of the perturbation: ± fraction (uniform) or "
                                        "standard deviation as a fraction (normal)",
                            json_schema_extra={"unit": "1"})
    distribution: Literal["uniform", "normal"] = Field(
        "uniform", description="distribution of δ in c·(1 + δ)")
    coefficients: Literal["nonzero"] | tuple[str, ...] = Field(
        "nonzero", description="which coefficients: `nonzero` (every nonzero one of num and "
                               "den, the monic leading 1 included) or a list such as "
                               "[num.0, den.2] (index 0: highest power)")
    exclude: tuple[str, ...] = Field((), description="coefficients left out, e.g. [den.0]")


class SweepRecordConfig(Section):
    """``sweep.record``: the signals a time-domain sweep stores per sample, decimated."""

    signals: Annotated[tuple[SignalName, ...], AfterValidator(_no_duplicates)] = Field(
        ("y",), description="signals stored per sample (`[]`: metrics only)")
    add: tuple[SignalName, ...] = Field(
        (), description="signals stored besides `signals` (its default `[y]` when not given)")
    every: int = Field(10, ge=1, le=MAX_INT64, strict=True,
                       description="store every n-th sample of them")

    @model_validator(mode="after")
    def _add(self):
        return _extend_signals(self)


class SweepConfig(Section):
    """``sweep``: a Monte Carlo or grid study of the scenario's cases (`delaycomp sweep`)."""

    kind: Literal["time", "frequency"] = Field(
        "time", description="`time`: simulate every sample; `frequency`: Nyquist curves and "
                            "margins of the analysed loop, all samples at once")
    figure: str | None = Field(
        None, strict=True, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
        description="figure kind of the sweep file (default: nyquist_overlay for frequency, "
                    "sweep_time for time sweeps; delay_map: the delay × uncertainty map)")
    n: int | None = Field(None, ge=1, le=MAX_INT64, strict=True,
                          description="Monte Carlo samples (per grid point with `grid`); "
                                      "default 100, or 1 with `grid`")
    seed: int = Field(0, ge=0, le=MAX_SEED, strict=True,
                      description="root seed: sample i draws from SeedSequence(seed).spawn(n)[i]")
    cases: tuple[str, ...] | None = Field(None, min_length=1,
                                          description="cases to sweep (default: all)")
    uncertainty: UncertaintyConfig | None = Field(
        default_factory=UncertaintyConfig,
        description="plant coefficient uncertainty (default ±10 % uniform on every nonzero "
                    "coefficient); null for none")
    parameters: dict[str, SweepDistribution] = Field(
        default_factory=dict,
        description="key path → distribution, for any scalar of the case: `delay.tau`, "
                    "`disturbance.amplitude`, `noise.seed`, `plant.den.2`, "
                    "`cases.<case>.<path>`; see docs/sweeps.md")
    grid: dict[str, SweepGridAxis] = Field(
        default_factory=dict,
        description="key path → values (a list or {start, stop, num, log}); the sweep runs the "
                    "full grid, `n` samples per point; `uncertainty` sets uncertainty.relative")
    record: SweepRecordConfig = Field(default_factory=SweepRecordConfig,
                                      description="signals stored per sample (time sweeps)")
    loop: str | None = Field(None, strict=True, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
                             description="frequency sweeps: the analysed loop (default: each "
                                         "case's analysis.loop), e.g. `main`, `dob_inner`")
    margins: bool = Field(False, strict=True,
                          description="time sweeps: also the loop margins of every sample "
                                      "(per sample, slow with a delay)")
    store_responses: int = Field(1000, ge=0, strict=True,
                                 description="frequency sweeps: store L(jω) of at most this "
                                             "many samples (margins are kept for all)")
    chunk: int | None = Field(None, ge=1, strict=True,
                              description="samples per worker task (default: chosen from n "
                                          "and the number of workers)")

    @field_validator("parameters", mode="before")
    @classmethod
    def _flat_parameters(cls, v):
        return flatten_paths(v, DIST_KEYS)

    @field_validator("grid", mode="before")
    @classmethod
    def _flat_grid(cls, v):
        flat = flatten_paths(v, AXIS_KEYS)
        return {k: grid_axis(x) for k, x in flat.items()} if isinstance(flat, dict) else flat

    @property
    def n_per_point(self) -> int:
        """Samples per grid point (the whole sweep without a grid)."""
        return self.n if self.n is not None else (1 if self.grid else 100)

