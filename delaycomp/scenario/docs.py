"""Generate ``docs/scenarios.md`` from the scenario schema and the block registry.

::

    python -m delaycomp.scenario.docs > docs/scenarios.md

Everything in the page comes from code: the top-level keys from :data:`delaycomp.scenario.KEYS`,
the sections from their pydantic models (field descriptions, defaults, constraints and
``json_schema_extra={"unit": ...}``), the blocks from the registry (class ``summary`` and the
``Params`` model). A test checks that the committed page equals :func:`render_scenarios_md`, so
regenerate it after adding a block or a key.
"""

from __future__ import annotations

import sys
import types
import typing
from typing import Any

import annotated_types
import yaml
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from ..registry import KINDS, figure_kind_summary, figure_kinds, names
from .model import KEYS, KeySpec
from .ranges import (
    MAX_AXIS_LIMIT,
    MAX_COEFFICIENT,
    MAX_INT64,
    MAX_MODEL_ORDER,
    MAX_POLYNOMIAL_LENGTH,
    Range,
    range_text,
)
from .sections import STANDARD_SIGNALS, FigureConfig, TypeName
from .strict_yaml import Dumper

__all__ = ["main", "render_scenarios_md"]

#: What each registry family is for, and which top-level keys take it.
FAMILIES = {
    "signal": "Open-loop signals, sampled before the run: `reference`, `disturbance`, "
              "`output_disturbance`. Amplitudes are in the units of the slot (plant input units "
              "for `disturbance`, plant output units for `reference` and `output_disturbance`).",
    "lti": "Linear time-invariant systems (continuous; discretised at build time by each block's "
           "`discretization` method): `plant`, `controller`.",
    "delay": "Transport delays τ(t) in seconds: `delay` (τ_i) and `output_delay` (τ_o). The "
             "largest τ over the run must stay below `time.t_end`.",
    "noise": "Measurement noise σ added to y to give y_meas (plant output units): `noise`.",
    "nonlinearity": "Memoryless nonlinearities on the control signal u: `saturation`.",
    "compensator": "Compensators, listed under `compensators`; each plugs into a slot of the "
                   "loop (see *The loop*).",
}

LOOP_DRAWING = r"""
                 slot `feedback`: e = r - y_meas
                 (a Smith predictor replaces y_meas by its prediction)
                  |
                  v
  r ---->(+)----- e ----> controller ---- u ----> [saturation] ----> input delay tau_i
          ^ -                                                                 |
          |                                                                   | u_delayed
          |                                                                   v
          |              d (input disturbance, acts on the plant) ---------->(+)
          |                                                                   |
          |    slot `plant_input`: u_plant = u_delayed + d                    | u_plant
          |    (a DOB sits next to the plant: it reads u_delayed and          v
          |     y_meas, and subtracts its estimate of d here)               plant
          |                                                                   |
          |                                                                   | y_plant
          |                                                                   v
          |                                                           output delay tau_o
          |                                                                   |
          |                                                                   v
          |                                 output disturbance ------------->(+)
          |                                                                   |
          |                                                                   | y
          |                                                                   v
          |                                 noise sigma -------------------->(+)
          |                                                                   |
          |                                                                   | y_meas
          +-------------------------------------------------------------------+
""".strip("\n")


def _inline(value: Any) -> str:
    """A value as one line of YAML (flow style), as a user would write it."""
    if isinstance(value, tuple):
        value = [_plain(v) for v in value]
    value = _plain(value)
    text = yaml.dump(value, Dumper=Dumper, default_flow_style=True, width=10_000,
                     allow_unicode=True, sort_keys=False).strip()
    return text.removesuffix("\n...").removesuffix("...").strip()


def _plain(v: Any) -> Any:
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, BaseModel):
        return v.model_dump(mode="json")
    return v


def _type_text(ann: Any) -> str:
    """A readable name of a field's type: ``number``, ``list of numbers``, ``string or null``."""
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if origin is typing.Annotated:
        # a shared range type (delaycomp.scenario.ranges) inside a list or a union: its words
        # (a Range's words say all: the items' own bounds are not repeated)
        words = _annotated_range(args[1:])
        base = _type_text(_bare(args[0]) if _has_range(args[1:]) else args[0])
        return base + (f" ({words})" if words else "")
    if origin is typing.Literal:
        return "one of " + ", ".join(f"`{a}`" for a in args)
    if origin in (typing.Union, types.UnionType):
        parts = [a for a in args if a is not type(None)]
        text = " or ".join(_type_text(a) for a in parts)
        return text + " or null" if len(parts) < len(args) else text
    if origin in (tuple, list, set, frozenset):
        inner = args[0] if args else Any
        return "list of " + _plural(_type_text(inner)) if inner is not Any else "list"
    if origin is dict:
        return f"mapping of {_type_text(args[0])} to {_type_text(args[1])}" if args else "mapping"
    return {float: "number", int: "integer", bool: "boolean", str: "string",
            type(None): "null"}.get(ann, getattr(ann, "__name__", str(ann)))


def _plural(text: str) -> str:
    if text.startswith("list of "):
        return "lists of " + text[len("list of "):]
    head, paren, rest = text.partition(" (")  # "number (|c| <= 1e+12)": the range stays
    plural = {"number": "numbers", "integer": "integers", "string": "strings",
              "boolean": "booleans", "list": "lists"}.get(head, head)
    return plural + paren + rest


def _has_range(metadata) -> bool:
    return any(isinstance(m, Range) for m in metadata)


def _bare(ann: Any) -> Any:
    """``ann`` without the ``Annotated`` metadata of its items (``tuple[float, float]``)."""
    args = typing.get_args(ann)
    if typing.get_origin(ann) is typing.Annotated:
        return _bare(args[0])
    if typing.get_origin(ann) is tuple and args:
        return tuple[tuple(_bare(a) for a in args)]  # type: ignore[misc]
    return ann


def _annotated_range(metadata) -> str:
    """The range an ``Annotated`` type declares: its :class:`~.ranges.Range` words, else its
    bounds (``> 0``)."""
    flat = []
    for m in metadata:
        flat.extend(m.metadata if isinstance(m, FieldInfo) else [m])
    words = [range_text(m) for m in flat if range_text(m)]
    return ", ".join(words) if words else _bounds(flat)


def _constraints(field) -> str:
    text = field.annotation in (str, str | None)
    return _bounds(field.metadata, text=text)


def _bounds(metadata, *, text: bool = False) -> str:
    out = []
    for m in metadata:
        if range_text(m):
            out.append(range_text(m))
        elif isinstance(m, annotated_types.Gt):
            out.append(f"> {m.gt:g}")
        elif isinstance(m, annotated_types.Ge):
            out.append(f">= {m.ge:g}")
        elif isinstance(m, annotated_types.Lt):
            out.append(f"< {m.lt:g}")
        elif isinstance(m, annotated_types.Le):
            # an int64 bound as its power of two, not 9.22337e+18
            out.append("<= 2**63 − 1" if m.le == MAX_INT64 else f"<= {m.le:g}")
        elif isinstance(m, annotated_types.MinLen) and m.min_length:
            out.append(f"at least {m.min_length} item{'s' if m.min_length != 1 else ''}")
        elif isinstance(m, annotated_types.MaxLen):
            out.append(f"at most {m.max_length} "
                       f"{'characters' if text else 'items'}")
    return ", ".join(out)


def _unit(field) -> str:
    extra = field.json_schema_extra
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def _cell(text: Any) -> str:
    # a table cell: one line, and a literal | would split the cell
    return str(text).replace("\n", " ").replace("|", "\\|")


def _default(field) -> str:
    if field.is_required():
        return "required"
    value = field.get_default(call_default_factory=True)
    return "—" if value is PydanticUndefined else f"`{_inline(value)}`"


def _fields_table(model: type[BaseModel], *, head: str = "key",
                  skip: tuple[str, ...] = ()) -> list[str]:
    rows = [f"| {head} | type | default | unit | description |",
            "|---|---|---|---|---|"]
    for name, field in model.model_fields.items():
        if name in skip:
            continue
        named = next((m.name for m in field.metadata if isinstance(m, TypeName)), None)
        kind = named or _type_text(field.annotation)
        cons = _constraints(field)
        rows.append("| " + " | ".join(_cell(c) for c in (
            f"`{name}`", kind + (f", {cons}" if cons else ""), _default(field),
            _unit(field) or "—", field.description or "")) + " |")
    return rows


def _key_type(k: KeySpec) -> str:
    text = {"str": "string", "int": "integer", "section": "mapping (see below)",
            "block": f"{k.family} block", "blocks": f"list of {k.family} blocks",
            "mapping": "mapping"}[k.kind]
    return text + " or null" if k.nullable and k.kind != "mapping" else text


def _key_default(k: KeySpec) -> str:
    if k.required:
        return "required"
    if k.name == "name":
        return "the file's stem"
    if k.kind == "section":
        return "all defaults"
    if k.name == "cases":
        return "one case `main`"
    if k.name == "fast":
        return "none"
    return f"`{_inline(k.default)}`"


def _top_level() -> list[str]:
    rows = ["| key | per case | type | default | unit | description |",
            "|---|---|---|---|---|---|"]
    for k in KEYS:
        rows.append("| " + " | ".join(_cell(c) for c in (
            f"`{k.name}`", "yes" if k.scope == "case" else "no", _key_type(k), _key_default(k),
            k.unit or "—", k.description)) + " |")
    return rows


def _options_tables(cls, seen: dict) -> list[str]:
    """The tables of a block's mapping parameters whose keys a model of their own validates
    (``optimise``): in full the first time, by reference after."""
    out: list[str] = []
    for name, field in cls.Params.model_fields.items():
        named = next((m for m in field.metadata if isinstance(m, TypeName)), None)
        if named is None or named.options is None:
            continue
        if named.options in seen:
            out += [f"`{name}`: the options listed under `type: {seen[named.options]}`.", ""]
            continue
        seen[named.options] = cls.registry_name
        out += [f"`{name}` options (each optional; checked when the scenario is validated):",
                "", *_fields_table(named.options, head="option"), ""]
    return out


def _blocks() -> list[str]:
    out: list[str] = []
    seen: dict = {}
    table = names()
    for kind in KINDS:
        out += [f"### Family `{kind}`", "", FAMILIES.get(kind, ""), ""]
        blocks = table.get(kind, {})
        if not blocks:
            out += ["No block of this family is registered yet.", ""]
            continue
        for name in sorted(blocks):
            cls = blocks[name]
            summary = getattr(cls, "summary", "") or _first_line(cls.__doc__)
            out += [f"#### `type: {name}`", "", summary, ""]
            unit = getattr(cls, "unit", "")
            if unit:
                out += [f"Signal unit: {unit}.", ""]
            if cls.Params.model_fields:
                out += [*_fields_table(cls.Params, head="parameter"), ""]
                out += _options_tables(cls, seen)
            else:
                out += ["No parameters.", ""]
    return out


def _figure_section() -> list[str]:
    """``figure``: the keys every kind takes, then each declared kind with its own options."""
    lines = ["### `figure`", "", _first_line(FigureConfig.__doc__) + " The section is written "
             "flat: the keys below, and beside them the options of its `kind` (and, in a "
             "scenario with a `sweep` section, those of the sweep's figure kind). An option of "
             "another kind is refused; set to null, it is ignored.", "",
             *_fields_table(FigureConfig, skip=("options", "sweep_options")), ""]
    for sweep, what in ((False, "Figure kinds (`figure.kind`)"),
                        (True, "Sweep figure kinds (`sweep.figure`; they read the same "
                               "`figure` section)")):
        lines += [f"#### {what}", ""]
        for kind, options in sorted(figure_kinds(sweep=sweep).items()):
            lines += [f"`{kind}` — {figure_kind_summary(kind)}.", ""]
            lines += ([*_fields_table(options, head="option"), ""] if options.model_fields
                      else ["No options of its own.", ""])
    return lines


def _first_line(doc: str | None) -> str:
    """A docstring's summary line in Markdown (RST ``code`` → `code`)."""
    return (doc or "").strip().split("\n")[0].replace("``", "`")


def render_scenarios_md() -> str:
    """The text of ``docs/scenarios.md``, generated from the schema and the registry."""
    sections = [k for k in KEYS if k.kind == "section"]
    lines = [
        "# Scenario files",
        "",
        "<!-- Generated by `python -m delaycomp.scenario.docs > docs/scenarios.md` from the scenario "
        "schema (delaycomp/scenario/) and the block registry. Do not edit by hand. -->",
        "",
        "A scenario is a YAML file that describes one closed loop and the *cases* (variants of "
        "it) compared on the same inputs. `delaycomp validate FILE` checks one without running "
        "it; `delaycomp run FILE` simulates every case.",
        "",
        "```yaml",
        "name: fig6_8",
        "description: H∞ loop, step reference, input delay τ = 10 s against no delay",
        "time: {dt: 0.01, t_end: 200}",
        "plant: {type: tower_trainer_60}",
        "controller: {type: hinf_mixsyn}",
        "reference: {type: step}",
        "delay: {type: constant, tau: 0}",
        "divergence: {bound: 1.0e3}",
        "metrics: {reference_case: no_delay}",
        "figure: {kind: time, signals: [y, u], colors: {no_delay: green, tau10: red}}",
        "fast:",
        "  time: {t_end: 150}",
        "cases:",
        "  no_delay: {}",
        "  tau10: {delay: {tau: 10.0}}",
        "```",
        "",
        "## Units",
        "",
        "Times and delays are in seconds (s), frequencies in rad/s, margins in dB and degrees. "
        "Signals are in the plant's own units: u, d and the saturation limits in plant input "
        "units; r, y, y_meas, the noise σ and the output disturbance in plant output units. "
        "The thesis does not state the units of the Tower Trainer 60 model (elevator angle in, "
        "altitude out), so neither do we.",
        "",
        "## The loop",
        "",
        "Every case builds the same loop; the keys fill its slots. Compensators plug into two "
        "named slots by rewriting a summing junction:",
        "",
        "```text",
        LOOP_DRAWING,
        "```",
        "",
        "* `feedback` — what the controller sees, `e = r − y_meas` by default. A Smith predictor "
        "rewrites it (it replaces y_meas by its prediction of the undelayed output).",
        "* `plant_input` — the plant's input, `u_plant = u_delayed + d` by default. A disturbance "
        "observer (DOB) sits next to the plant: it reads `u_delayed` and `y_meas` and subtracts "
        "its estimate of d here.",
        "",
        "`delay` is the input delay τ_i (between the saturation and the plant), `output_delay` "
        "the output delay τ_o (between the plant and y). `disturbance` d acts at the plant input, "
        "`output_disturbance` is added to the delayed plant output, `noise` σ to y (the "
        "controller sees y_meas = y + σ).",
        "",
        "Recordable signals: " + ", ".join(f"`{s}`" for s in STANDARD_SIGNALS)
        + " (`tau` is τ_i(t)), and block signals named `block/signal`.",
        "",
        "## Top-level keys",
        "",
        "Keys marked *per case* can be given at the top level (shared by all cases) and "
        "overridden in each case; the others belong to the whole scenario. Unknown keys are "
        "errors.",
        "",
        *_top_level(),
        "",
        "A block is written `{type: <name>, <parameter>: <value>, ...}`; a bare name (`step`) "
        "means `{type: step}`. The blocks of each family are listed under *Blocks*.",
        "",
    ]
    for k in sections:
        if k.name == "figure":
            lines += _figure_section()
            continue
        lines += [f"### `{k.name}`", "", _first_line(k.model.__doc__), "",
                  *_fields_table(k.model), ""]
    lines += [
        "## Cases, `fast` and `--set`",
        "",
        "* **Cases.** `cases` maps each case name (an identifier: letters, digits, `_`) to a "
        "partial mapping merged over the top-level keys. Without `cases` there is one case, "
        "`main`. A case may override any per-case key, but not `name`, `description`, `cases`, "
        "`fast`, `metrics` or `figure`. `name: {}` (or `name:` with nothing) is a case with no "
        "overrides.",
        "* **Merge rule.** Mappings merge deeply. A block whose `type` changes is *replaced "
        "whole*; with the same (or no) `type` its parameters merge, so "
        "`cases: {tau10: {delay: {tau: 10}}}` works over `delay: {type: constant, tau: 0}` (or "
        "over the default delay). Lists and scalars are replaced. `null` sets an optional key "
        "(`disturbance`, `output_disturbance`, `noise`, `saturation`, `compensators`) to none.",
        "* **`fast`.** With `--fast` (CI's short mode) the `fast` mapping is merged over the top "
        "level first, by the same rules, before the cases; it may override existing cases as "
        "`fast: {cases: {tau10: {...}}}`. Without `--fast` only its keys are checked.",
        "* **`--set key.path=value`.** Applied last, in order, so it wins over the file and "
        "`fast`. The value is read as a YAML scalar or flow collection (`--set time.t_end=50`, "
        "`--set cases.tau10.delay.tau=5`, `--set 'disturbance={type: step, amplitude: 0.1}'`, "
        "`--set noise=` for null) and merges by the rule above. `--set` cannot change `fast` "
        "or create a case.",
        "* **Checks after merging.** Each case is validated on its own: `time.dt < time.t_end`, "
        "every delay's largest value over the run must be below `time.t_end`, and every "
        "parameter whose range depends on the loop step is checked against the case's "
        "`time.dt` (a block's `sample_time` or an estimator's period a whole multiple of dt, a "
        "noise `hold` at least dt, an adaptive Smith predictor's FIR at most MAX_PARAMETERS "
        "taps). An error in a value a case set is reported at the case's key "
        "(`cases.tau10.delay.tau`), otherwise at the top-level key; one from `--set` names the "
        "override (`--set sweep.n=0: sweep.n: expected a value >= 1, found 0`).",
        "",
        "## Ranges",
        "",
        "Every number in a scenario is finite: `.inf` and `.nan` are refused everywhere. Each "
        "parameter's range is given beside its type in the tables (`> 0`, `>= 0, <= 1`, …), "
        "declared with the parameter (`delaycomp/scenario/ranges.py` holds the shared ones). "
        f"Polynomial coefficients, zeros, poles, gains and state-space entries are limited to "
        f"|c| <= {MAX_COEFFICIENT:g} (MAX_COEFFICIENT: far beyond any physical model, and far "
        "enough from float overflow that realisations and designs stay finite); a model written "
        f"in a scenario has order at most {MAX_MODEL_ORDER} (MAX_MODEL_ORDER: at most "
        f"{MAX_POLYNOMIAL_LENGTH} coefficients per polynomial, {MAX_MODEL_ORDER} zeros, poles or "
        "states; `validate` of an order-200 plant measured 3.0 s, order 500 4.4 s, order 3000 "
        "more than 300 s in the review); seeds and the integers stored in trace and sweep files are at most "
        "2**63 − 1 (int64). A figure section's texts are at most 1000 characters and valid "
        "UTF-8, its lists and mappings at most 1000 items (what the trace reader accepts, "
        "MAX_LABEL_CHARS and MAX_FIGURE_ITEMS); `legend_loc` is one of matplotlib's legend "
        f"locations. A figure's axis limits are `[low, high]` with low < high and "
        f"|v| <= {MAX_AXIS_LIMIT:g}. A range "
        "that depends on the loop step (`a whole multiple of time.dt`, `>= time.dt`) is checked "
        "when the case is validated, at the parameter's key path and line.",
        "",
        "## Resource limits",
        "",
        "Before a case is built, `validate` (with `--no-build` too) and `run` estimate the "
        "memory it needs (`delaycomp/loop/footprint.py`): the time grid and every per-step "
        "array (exogenous signals and their compiled copy, delay schedules, the result's time "
        "vector), the recorded signals (8 bytes × steps each), the delay lines (max τ/dt), the "
        "noise draws (t_end/hold), the frequency grids (`analysis.n_omega` × analysed loops), "
        "the grid of every `approximation: optimise` (`optimise.n_omega` × 320 B + 32 B per "
        "fitted coefficient, measured 401–446 B per point at degrees 2/1) and a fixed 4 MiB; once the loop is built, before it is compiled, the same model "
        "again from the built diagram, adding what compensators bring (an RLS estimator's "
        "covariance n², θ history and delay lines; model delays; scheduled models). A run "
        "keeps every case's signals until the trace file is written, so a scenario's estimate "
        "is the sum over its cases. For a normal case the estimate lies between the peak the "
        "run allocates and twice it (tested against `tracemalloc`).",
        "",
        "Over the limit the scenario is refused before anything is allocated, exit 2: "
        "`ResourceError` (a `ScenarioError`) names the file, the key path and line of the "
        "largest term (`time.t_end`, `record.signals`, `analysis.n_omega`, `noise.hold`, "
        "`compensators.0`, `controller.optimise.n_omega`), the estimate, the limit, the terms per case and how to shrink the "
        "largest one (a larger dt or a shorter t_end, fewer recorded signals, a longer hold, a "
        "slower estimator rate, a smaller n_omega). The limit is half the machine's physical "
        "memory (`os.sysconf`; 8 GiB assumed where the system does not say), or "
        "`--max-memory SIZE` on `validate`, `run` and `sweep` (`4GiB`, `500M`, `1e9`: K/M/G "
        "are powers of 1000, KiB/MiB/GiB of 1024), `max_memory=` (bytes) in "
        "`delaycomp.simulate`, `run_scenario` and `run_sweep`. A sweep is bounded the same way "
        "(docs/sweeps.md, \"Resource limits\").",
        "",
        "## YAML rules and errors",
        "",
        "Scenario files are plain data: strings, numbers, booleans, null, lists and mappings, "
        "read with YAML 1.2 core scalars (`true`/`false` only, so `yes`, `no`, `on` are strings; "
        "`1e6` is a number; dates stay strings). Tags (`!!python/...`, `!custom`, `!!binary`, "
        "`!!set`, ...), aliases (`*name`), merge keys (`<<`) and duplicate keys are refused; a "
        "tag never constructs anything.",
        "",
        "Every mistake is reported as one line, `file:line: key.path: what was found and what "
        "was expected`, with \"did you mean …\" for a misspelt key or block type, e.g.:",
        "",
        "```text",
        "configs/x.yaml:3: plant.type: unknown lti block 'tf2'; did you mean 'tf'? (known: ...)",
        "configs/x.yaml:9: cases.tau10.delay.tau: the input delay τ_i reaches 40 s, not shorter "
        "than the run (time.t_end = 30 s): ...",
        "--set: time.dtt: unknown key 'dtt'; did you mean 'dt'? (expected one of: dt, t_end)",
        "```",
        "",
        "## Blocks",
        "",
        "Generated from the registry (`delaycomp blocks` prints the same). Parameters without a "
        "default are required.",
        "",
        *_blocks(),
    ]
    while lines and lines[-1] == "":
        lines.pop()
    return "\n".join(lines) + "\n"


def main() -> None:
    """Print ``docs/scenarios.md`` to stdout."""
    sys.stdout.write(render_scenarios_md())


if __name__ == "__main__":
    main()
