"""Reading and validating a scenario: YAML text or a file in, one :class:`Scenario` out.

Every key is validated; a mistake gives exactly one :class:`~delaycomp.errors.ScenarioError`
naming the file, the key path (``cases.tau10.delay.tau``), the line, what was found and what was
expected — with "did you mean …" for misspelt keys and block types. The format is documented in
``docs/scenarios.md`` (generated from the schema).
"""

from __future__ import annotations

import copy
import os
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..errors import RegistryError, ScenarioError
from ..registry import figure_kind, figure_kinds, suggest
from .block_spec import build_block
from .describe import describe_value, pydantic_error_to_scenario_error
from .merge import (
    Origin,
    Origins,
    apply_override_at,
    blame,
    case_names,
    locate,
    merge,
    subpaths,
)
from .model import (
    BLOCK_KEYS,
    CASE_KEYS,
    FAST_KEYS,
    KEYS,
    KEYS_BY_NAME,
    MISSING,
    CaseConfig,
    KeySpec,
    Scenario,
)
from .plain import DICT_FILE, check_discrete, plain_data
from .ranges import MAX_SEED
from .sections import (
    FIGURE_COMMON_KEYS,
    SWEEP_FIGURE_DEFAULTS,
    FigureConfig,
    MetricsConfig,
    Section,
    TimeConfig,
    figure_text_problem,
)
from .strict_yaml import compose, dotted, to_data

__all__ = ["load_scenario", "locate_in_case", "parse_mapping", "parse_scenario"]

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}$")

# ---------------------------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------------------------

def _fail(message: str, path: tuple[str, ...], origins: Origins,
          case: str | None = None) -> ScenarioError:
    return locate(ScenarioError(message, key=dotted(path) or None), origins, case=case)


def _check_keys(mapping: dict, allowed: Sequence[str], path: tuple[str, ...], origins: Origins,
                *, where: str) -> None:
    for k in mapping:
        if k in allowed:
            continue
        if where == "case" and k in KEYS_BY_NAME:
            msg = (f"{k!r} is a scenario-wide key and cannot be set per case "
                   f"(per-case keys: {', '.join(allowed)})")
        elif where == "fast" and k in KEYS_BY_NAME:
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
        if not _IDENT.fullmatch(name):
            raise _fail(f"case name {name!r} is not an identifier (expected letters, digits and "
                        "_, not starting with a digit)", p, origins)
        if over is None:
            value[name] = {}
        elif not isinstance(over, dict):
            raise _fail(f"expected a mapping of overrides for case {name!r}, found "
                        f"{describe_value(over)}", p, origins)
        _check_keys(value[name], CASE_KEYS, p, origins, where="case")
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
        _check_keys(fast, FAST_KEYS, ("fast",), origins, where="fast")
        if fast.get("cases") is not None:
            _check_case_map(fast["cases"], ("fast", "cases"), origins, known=case_names(raw))


def _section(model: type[Section], value: Any, name: str, origins: Origins,
             case: str | None = None) -> Any:
    try:
        return model.model_validate(value)
    except ValidationError as err:
        e = err.errors(include_url=False)[0]
        if e["type"] == "order":
            fields = [(name, f) for f in e["ctx"]["fields"]]
            raise locate(ScenarioError(e["msg"], key=dotted(blame(fields, origins))),
                          origins, case=case) from None
        raise locate(pydantic_error_to_scenario_error(err, key=name, model=model,
                                                                   data=value), origins,
                      case=case) from None


def _sweep_figure_kind(raw: dict) -> str | None:
    """The figure kind a ``sweep`` section will draw (None without one, or when the section is
    malformed: its own validation reports that)."""
    sweep = raw.get("sweep")
    if not isinstance(sweep, dict):
        return None
    chosen, kind = sweep.get("figure"), sweep.get("kind", "time")
    if chosen is not None:
        return chosen if isinstance(chosen, str) else None
    return SWEEP_FIGURE_DEFAULTS.get(kind) if isinstance(kind, str) else None


def _figure(value: Any, origins: Origins, sweep_kind: str | None) -> FigureConfig:
    """The ``figure`` section: the common keys, and the options of its kind (and, for a
    scenario with a sweep, of the sweep's figure kind), each validated by the model its kind
    declared (through the registry)."""
    if not isinstance(value, dict):
        raise _fail(f"expected a mapping, found {describe_value(value)}", ("figure",), origins)
    kind = value.get("kind", "time")
    if not isinstance(kind, str):
        raise _fail(f"expected a figure kind name, found {describe_value(kind)}",
                    ("figure", "kind"), origins)
    try:
        options_model = figure_kind(kind, sweep=False)
    except RegistryError as err:
        raise _fail(str(err), ("figure", "kind"), origins) from None
    try:
        sweep_model = figure_kind(sweep_kind, sweep=True) if sweep_kind else None
    except RegistryError:
        sweep_model = None  # sweep.figure is checked with the sweep section
    allowed = [*FIGURE_COMMON_KEYS, *options_model.model_fields,
               *(k for k in (sweep_model.model_fields if sweep_model else ())
                 if k not in options_model.model_fields)]
    value = dict(value)
    for k in list(value):
        if k in allowed:
            continue
        if value[k] is None:  # an option of another kind set to null: nothing to draw with it
            del value[k]
            continue
        takes = sorted(n for n, m in figure_kinds().items() if k in m.model_fields)
        whose = (f"; it is an option of {', '.join(takes)} figures (remove it, or set it to "
                 "null)" if takes else "")
        raise _fail(f"unknown key {k!r} for a {kind!r} figure{whose}{suggest(k, allowed)} "
                    f"(expected one of: {', '.join(allowed)})", ("figure", k), origins)
    # the limits the trace reader holds figure_json to, at the key the user wrote
    problem = figure_text_problem(value)
    if problem:
        raise _fail(problem[1], ("figure", *problem[0]), origins)
    common = {k: v for k, v in value.items() if k in FIGURE_COMMON_KEYS}
    options = _section(options_model, {k: v for k, v in value.items()
                                       if k in options_model.model_fields}, "figure", origins)
    extra = {}
    if sweep_model is not None:
        extra["sweep_options"] = _section(sweep_model, {k: v for k, v in value.items()
                                                        if k in sweep_model.model_fields},
                                          "figure", origins)
    return _section(FigureConfig, {**common, "options": options, **extra}, "figure", origins)


def _seed(value: Any, path: tuple[str, ...], origins: Origins, case: str | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_SEED:
        # the seed is stored as an int64 attribute of the trace file
        raise _fail(f"expected a non-negative integer <= 2**63 − 1 (MAX_SEED), found "
                    f"{describe_value(value)}", path, origins, case)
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
        raise locate(err, origins, case=case) from None


def _check_delay_fits(cfg: dict, slot: str, origins: Origins, case: str, fast: bool) -> None:
    """The delay must stay shorter than the run, else the loop never sees its own response."""
    block = cfg[slot]  # a delay block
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
    path = blame(candidates, origins) if candidates else (slot,)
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
        value = merged.get(spec.name, MISSING)
        if value is MISSING:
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
                    raise locate(err, origins, case=where) from None
            cfg[spec.name] = tuple(items)
    _check_timing(cfg, origins, where)
    for slot in ("delay", "output_delay"):
        _check_delay_fits(cfg, slot, origins, where, fast)
    return CaseConfig(name=name, **cfg)


def _check_timing(cfg: dict, origins: Origins, case: str | None) -> None:
    """Every block's parameters whose range depends on ``time.dt`` (a rate that must be a
    multiple of dt, a hold of at least dt), checked by the block (its ``check_timing`` hook)."""
    dt = cfg["time"].dt
    for spec in KEYS:
        if spec.kind == "block":
            blocks = [(spec.name, cfg.get(spec.name))]
        elif spec.kind == "blocks":
            blocks = [(f"{spec.name}.{i}", b) for i, b in enumerate(cfg.get(spec.name, ()))]
        else:
            continue
        for key, block in blocks:
            check = getattr(block, "check_timing", None)
            if check is None:
                continue
            try:
                check(dt)
            except ScenarioError as err:
                # the rule involves time.dt too: blame the parameter unless dt was set later
                located = err.located(key_prefix=key)
                param = tuple(located.key.split(".")) if located.key else (key,)
                raise locate(ScenarioError(located.message,
                                           key=dotted(blame([param, ("time", "dt")], origins))),
                             origins, case=case) from None


def _default_name(file: str) -> str:
    if file.startswith("<"):
        return "scenario"
    return Path(file).stem


def _build(raw: Any, origins: Origins, *, file: str, overrides: Sequence[str],
           fast: bool, check: Callable[[dict], None] | None = None) -> Scenario:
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
        raw = merge(raw, over, (), ("fast",), origins, origins)
    for text in overrides:
        raw = apply_override_at(raw, text, origins)
    _check_structure(raw, origins)  # --set may have broken what the file had right
    if check is not None:
        check(raw)

    # scenario-wide scalars
    name = raw.get("name")
    if name is None:
        name = _default_name(file)
        if not _NAME.fullmatch(name):
            raise _fail(f"the file name {name!r} is not a valid scenario name (letters, digits, "
                        "_ . + -); set `name:` explicitly", ("name",), origins)
    elif not isinstance(name, str) or not _NAME.fullmatch(name):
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
    figure = _figure(raw.get("figure", {}), origins, _sweep_figure_kind(raw))

    # the cases
    # defaults first, so that a case's `delay: {tau: 10}` merges over the default constant delay
    base = {k.name: copy.deepcopy(k.default) for k in KEYS
            if k.scope == "case" and isinstance(k.default, dict)}
    base.update({k: v for k, v in raw.items() if k in CASE_KEYS})
    base_origins = {p: o for p, o in origins.items() if not p or p[0] in CASE_KEYS}
    for slot in BLOCK_KEYS:
        if isinstance(base.get(slot), str):
            base[slot] = {"type": base[slot]}
    explicit = isinstance(raw.get("cases"), dict)
    case_overrides = raw["cases"] if explicit else {"main": {}}
    cases: dict[str, CaseConfig] = {}
    case_origins_by_name: dict[str, Origins] = {}
    for case_name, over in case_overrides.items():
        case_origins = dict(base_origins)
        merged = merge(base, over, (), ("cases", case_name), case_origins, origins)
        cases[case_name] = _build_case(case_name, merged, case_origins, fast=fast,
                                       explicit=explicit)
        case_origins_by_name[case_name] = case_origins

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
                    cases=cases, figure=figure, metrics=metrics,
                    overrides=tuple(str(o) for o in overrides), fast=bool(fast),
                    origins=case_origins_by_name)


def locate_in_case(scenario: Scenario, case: str, err: Exception) -> ScenarioError:
    """An error found when case ``case`` was built (a :class:`~delaycomp.errors.TopologyError`
    or :class:`~delaycomp.errors.DesignError`), as a :class:`ScenarioError` naming the file, the
    key path the user wrote and its line.

    The error's ``key`` attribute, when the builder set one, is the case's effective key path
    (``compensators.0.sample_time``, ``record.signals.2``); without one the error names the case.
    """
    key = getattr(err, "key", None)
    message = str(err)
    origins = scenario.origins.get(case)
    if not origins:  # a scenario built by hand: the case, at least
        return ScenarioError(f"case {case!r}: {message}", file=scenario.file,
                             key=f"cases.{case}" + (f".{key}" if key else ""))
    return locate(ScenarioError(message, key=key), origins, case=case)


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
    node = compose(text, file)
    lines: dict[tuple[str, ...], int] = {}
    try:
        raw = to_data(node, (), lines, file) if node is not None else None
    except RecursionError:
        raise ScenarioError("the YAML is nested too deeply", file=file) from None
    origins: Origins = {(): Origin("", None, file)}
    origins.update({p: Origin(dotted(p), ln, file) for p, ln in lines.items()})
    return _build(raw, origins, file=file, overrides=overrides, fast=fast)


def parse_mapping(mapping: Mapping[str, Any], *, overrides: Sequence[str] = (),
                  fast: bool = False) -> Scenario:
    """Validate a scenario given as a Python mapping, exactly as a file with the same content.

    The mapping is what a YAML file would hold, with python-control systems and numpy values
    allowed in it (:mod:`delaycomp.scenario.plain`): a ``TransferFunction`` or ``StateSpace``
    wherever a plant, controller or model goes, a number for a constant ``delay``. Errors are
    those of a file, with ``<dict>`` in place of the file and line.

    Parameters
    ----------
    mapping : mapping
        The scenario's top-level keys (not changed).
    overrides : sequence of str
        ``--set`` overrides ``key.path=value``, applied last, in order.
    fast : bool
        Merge the scenario's ``fast:`` overrides.

    Returns
    -------
    Scenario
        With ``file`` ``"<dict>"`` (default name ``"scenario"``).

    Raises
    ------
    ScenarioError
        The first problem found, with its key path.
    """
    if isinstance(overrides, str):
        overrides = (overrides,)
    discrete: list = []
    raw = plain_data(dict(mapping), (), discrete)
    origins: Origins = {p: Origin(dotted(p), None, DICT_FILE) for p in subpaths(raw)}
    # checked once `fast:` and --set are merged: a --set time.dt=… is checked too
    return _build(raw, origins, file=DICT_FILE, overrides=overrides, fast=fast,
                  check=lambda merged: check_discrete(merged, discrete, fast=fast, merged=True))


def load_scenario(source: str | Path | Mapping[str, Any], *, overrides: Sequence[str] = (),
                  fast: bool = False) -> Scenario:
    """Read and validate a scenario: a file, YAML text or a Python mapping.

    Parameters
    ----------
    source : str, path-like or mapping
        The YAML file (UTF-8); or YAML text (a string with a line break, or one starting with
        ``{``: :func:`parse_scenario`); or the scenario as a mapping, python-control systems
        and numpy values allowed (:func:`parse_mapping`).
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

    Examples
    --------
    >>> import control
    >>> from delaycomp.scenario import load_scenario
    >>> scenario = load_scenario({
    ...     "time": {"dt": 0.01, "t_end": 5.0},
    ...     "plant": control.tf([1.0], [1.0, 1.0]),
    ...     "controller": control.tf([2.0, 1.0], [1.0, 0.0]),
    ...     "delay": 0.2})
    >>> scenario.cases["main"].plant.spec()
    {'type': 'tf', 'num': [1.0], 'den': [1.0, 1.0], 'discretization': None, 'sample_time': None}
    >>> scenario.cases["main"].delay.constant_tau()
    0.2
    """
    if isinstance(source, Mapping):
        return parse_mapping(source, overrides=overrides, fast=fast)
    if isinstance(source, str) and ("\n" in source or source.lstrip().startswith("{")):
        return parse_scenario(source, overrides=overrides, fast=fast)
    if not isinstance(source, str | os.PathLike):
        raise ScenarioError("expected a scenario: a file path, YAML text or a mapping, found "
                            f"{describe_value(source)}")
    path = source
    file = str(path)
    if not file.strip():
        raise ScenarioError("expected a scenario: a file path, YAML text or a mapping, found "
                            "an empty string")
    if Path(path).is_dir():
        raise ScenarioError("cannot read the scenario: it is a folder; expected a scenario "
                            "(YAML) file", file=file)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text: {err.reason} at byte {err.start}",
                            file=file) from None
    except OSError as err:
        raise ScenarioError(f"cannot read the scenario: {err.strerror or err}", file=file) from None
    return parse_scenario(text, file=file, overrides=overrides, fast=fast)
