"""The validated scenario: the table of top-level keys, one :class:`CaseConfig` per case, and the
:class:`Scenario` that holds them.

Blocks are held as the instances the registry built (``plant``, ``delay``, ...); this module
never imports a block class.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import yaml
from pydantic import BaseModel

from .sections import (
    AnalysisConfig,
    DivergenceConfig,
    FigureConfig,
    MetricsConfig,
    RecordConfig,
    SweepConfig,
    TimeConfig,
)
from .strict_yaml import Dumper

__all__ = [
    "BLOCK_KEYS",
    "CASE_KEYS",
    "FAST_KEYS",
    "KEYS",
    "KEYS_BY_NAME",
    "MISSING",
    "SCENARIO_KEYS",
    "CaseConfig",
    "KeySpec",
    "Scenario",
    "is_block",
]

#: The value of an absent key (distinct from null).
MISSING: Any = type("_Missing", (), {"__repr__": lambda self: "<missing>"})()


def is_block(value: Any) -> bool:
    """Whether ``value`` is a registered block instance (its class carries a registry name)."""
    return getattr(type(value), "registry_name", None) is not None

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
        YAML value used when the key is absent (``MISSING`` for required keys).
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
    default: Any = MISSING
    unit: str = ""


KEYS: tuple[KeySpec, ...] = (
    KeySpec("name", "str", "scenario", "scenario name; results go to results/<name>/ "
            "(letters, digits, `_ . + -`)", default=None),
    KeySpec("description", "str", "scenario", "one line shown in the trace file and the report",
            default=""),
    KeySpec("time", "section", "case", "fixed step and run length", model=TimeConfig,
            required=True, unit="s"),
    KeySpec("seed", "int", "case", "seed of the random streams (noise, random references); "
            "0 … 2**63 − 1", default=0),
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

KEYS_BY_NAME = {k.name: k for k in KEYS}
CASE_KEYS = tuple(k.name for k in KEYS if k.scope == "case")
SCENARIO_KEYS = tuple(k.name for k in KEYS if k.scope == "scenario")
BLOCK_KEYS = frozenset(k.name for k in KEYS if k.kind == "block")
FAST_KEYS = tuple(k.name for k in KEYS if k.name not in ("name", "fast"))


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
    # blocks, as the registry built them (family in the comment; see delaycomp.blocks.base)
    plant: Any                      # lti block
    controller: Any                 # lti block
    reference: Any                  # signal block
    delay: Any                      # delay block
    output_delay: Any               # delay block
    disturbance: Any | None         # signal block
    output_disturbance: Any | None  # signal block
    noise: Any | None               # noise block
    saturation: Any | None          # nonlinearity block
    compensators: tuple[Any, ...]   # compensator blocks
    record: RecordConfig
    divergence: DivergenceConfig
    analysis: AnalysisConfig

    def spec(self) -> dict[str, Any]:
        """The case as a complete scenario mapping (every per-case key spelled out)."""
        out: dict[str, Any] = {}
        for name in CASE_KEYS:
            value = getattr(self, name)
            if is_block(value):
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
    overrides : tuple of str
        The ``--set`` overrides applied, in order (recorded in the trace file).
    fast : bool
        Whether the ``fast:`` overrides were merged.
    origins : dict
        Case name → where each of its values was written (effective key path → file, key,
        line): what :func:`~delaycomp.scenario.locate_in_case` reads to point an error found
        when the case is built at the line the user wrote.
    """

    name: str
    description: str
    file: str | None = field(compare=False)
    seed: int
    raw: dict[str, Any] = field(compare=False, repr=False)
    cases: dict[str, CaseConfig]
    figure: FigureConfig
    metrics: MetricsConfig
    overrides: tuple[str, ...] = field(default=(), compare=False)
    fast: bool = field(default=False, compare=False)
    origins: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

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
            "figure": self.figure.to_json(),
            "cases": {n: c.spec() for n, c in self.cases.items()},
        }
        if self.raw.get("sweep") is not None:
            # as written (the sweep validates it): it also decides which options the figure
            # section may carry (the sweep's figure kind's)
            doc["sweep"] = self.raw["sweep"]
        return yaml.dump(doc, Dumper=Dumper, sort_keys=False, allow_unicode=True,
                         default_flow_style=None, width=100)

