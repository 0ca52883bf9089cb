"""Scenario files: YAML in, one validated :class:`Scenario` (a set of loop *cases*) out.

A scenario describes one closed loop and the variants of it (*cases*) that are compared on the
same inputs. Every key is validated; a mistake gives exactly one
:class:`~delaycomp.errors.ScenarioError` naming the file, the key path (``cases.tau10.delay.tau``),
the line, what was found and what was expected — with "did you mean …" for misspelt keys and
block types.

Format
------
Top-level keys (times in seconds, frequencies in rad/s, signals in the plant's own units)::

    name: fig6_8                 # default: the file's stem
    description: ...
    time: {dt: 0.01, t_end: 200}                       # required; dt < t_end
    seed: 0                                            # noise (and, later, Monte Carlo)
    plant: {type: tower_trainer_60}                    # lti block, required
    controller: {type: hinf_mixsyn}                    # lti block, required
    reference: {type: step}                            # signal block (default: step)
    delay: {type: constant, tau: 0}                    # input delay τ_i (default: 0)
    output_delay: {type: constant, tau: 0}             # output delay τ_o (default: 0)
    disturbance: null                                  # input disturbance d (signal) or null
    output_disturbance: null                           # signal or null
    noise: null                                        # measurement noise σ (noise) or null
    saturation: null                                   # nonlinearity on u, or null
    compensators: []                                   # compensator blocks
    record: {signals: [t, r, u, d, y, y_meas, noise, tau], every: 1}
    divergence: {bound: 1.0e6}
    analysis: {margins: true, omega_min: 1.0e-4, omega_max: 1.0e4, n_omega: 2000}
    metrics: {reference_case: null, band: 0.02}
    figure: {kind: time, signals: [y], title: ..., colors: {no_delay: green, tau10: red}}
    fast: {time: {t_end: 150}}                         # applied only with fast=True (CI)
    cases:                                             # default: one case named `main`
      no_delay: {}
      tau10: {delay: {tau: 10}}

A block spec is ``{type: <registry name>, **params}``; a bare string ``step`` means
``{type: step}`` (see :func:`~delaycomp.blocks.spec.build_block`).

Merge rules (cases, ``fast`` and ``--set``)
-------------------------------------------
* A case is a partial mapping merged over the top-level keys; it may set any per-case key (not
  ``name``, ``description``, ``cases``, ``fast``, ``metrics``, ``figure``, which belong to the whole
  scenario).
* Mappings merge deeply. A block spec whose ``type`` changes is **replaced whole**; with the same
  (or no) ``type`` its parameters merge, so ``cases: {tau10: {delay: {tau: 10}}}`` works over a
  top-level ``delay: {type: constant, tau: 0}``. Lists and scalars are replaced. ``null`` sets an
  optional key (``disturbance``, ``noise``, ...) to none.
* ``fast`` (only with ``fast=True``) is merged over the top level first, by the same rules; it may
  also override ``cases.<name>...`` of existing cases.
* ``--set key.path=value`` overrides (``value`` read as a YAML scalar or flow collection) apply
  last, in order, and win over both; ``cases.tau10.delay.tau=5`` reaches one case.

YAML dialect
------------
Plain data only: strings, numbers, booleans, null, lists and mappings, with YAML 1.2 core scalars
(``true``/``false`` only — ``yes``/``no``/``on`` are strings; ``1e6`` is a number; dates are
strings). Tags (``!!python/...``, ``!foo``, ``!!binary``, ``!!set``, ...), aliases, merge keys
(``<<``) and duplicate keys are refused. The file is composed into nodes and never passed to a YAML
constructor, so no tag can ever construct an object.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from .blocks.base import Block, Compensator, DelayBlock, LTIBlock, Nonlinearity, Source
from .blocks.spec import build_block, describe_value, pydantic_error_to_scenario_error
from .errors import ScenarioError
from .registry import suggest

__all__ = [
    "KEYS",
    "MAX_STEPS",
    "STANDARD_SIGNALS",
    "AnalysisConfig",
    "CaseConfig",
    "DivergenceConfig",
    "FigureConfig",
    "KeySpec",
    "MetricsConfig",
    "RecordConfig",
    "Scenario",
    "SweepConfig",
    "SweepDistribution",
    "SweepGridAxis",
    "SweepRecordConfig",
    "TimeConfig",
    "UncertaintyConfig",
    "apply_override",
    "load_scenario",
    "parse_scenario",
]

#: Longest run, in steps (t_end / dt), a scenario may ask for.
MAX_STEPS = 100_000_000

#: Signals every case can record (``t`` is the time grid); block signals are named ``block/sig``.
STANDARD_SIGNALS = ("t", "r", "u", "d", "y", "y_meas", "noise", "tau")

_BLOCK_SIGNAL = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)+$")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}$")
_MISSING: Any = type("_Missing", (), {"__repr__": lambda self: "<missing>"})()


# ---------------------------------------------------------------------------------------------
# Schema of the non-block sections
# ---------------------------------------------------------------------------------------------

def _signal_name(v: str) -> str:
    if v in STANDARD_SIGNALS or _BLOCK_SIGNAL.match(v):
        return v
    raise ValueError(f"unknown signal: expected one of {', '.join(STANDARD_SIGNALS)} or a block "
                     f"signal such as 'dob/d_hat', found {v!r}{suggest(v, STANDARD_SIGNALS)}")


SignalName = Annotated[str, Field(strict=True), AfterValidator(_signal_name)]


def _no_duplicates(v: tuple[str, ...]) -> tuple[str, ...]:
    seen = [s for i, s in enumerate(v) if s in v[:i]]
    if seen:
        raise ValueError(f"signal {seen[0]!r} is listed twice, found {list(v)!r}")
    return v


class _Section(BaseModel):
    """Base of the section models: frozen, unknown keys refused, defaults validated."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class TimeConfig(_Section):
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


class RecordConfig(_Section):
    """``record``: which signals the trace file stores, and how often."""

    signals: Annotated[tuple[SignalName, ...], AfterValidator(_no_duplicates)] = Field(
        STANDARD_SIGNALS, min_length=1,
        description="signals to store: " + ", ".join(STANDARD_SIGNALS)
        + ", or block signals `block/signal` (checked when the loop is built)")
    every: int = Field(1, ge=1, strict=True, description="store every n-th sample")


class DivergenceConfig(_Section):
    """``divergence``: when a run counts as diverged (it stops, status ``diverged``)."""

    bound: float = Field(1e6, gt=0, strict=True, allow_inf_nan=False,
                         description="a run diverges once any loop signal exceeds this magnitude",
                         json_schema_extra={"unit": "signal units"})


class AnalysisConfig(_Section):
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


class MetricsConfig(_Section):
    """``metrics``: step-response metrics, and the case the others are compared with."""

    reference_case: str | None = Field(
        None, strict=True,
        description="case the others are compared with (RMS of y against it); must name a case")
    band: float = Field(0.02, gt=0, lt=1, strict=True, allow_inf_nan=False,
                        description="settling band as a fraction of the final value (0.02 = ±2 %)",
                        json_schema_extra={"unit": "1"})


def _color(v: str) -> str:
    import matplotlib.colors  # lazily: only scenarios with colours pay for matplotlib

    if not matplotlib.colors.is_color_like(v):
        raise ValueError(f"not a matplotlib colour: expected a name such as 'red', 'tab:blue' or "
                         f"'#1f77b4', found {v!r}")
    return v


Color = Annotated[str, Field(strict=True), AfterValidator(_color)]


class FigureConfig(_Section):
    """``figure``: what ``delaycomp run``/``plot`` draws from the trace file."""

    kind: Literal["time", "nyquist", "bode"] = Field(
        "time", description="time responses, Nyquist diagram or Bode diagram of the loop")
    signals: tuple[SignalName, ...] = Field(("y",), min_length=1,
                                            description="signals drawn by a `time` figure")
    title: str | None = Field(None, strict=True, description="figure title")
    colors: dict[str, Color] = Field(
        default_factory=dict,
        description="case → matplotlib colour, as the thesis captions say "
                    "(e.g. {no_delay: green, tau10: red}); must name cases")
    labels: dict[str, str] = Field(default_factory=dict,
                                   description="case → legend label (default: the case name)")
    xlim: tuple[float, float] | None = Field(None, description="x-axis limits")
    ylim: tuple[float, float] | None = Field(None, description="y-axis limits (first axis)")
    legend_loc: str | None = Field(None, strict=True, description="matplotlib legend location")
    view_radius: float | None = Field(None, gt=0, description="Nyquist: fit the view to the "
                                                             "part of the curve with |L| ≤ this")


# ---------------------------------------------------------------------------------------------
# `sweep`: Monte Carlo and grid studies (read by delaycomp.sweep, not by the loop builder)
# ---------------------------------------------------------------------------------------------

#: Keys that make a mapping under ``sweep.parameters`` one distribution (else it nests a path).
_DIST_KEYS = frozenset({"dist", "low", "high", "relative", "mean", "std", "values", "value"})
#: Keys that make a mapping under ``sweep.grid`` one axis.
_AXIS_KEYS = frozenset({"values", "start", "stop", "num", "log"})


def _flatten_paths(value: Any, leaf_keys: frozenset) -> Any:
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


class SweepDistribution(_Section):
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
    values: tuple[float, ...] | None = Field(None, min_length=1,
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


class SweepGridAxis(_Section):
    """One axis of a grid study: explicit ``values``, or ``num`` points from ``start`` to
    ``stop`` (``log: true`` for log spacing)."""

    values: tuple[float, ...] | None = Field(None, min_length=1, description="the grid values")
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


def _grid_axis(v: Any) -> Any:
    return {"values": v} if isinstance(v, list | tuple) else v


class UncertaintyConfig(_Section):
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


class SweepRecordConfig(_Section):
    """``sweep.record``: the signals a time-domain sweep stores per sample, decimated."""

    signals: Annotated[tuple[SignalName, ...], AfterValidator(_no_duplicates)] = Field(
        ("y",), description="signals stored per sample (`[]`: metrics only)")
    every: int = Field(10, ge=1, strict=True, description="store every n-th sample of them")


class SweepConfig(_Section):
    """``sweep``: a Monte Carlo or grid study of the scenario's cases (`delaycomp sweep`)."""

    kind: Literal["time", "frequency"] = Field(
        "time", description="`time`: simulate every sample; `frequency`: Nyquist curves and "
                            "margins of the analysed loop, all samples at once")
    figure: str | None = Field(
        None, strict=True, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$",
        description="figure kind of the sweep file (default: nyquist_overlay for frequency, "
                    "sweep_time for time sweeps; delay_map: the delay × uncertainty map)")
    n: int | None = Field(None, ge=1, strict=True,
                          description="Monte Carlo samples (per grid point with `grid`); "
                                      "default 100, or 1 with `grid`")
    seed: int = Field(0, ge=0, strict=True,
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
        return _flatten_paths(v, _DIST_KEYS)

    @field_validator("grid", mode="before")
    @classmethod
    def _flat_grid(cls, v):
        flat = _flatten_paths(v, _AXIS_KEYS)
        return {k: _grid_axis(x) for k, x in flat.items()} if isinstance(flat, dict) else flat

    @property
    def n_per_point(self) -> int:
        """Samples per grid point (the whole sweep without a grid)."""
        return self.n if self.n is not None else (1 if self.grid else 100)


# ---------------------------------------------------------------------------------------------
# The table of top-level keys (drives validation and docs/scenarios.md)
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class KeySpec:
    """One top-level scenario key.

    Attributes
    ----------
    name : str
        The key.
    kind : {"str", "int", "section", "block", "blocks", "mapping"}
        A scalar, a section model, one block spec, a list of block specs, or a mapping of
        overrides (``fast``, ``cases``).
    scope : {"scenario", "case"}
        ``case`` keys can differ between cases (and be overridden per case).
    description : str
        One sentence for the docs.
    family : str, optional
        Registry family of a ``block``/``blocks`` key.
    model : type of pydantic.BaseModel, optional
        Model of a ``section`` key.
    required : bool
        The key must be given (at the top level or in every case).
    nullable : bool
        ``null`` is allowed and means "none".
    default : object
        YAML value used when the key is absent (``_MISSING`` for required keys).
    unit : str
        Unit of the key's values (of a block's signal, of a section's times), for the docs.
    """

    name: str
    kind: str
    scope: str
    description: str
    family: str | None = None
    model: type[BaseModel] | None = None
    required: bool = False
    nullable: bool = False
    default: Any = _MISSING
    unit: str = ""


KEYS: tuple[KeySpec, ...] = (
    KeySpec("name", "str", "scenario", "scenario name; results go to results/<name>/ "
            "(letters, digits, `_ . + -`)", default=None),
    KeySpec("description", "str", "scenario", "one line shown in the trace file and the report",
            default=""),
    KeySpec("time", "section", "case", "fixed step and run length", model=TimeConfig,
            required=True, unit="s"),
    KeySpec("seed", "int", "case", "seed of the random streams (noise; later, Monte Carlo); "
            ">= 0", default=0),
    KeySpec("plant", "block", "case", "the plant P", family="lti", required=True),
    KeySpec("controller", "block", "case", "the feedback controller K (sees e = r − y_meas)",
            family="lti", required=True),
    KeySpec("reference", "block", "case", "reference r(t)", family="signal",
            default={"type": "step"}, unit="plant output units"),
    KeySpec("delay", "block", "case", "input delay τ_i between the controller and the plant",
            family="delay", default={"type": "constant", "tau": 0.0}, unit="s"),
    KeySpec("output_delay", "block", "case", "output delay τ_o between the plant and y",
            family="delay", default={"type": "constant", "tau": 0.0}, unit="s"),
    KeySpec("disturbance", "block", "case", "input disturbance d, added to the plant input",
            family="signal", nullable=True, default=None, unit="plant input units"),
    KeySpec("output_disturbance", "block", "case", "output disturbance, added to y",
            family="signal", nullable=True, default=None, unit="plant output units"),
    KeySpec("noise", "block", "case", "measurement noise σ: y_meas = y + σ", family="noise",
            nullable=True, default=None, unit="plant output units"),
    KeySpec("saturation", "block", "case", "nonlinearity on the control signal u",
            family="nonlinearity", nullable=True, default=None, unit="plant input units"),
    KeySpec("compensators", "blocks", "case", "compensators (DOB, Smith predictors, ...), each "
            "in its slot of the loop", family="compensator", nullable=True, default=[]),
    KeySpec("record", "section", "case", "signals stored in the trace file", model=RecordConfig,
            default={}),
    KeySpec("divergence", "section", "case", "divergence detection", model=DivergenceConfig,
            default={}),
    KeySpec("analysis", "section", "case", "loop margins and frequency response",
            model=AnalysisConfig, default={}, unit="rad/s"),
    KeySpec("metrics", "section", "scenario", "step-response metrics and the reference case",
            model=MetricsConfig, default={}),
    KeySpec("figure", "section", "scenario", "the figure drawn from the trace file",
            model=FigureConfig, default={}),
    KeySpec("sweep", "section", "scenario", "Monte Carlo / grid study run by `delaycomp "
            "sweep` (see docs/sweeps.md)", model=SweepConfig, default={}),
    KeySpec("fast", "mapping", "scenario", "partial overrides applied only in fast mode "
            "(`--fast`, CI); may override `cases.<name>...`", nullable=True, default=None),
    KeySpec("cases", "mapping", "scenario", "case name → partial overrides of the per-case "
            "keys; default: one case `main` with no overrides", nullable=True, default=None),
)

_BY_NAME = {k.name: k for k in KEYS}
_CASE_KEYS = tuple(k.name for k in KEYS if k.scope == "case")
_SCENARIO_KEYS = tuple(k.name for k in KEYS if k.scope == "scenario")
_BLOCK_SLOTS = frozenset(k.name for k in KEYS if k.kind == "block")
_FAST_KEYS = tuple(k.name for k in KEYS if k.name not in ("name", "fast"))


# ---------------------------------------------------------------------------------------------
# Cases and the scenario
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CaseConfig:
    """One fully resolved, validated loop variant.

    Attributes
    ----------
    name : str
        Case name (an identifier).
    time : TimeConfig
        ``dt``, ``t_end`` (s) and ``n_steps`` (samples).
    seed : int
        Seed of the case's random streams.
    plant, controller : LTIBlock
    reference : Source
    delay, output_delay : DelayBlock
        τ_i and τ_o (s).
    disturbance, output_disturbance, noise : Source or None
    saturation : Nonlinearity or None
    compensators : tuple of Compensator
    record : RecordConfig
    divergence : DivergenceConfig
    analysis : AnalysisConfig
    """

    name: str
    time: TimeConfig
    seed: int
    plant: LTIBlock
    controller: LTIBlock
    reference: Source
    delay: DelayBlock
    output_delay: DelayBlock
    disturbance: Source | None
    output_disturbance: Source | None
    noise: Source | None
    saturation: Nonlinearity | None
    compensators: tuple[Compensator, ...]
    record: RecordConfig
    divergence: DivergenceConfig
    analysis: AnalysisConfig

    def spec(self) -> dict[str, Any]:
        """The case as a complete scenario mapping (every per-case key spelled out)."""
        out: dict[str, Any] = {}
        for name in _CASE_KEYS:
            value = getattr(self, name)
            if isinstance(value, Block):
                out[name] = value.spec()
            elif isinstance(value, BaseModel):
                out[name] = value.model_dump(mode="json")
            elif isinstance(value, tuple):
                out[name] = [b.spec() for b in value]
            else:
                out[name] = value
        return out


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: its cases in file order, and the scenario-wide settings.

    Two scenarios are equal when their name, description, seed, cases, figure and metrics are;
    ``file`` and ``raw`` (where it came from) do not take part.

    Attributes
    ----------
    name : str
        Scenario name (default: the file's stem).
    description : str
    file : str or None
        The file it was read from (``"<string>"`` for :func:`parse_scenario`).
    seed : int
        The top-level seed (each case has its own, by default this one).
    raw : dict
        The top-level mapping after ``fast`` (when applied) and ``--set`` overrides were merged
        in; treat as read-only.
    cases : dict of str to CaseConfig
        In file order.
    figure : FigureConfig
    metrics : MetricsConfig
    """

    name: str
    description: str
    file: str | None = field(compare=False)
    seed: int
    raw: dict[str, Any] = field(compare=False, repr=False)
    cases: dict[str, CaseConfig]
    figure: FigureConfig
    metrics: MetricsConfig

    def resolved_yaml(self) -> str:
        """The fully resolved scenario as YAML, every case spelled out.

        Stored as the trace file's ``resolved_yaml`` root attribute; ``parse_scenario`` of it
        gives a scenario equal to this one.
        """
        doc = {
            "name": self.name,
            "description": self.description,
            "seed": self.seed,
            "metrics": self.metrics.model_dump(mode="json"),
            "figure": self.figure.model_dump(mode="json"),
            "cases": {n: c.spec() for n, c in self.cases.items()},
        }
        return yaml.dump(doc, Dumper=_Dumper, sort_keys=False, allow_unicode=True,
                         default_flow_style=None, width=100)


# ---------------------------------------------------------------------------------------------
# YAML: compose nodes (never construct), check tags, keep lines
# ---------------------------------------------------------------------------------------------

class _Core(yaml.resolver.BaseResolver):
    """YAML 1.2 core-schema resolution of plain scalars (shared by the loader and the dumper)."""


_Core.add_implicit_resolver("tag:yaml.org,2002:bool",
                            re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
_Core.add_implicit_resolver("tag:yaml.org,2002:int",
                            re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
                            list("-+0123456789"))
_Core.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
               r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+0123456789."))
_Core.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"),
                            ["~", "n", "N", ""])

_TAG = "tag:yaml.org,2002:"
_PLAIN_TAGS = {_TAG + t for t in ("str", "int", "float", "bool", "null", "seq", "map")}


class _Refused(yaml.MarkedYAMLError):
    """Valid YAML that a scenario may not use (an alias): reported as such, not as syntax."""


def _refuse_construction(loader, node):
    raise yaml.constructor.ConstructorError(None, None, "scenario YAML is never constructed",
                                            node.start_mark)


class _Loader(yaml.SafeLoader):
    """Composes nodes only. Even if someone passes it to ``yaml.load``, nothing is constructed."""

    yaml_implicit_resolvers = _Core.yaml_implicit_resolvers
    yaml_constructors: ClassVar[dict] = {None: _refuse_construction}
    yaml_multi_constructors: ClassVar[dict] = {}

    def compose_node(self, parent, index):
        # an alias would share one node between several paths (and allows "billion laughs")
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(
                None, None, f"YAML aliases (*{event.anchor}) are not supported; "
                "write the value out, or use cases: for variants", event.start_mark)
        return super().compose_node(parent, index)


class _Dumper(yaml.SafeDumper):
    """Dumps with the loader's scalar rules, so strings like ``1e6`` get quoted; no aliases."""

    yaml_implicit_resolvers = _Core.yaml_implicit_resolvers

    def ignore_aliases(self, data):
        return True


def _show_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag


def _line(node) -> int:
    return node.start_mark.line + 1


def _dotted(path: tuple[str, ...]) -> str:
    return ".".join(path)


def _compose(text: str, file: str, *, what: str = "") -> yaml.Node | None:
    """Compose ``text`` into a node tree; YAML errors become one ScenarioError with the line."""
    loader = None
    try:
        loader = _Loader(text)  # the reader already refuses control characters here
        return loader.get_single_node()
    except _Refused as err:
        raise ScenarioError(f"{what}{err.problem}", file=file,
                            line=err.problem_mark.line + 1) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        problem = err.problem or err.context or "invalid YAML"
        context = f" ({err.context})" if err.context and err.problem else ""
        where = f", column {mark.column + 1}" if mark is not None else ""
        raise ScenarioError(f"{what}YAML syntax error: {problem}{context}{where}", file=file,
                            line=mark.line + 1 if mark is not None else None) from None
    except yaml.reader.ReaderError as err:
        line = text.count("\n", 0, err.position) + 1 if isinstance(text, str) else None
        raise ScenarioError(f"{what}unacceptable character #x{err.character:04x} in the file "
                            f"({err.reason}); expected printable text", file=file,
                            line=line) from None
    except yaml.YAMLError as err:
        raise ScenarioError(f"{what}unreadable YAML: {err}", file=file) from None
    except RecursionError:
        raise ScenarioError(f"{what}the YAML is nested too deeply", file=file) from None
    finally:
        if loader is not None:
            loader.dispose()


def _scalar(node: yaml.ScalarNode, file: str, path: tuple[str, ...]) -> Any:
    tag, v = node.tag, node.value
    try:
        if tag == _TAG + "null":
            return None
        if tag == _TAG + "bool":
            low = v.lower()
            if low not in ("true", "false"):
                raise ValueError
            return low == "true"
        if tag == _TAG + "int":
            s = v.replace("_", "")
            sign = -1 if s.startswith("-") else 1
            body = s.lstrip("+-")
            if body.startswith(("0o", "0O")):
                return sign * int(body[2:], 8)
            if body.startswith(("0x", "0X")):
                return sign * int(body[2:], 16)
            return sign * int(body, 10)
        if tag == _TAG + "float":
            low = v.lower()
            if low in (".inf", "+.inf"):
                return math.inf
            if low == "-.inf":
                return -math.inf
            if low == ".nan":
                return math.nan
            return float(v.replace("_", ""))
    except ValueError:
        raise ScenarioError(f"cannot read {v!r} as {_show_tag(tag)}", file=file,
                            key=_dotted(path) or None, line=_line(node)) from None
    return v


def _to_data(node: yaml.Node, path: tuple[str, ...], lines: dict, file: str) -> Any:
    """Plain Python data from a node tree, refusing tags and duplicate keys, recording lines."""
    key = _dotted(path) or None
    if node.tag not in _PLAIN_TAGS:
        raise ScenarioError(
            f"YAML tag {_show_tag(node.tag)} is not allowed: scenario files are plain data "
            "(strings, numbers, booleans, null, lists, mappings) and tags are never constructed",
            file=file, key=key, line=_line(node))
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node, file, path)
    if isinstance(node, yaml.SequenceNode):
        out_list = []
        for i, item in enumerate(node.value):
            p = (*path, str(i))
            lines[p] = _line(item)
            out_list.append(_to_data(item, p, lines, file))
        return out_list
    out: dict[str, Any] = {}
    first_line: dict[str, int] = {}
    for knode, vnode in node.value:
        if knode.tag not in _PLAIN_TAGS:
            raise ScenarioError(f"YAML tag {_show_tag(knode.tag)} is not allowed (on a key)",
                                file=file, key=key, line=_line(knode))
        if not isinstance(knode, yaml.ScalarNode) or knode.tag != _TAG + "str":
            found = (describe_value(_scalar(knode, file, path))
                     if isinstance(knode, yaml.ScalarNode) else "a " + knode.id)
            raise ScenarioError(f"a mapping key must be a string, found {found}; quote it",
                                file=file, key=key, line=_line(knode))
        k = knode.value
        if k == "<<" and knode.style is None:
            raise ScenarioError("YAML merge keys (<<) are not supported; use cases: for "
                                "variants", file=file, key=key, line=_line(knode))
        p = (*path, k)
        if k in out:
            raise ScenarioError(f"duplicate key {k!r} (first at line {first_line[k]}); YAML "
                                "would silently keep the last one", file=file, key=_dotted(p),
                                line=_line(knode))
        first_line[k] = _line(knode)
        lines[p] = _line(knode)
        out[k] = _to_data(vnode, p, lines, file)
    return out


# ---------------------------------------------------------------------------------------------
# Provenance: which key, line and file every value of a merged mapping came from
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Origin:
    key: str
    line: int | None
    file: str | None

    @property
    def rank(self) -> int:
        """Order of application: file top level < fast < case < fast.cases < --set."""
        if self.file == "--set":
            return 4
        if self.key.startswith("fast.cases."):
            return 3
        if self.key.startswith("cases."):
            return 2
        if self.key.startswith("fast."):
            return 1
        return 0


Origins = dict[tuple[str, ...], _Origin]


def _nearest(origins: Origins, path: tuple[str, ...]) -> tuple[tuple[str, ...], _Origin]:
    for n in range(len(path), -1, -1):
        if path[:n] in origins:
            return path[:n], origins[path[:n]]
    return (), _Origin("", None, None)


def _subpaths(value: Any, prefix: tuple[str, ...] = ()) -> Iterator[tuple[str, ...]]:
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _subpaths(v, (*prefix, str(k)))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _subpaths(v, (*prefix, str(i)))


def _locate(err: ScenarioError, origins: Origins, *, case: str | None = None) -> ScenarioError:
    """Rewrite an error's effective key path into the path, line and file the user wrote."""
    path = tuple(err.key.split(".")) if err.key else ()
    found, origin = _nearest(origins, path)
    rest = _dotted(path[len(found):])
    key = ".".join(p for p in (origin.key, rest) if p) or None
    message = err.message
    if case is not None and not (key or "").startswith("cases."):
        # a top-level value that fails in one case only: say which
        message += f" (in case {case!r})"
    return ScenarioError(message, file=origin.file or err.file, key=key,
                         line=err.line if err.line is not None else origin.line)


def _blame(candidates: Sequence[tuple[str, ...]], origins: Origins) -> tuple[str, ...]:
    """Of several keys a relation involves, the one the user set last (the first on a tie)."""
    return max(candidates, key=lambda p: _nearest(origins, p)[1].rank)


# ---------------------------------------------------------------------------------------------
# Merging
# ---------------------------------------------------------------------------------------------

def _is_slot(path: tuple[str, ...]) -> bool:
    return ((len(path) == 1 and path[0] in _BLOCK_SLOTS)
            or (len(path) == 3 and path[0] == "cases" and path[2] in _BLOCK_SLOTS))


def _merge(base: Any, over: Any, dst: tuple[str, ...], src: tuple[str, ...], out: Origins,
           src_origins: Origins) -> Any:
    """Merge ``over`` (from ``src`` in ``src_origins``) onto ``base`` (at ``dst`` in ``out``).

    Mappings merge deeply; a block spec whose ``type`` changes is replaced whole; anything else
    (lists, scalars, null) replaces. ``out`` is updated with the origin of every replaced value.
    """
    if _is_slot(dst):
        base = {"type": base} if isinstance(base, str) else base
        over = {"type": over} if isinstance(over, str) else over
    if isinstance(base, dict) and isinstance(over, dict) and not (
            "type" in base and "type" in over and base["type"] != over["type"]):
        merged = dict(base)
        for k, v in over.items():
            merged[k] = _merge(base.get(k, _MISSING), v, (*dst, k), (*src, k), out, src_origins)
        return merged
    for p in [p for p in out if p[:len(dst)] == dst]:
        del out[p]
    for q in _subpaths(over):
        out[dst + q] = _nearest(src_origins, src + q)[1]
    return copy.deepcopy(over)


# ---------------------------------------------------------------------------------------------
# --set overrides
# ---------------------------------------------------------------------------------------------

_SEGMENT = re.compile(r"^(?:[A-Za-z_][A-Za-z0-9_]*|[0-9]+)$")


def _parse_override(text: Any) -> tuple[tuple[str, ...], Any]:
    if not isinstance(text, str) or "=" not in text:
        raise ScenarioError(f"bad override {text!r}: expected key.path=value, "
                            "e.g. time.t_end=50 or cases.tau10.delay.tau=5", file="--set")
    key, _, value_text = text.partition("=")
    key = key.strip()
    path = tuple(key.split("."))
    if not key or not all(_SEGMENT.match(p) for p in path):
        raise ScenarioError(f"bad override {text!r}: the key path {key!r} must be dotted names "
                            "(e.g. cases.tau10.delay.tau)", file="--set", key=key or None)
    try:
        node = _compose(value_text, "--set", what=f"bad value in override {text!r}: ")
    except ScenarioError as err:  # a line of the one-line value says nothing: drop it
        raise ScenarioError(err.message, file="--set", key=key) from None
    if node is None:  # "key=" sets null
        return path, None
    try:
        value = _to_data(node, (), {}, "--set")
    except ScenarioError as err:
        raise ScenarioError(f"bad value in override {text!r}: {err.message}", file="--set",
                            key=key) from None
    return path, value


def _case_names(raw: dict) -> list[str]:
    cases = raw.get("cases")
    return list(cases) if isinstance(cases, dict) else ["main"]


def _apply_override(raw: dict, text: str, origins: Origins) -> dict:
    path, value = _parse_override(text)
    key = _dotted(path)
    if path[0] == "fast":
        raise ScenarioError(f"override {text!r}: --set cannot change 'fast' (--set values already "
                            "win over the fast overrides)", file="--set", key=key)
    if path[0] == "cases" and len(path) >= 2:
        names = _case_names(raw)
        if path[1] not in names:
            raise ScenarioError(f"override {text!r}: no case named {path[1]!r}"
                                f"{suggest(path[1], names)} (cases: {', '.join(names)})",
                                file="--set", key=key)
        if not isinstance(raw.get("cases"), dict):  # address the implicit `main` case
            raw["cases"] = {"main": {}}
            origins[("cases",)] = origins[("cases", "main")] = _Origin("cases.main", None, "--set")
    container: Any = raw
    for i, seg in enumerate(path[:-1]):
        here = path[: i + 1]
        if isinstance(container, dict):
            if not isinstance(container.get(seg), dict | list):
                if container.get(seg, None) is not None:
                    raise ScenarioError(
                        f"override {text!r}: {_dotted(here)} is "
                        f"{describe_value(container[seg])}, not a mapping", file="--set", key=key)
                container[seg] = {}
                origins[here] = _Origin(_dotted(here), None, "--set")
            container = container[seg]
        elif isinstance(container, list) and seg.isdigit() and int(seg) < len(container):
            container = container[int(seg)]
        else:
            raise ScenarioError(f"override {text!r}: {_dotted(path[:i])} has no item {seg!r}",
                                file="--set", key=key)
    last = path[-1]
    src = {("--set", *q): _Origin(".".join((key, *q)), None, "--set") for q in _subpaths(value)}
    if isinstance(container, dict):
        container[last] = _merge(container.get(last, _MISSING), value, path, ("--set",), origins,
                                 src)
    elif isinstance(container, list) and last.isdigit() and int(last) < len(container):
        container[int(last)] = _merge(container[int(last)], value, path, ("--set",), origins, src)
    else:
        raise ScenarioError(f"override {text!r}: {_dotted(path[:-1])} is "
                            f"{describe_value(container)}, not a mapping", file="--set", key=key)
    return raw


def apply_override(raw: dict, override: str) -> dict:
    """Apply one ``--set key.path=value`` override to a scenario mapping, in place.

    Parameters
    ----------
    raw : dict
        A scenario's top-level mapping (as read from YAML).
    override : str
        ``key.path=value``; ``value`` is read as a YAML scalar or flow collection
        (``time.t_end=50``, ``cases.tau10.delay.tau=5``, ``disturbance={type: step}``,
        ``noise=`` sets null). The value merges by the case rules: a block spec whose ``type``
        changes is replaced whole.

    Returns
    -------
    dict
        ``raw`` itself, updated.

    Raises
    ------
    ScenarioError
        Bad syntax, a tag in the value, an unknown case, a path through a non-mapping; the file is
        shown as ``--set``.
    """
    origins: Origins = {}
    return _apply_override(raw, override, origins)


# ---------------------------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------------------------

def _fail(message: str, path: tuple[str, ...], origins: Origins,
          case: str | None = None) -> ScenarioError:
    return _locate(ScenarioError(message, key=_dotted(path) or None), origins, case=case)


def _check_keys(mapping: dict, allowed: Sequence[str], path: tuple[str, ...], origins: Origins,
                *, where: str) -> None:
    for k in mapping:
        if k in allowed:
            continue
        if where == "case" and k in _BY_NAME:
            msg = (f"{k!r} is a scenario-wide key and cannot be set per case "
                   f"(per-case keys: {', '.join(allowed)})")
        elif where == "fast" and k in _BY_NAME:
            msg = f"{k!r} cannot be overridden in fast mode"
        else:
            msg = f"unknown key {k!r}{suggest(k, allowed)} (expected one of: {', '.join(allowed)})"
        raise _fail(msg, (*path, k), origins)


def _check_case_map(value: Any, path: tuple[str, ...], origins: Origins, *,
                    known: Sequence[str] | None) -> dict:
    """``cases`` (or ``fast.cases``): name → mapping (null = no overrides)."""
    if not isinstance(value, dict):
        raise _fail(f"expected a mapping of case name → overrides, found {describe_value(value)}",
                    path, origins)
    if known is None and not value:
        raise _fail("expected at least one case, found an empty mapping (leave `cases` out for "
                    "a single case named 'main')", path, origins)
    for name, over in value.items():
        p = (*path, name)
        if known is not None and name not in known:
            raise _fail(f"no case named {name!r}{suggest(name, known)} (cases: "
                        f"{', '.join(known)}); fast may only override existing cases", p, origins)
        if not _IDENT.match(name):
            raise _fail(f"case name {name!r} is not an identifier (expected letters, digits and "
                        "_, not starting with a digit)", p, origins)
        if over is None:
            value[name] = {}
        elif not isinstance(over, dict):
            raise _fail(f"expected a mapping of overrides for case {name!r}, found "
                        f"{describe_value(over)}", p, origins)
        _check_keys(value[name], _CASE_KEYS, p, origins, where="case")
    return value


def _check_structure(raw: dict, origins: Origins) -> None:
    _check_keys(raw, [k.name for k in KEYS], (), origins, where="top")
    if raw.get("cases") is not None:
        _check_case_map(raw["cases"], ("cases",), origins, known=None)
    fast = raw.get("fast")
    if fast is not None:
        if not isinstance(fast, dict):
            raise _fail(f"expected a mapping of overrides, found {describe_value(fast)}",
                        ("fast",), origins)
        _check_keys(fast, _FAST_KEYS, ("fast",), origins, where="fast")
        if fast.get("cases") is not None:
            _check_case_map(fast["cases"], ("fast", "cases"), origins, known=_case_names(raw))


def _section(model: type[_Section], value: Any, name: str, origins: Origins,
             case: str | None = None) -> Any:
    try:
        return model.model_validate(value)
    except ValidationError as err:
        e = err.errors(include_url=False)[0]
        if e["type"] == "order":
            fields = [(name, f) for f in e["ctx"]["fields"]]
            raise _locate(ScenarioError(e["msg"], key=_dotted(_blame(fields, origins))),
                          origins, case=case) from None
        raise _locate(pydantic_error_to_scenario_error(err, key=name, model=model), origins,
                      case=case) from None


def _seed(value: Any, path: tuple[str, ...], origins: Origins, case: str | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise _fail(f"expected a non-negative integer, found {describe_value(value)}", path,
                    origins, case)
    return value


def _block(spec: KeySpec, value: Any, origins: Origins, case: str) -> Any:
    if value is None:
        if spec.nullable:
            return None
        example = {"delay": " (for no delay: {type: constant, tau: 0})"}.get(spec.family, "")
        raise _fail(f"{spec.name} cannot be null: expected a {spec.family} block{example}",
                    (spec.name,), origins, case)
    try:
        return build_block(spec.family, value, key=spec.name)
    except ScenarioError as err:
        raise _locate(err, origins, case=case) from None


def _check_delay_fits(cfg: dict, slot: str, origins: Origins, case: str, fast: bool) -> None:
    """The delay must stay shorter than the run, else the loop never sees its own response."""
    block: DelayBlock = cfg[slot]
    time: TimeConfig = cfg["time"]
    try:
        if time.n_steps <= 2_000_000:
            tau_max = float(np.max(block.schedule(np.arange(time.n_steps) * time.dt)))
        else:  # a very long run: the block's own bound is cheaper than the whole grid
            tau_max = float(block.max_tau(time.t_end))
    except NotImplementedError:
        return
    if tau_max < time.t_end:
        return
    params = block.spec()
    candidates = [(slot, p) for p in ("tau", "values", "mean", "amplitude") if p in params]
    path = _blame(candidates, origins) if candidates else (slot,)
    which = "input delay τ_i" if slot == "delay" else "output delay τ_o"
    hint = " (fast mode shortens t_end: shorten the delay in `fast:` too)" if fast else ""
    raise _fail(f"the {which} reaches {tau_max:g} s, not shorter than the run (time.t_end = "
                f"{time.t_end:g} s): the loop would never see its response; expected a delay "
                f"< t_end{hint}", path, origins, case)


def _build_case(name: str, merged: dict, origins: Origins, *, fast: bool,
                explicit: bool) -> CaseConfig:
    where = name if explicit else None
    cfg: dict[str, Any] = {}
    for spec in KEYS:
        if spec.scope != "case":
            continue
        value = merged.get(spec.name, _MISSING)
        if value is _MISSING:
            if spec.required:
                kind = f"an {spec.family} block" if spec.family else "a mapping"
                example = {"time": "time: {dt: 0.01, t_end: 30}",
                           "plant": "plant: {type: tf, num: [1], den: [1, 1]}",
                           "controller": "controller: {type: tf, num: [1], den: [1]}"}
                raise _fail(f"required key {spec.name!r} is missing: expected {kind}, e.g. "
                            f"{example.get(spec.name, '')}", (spec.name,), origins, where)
            value = copy.deepcopy(spec.default)
        if spec.kind == "section":
            cfg[spec.name] = _section(spec.model, value, spec.name, origins, where)
        elif spec.kind == "int":
            cfg[spec.name] = _seed(value, (spec.name,), origins, where)
        elif spec.kind == "block":
            cfg[spec.name] = _block(spec, value, origins, where)
        elif spec.kind == "blocks":
            if value is None:
                value = []
            if not isinstance(value, list):
                raise _fail(f"expected a list of {spec.family} blocks, found "
                            f"{describe_value(value)}", (spec.name,), origins, where)
            items = []
            for i, item in enumerate(value):
                try:
                    items.append(build_block(spec.family, item, key=f"{spec.name}.{i}"))
                except ScenarioError as err:
                    raise _locate(err, origins, case=where) from None
            cfg[spec.name] = tuple(items)
    for slot in ("delay", "output_delay"):
        _check_delay_fits(cfg, slot, origins, where, fast)
    return CaseConfig(name=name, **cfg)


def _default_name(file: str) -> str:
    if file.startswith("<"):
        return "scenario"
    return Path(file).stem


def _build(raw: Any, origins: Origins, *, file: str, overrides: Sequence[str],
           fast: bool) -> Scenario:
    if raw is None:
        raise ScenarioError("the scenario is empty; expected a mapping with at least 'time', "
                            "'plant' and 'controller'", file=file)
    if not isinstance(raw, dict):
        kind = "a list" if isinstance(raw, list) else f"the scalar {describe_value(raw)}"
        raise ScenarioError(f"expected a mapping of scenario keys at the top level, found {kind}",
                            file=file, line=1)
    _check_structure(raw, origins)

    if fast and raw.get("fast") is not None:
        over = raw.pop("fast")
        raw = _merge(raw, over, (), ("fast",), origins, origins)
    for text in overrides:
        raw = _apply_override(raw, text, origins)
    _check_structure(raw, origins)  # --set may have broken what the file had right

    # scenario-wide scalars
    name = raw.get("name")
    if name is None:
        name = _default_name(file)
        if not _NAME.match(name):
            raise _fail(f"the file name {name!r} is not a valid scenario name (letters, digits, "
                        "_ . + -); set `name:` explicitly", ("name",), origins)
    elif not isinstance(name, str) or not _NAME.match(name):
        raise _fail(f"expected a scenario name (letters, digits, _ . + -; it names the results "
                    f"folder), found {describe_value(name)}", ("name",), origins)
    description = raw.get("description")
    if description is None:
        description = ""
    elif not isinstance(description, str):
        raise _fail(f"expected a string, found {describe_value(description)}", ("description",),
                    origins)
    seed = _seed(raw.get("seed", 0), ("seed",), origins)
    metrics = _section(MetricsConfig, raw.get("metrics", {}), "metrics", origins)
    figure = _section(FigureConfig, raw.get("figure", {}), "figure", origins)

    # the cases
    # defaults first, so that a case's `delay: {tau: 10}` merges over the default constant delay
    base = {k.name: copy.deepcopy(k.default) for k in KEYS
            if k.scope == "case" and isinstance(k.default, dict)}
    base.update({k: v for k, v in raw.items() if k in _CASE_KEYS})
    base_origins = {p: o for p, o in origins.items() if not p or p[0] in _CASE_KEYS}
    for slot in _BLOCK_SLOTS:
        if isinstance(base.get(slot), str):
            base[slot] = {"type": base[slot]}
    explicit = isinstance(raw.get("cases"), dict)
    case_overrides = raw["cases"] if explicit else {"main": {}}
    cases: dict[str, CaseConfig] = {}
    for case_name, over in case_overrides.items():
        case_origins = dict(base_origins)
        merged = _merge(base, over, (), ("cases", case_name), case_origins, origins)
        cases[case_name] = _build_case(case_name, merged, case_origins, fast=fast,
                                       explicit=explicit)

    # cross-checks against the case names
    names = list(cases)
    ref = metrics.reference_case
    if ref is not None and ref not in cases:
        raise _fail(f"no case named {ref!r}{suggest(ref, names)} (cases: {', '.join(names)})",
                    ("metrics", "reference_case"), origins)
    for section in ("colors", "labels"):
        for case_name in getattr(figure, section):
            if case_name not in cases:
                raise _fail(f"no case named {case_name!r}{suggest(case_name, names)} (cases: "
                            f"{', '.join(names)})", ("figure", section, case_name), origins)

    return Scenario(name=name, description=description, file=file, seed=seed, raw=raw,
                    cases=cases, figure=figure, metrics=metrics)


def parse_scenario(text: str, *, file: str = "<string>", overrides: Sequence[str] = (),
                   fast: bool = False) -> Scenario:
    """Parse and validate a scenario from YAML text.

    Parameters
    ----------
    text : str
        The YAML document.
    file : str
        Shown in error messages; its stem is the default ``name`` (``"scenario"`` for
        ``"<string>"``).
    overrides : sequence of str
        ``--set`` overrides ``key.path=value``, applied last, in order.
    fast : bool
        Merge the scenario's ``fast:`` overrides (CI's short mode).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The first problem found, with file, key path, line, what was found and what was expected.
    """
    if isinstance(overrides, str):  # a lone string would be iterated character by character
        overrides = (overrides,)
    node = _compose(text, file)
    lines: dict[tuple[str, ...], int] = {}
    try:
        raw = _to_data(node, (), lines, file) if node is not None else None
    except RecursionError:
        raise ScenarioError("the YAML is nested too deeply", file=file) from None
    origins: Origins = {(): _Origin("", None, file)}
    origins.update({p: _Origin(_dotted(p), ln, file) for p, ln in lines.items()})
    return _build(raw, origins, file=file, overrides=overrides, fast=fast)


def load_scenario(path: str | Path, *, overrides: Sequence[str] = (),
                  fast: bool = False) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or path-like
        The YAML file (UTF-8).
    overrides : sequence of str
        ``--set`` overrides ``key.path=value``, applied last, in order.
    fast : bool
        Merge the scenario's ``fast:`` overrides (CI's short mode).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The file cannot be read, or is not a valid scenario (see :func:`parse_scenario`).
    """
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text: {err.reason} at byte {err.start}",
                            file=file) from None
    except OSError as err:
        raise ScenarioError(f"cannot read the scenario: {err.strerror or err}", file=file) from None
    return parse_scenario(text, file=file, overrides=overrides, fast=fast)
