"""Property-based tests (hypothesis): mutants of the shipped configs are accepted or refused with a
message, never a traceback; and every mutant that ``validate`` accepts runs to a status.

A mutant is a shipped config (``configs/*.yaml`` as a mapping) with one to three mutations: a
value replaced by one of another type or an extreme number, a key deleted or added, a list item
duplicated, a block's ``type`` swapped for another registered block, a number set to a bound of
a declared range (read from the pydantic schemas of every block and section). Everything runs in
this process (CliRunner, the API), with a fixed seed (``derandomize``).

The default suite tries a small budget; ``make fuzz`` runs the ``fuzz``-marked test with
``DELAYCOMP_FUZZ_EXAMPLES`` mutants (default 1000).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from delaycomp import blocks  # noqa: F401  (registers the built-in blocks)
from delaycomp.api import simulate
from delaycomp.cli import app
from delaycomp.errors import DelaycompError
from delaycomp.registry import names
from delaycomp.scenario import Scenario, load_scenario, strict_yaml
from delaycomp.scenario import sections as scenario_sections
from delaycomp.scenario.ranges import MAX_AXIS_LIMIT, MAX_COEFFICIENT

ROOT = Path(__file__).resolve().parents[1]
# read (and mutants written) with the scenario reader's own YAML 1.2 resolution: 1.0e3 a number
CONFIGS = {p.stem: strict_yaml.to_data(strict_yaml.compose(p.read_text(encoding="utf-8"),
                                                           str(p)), (), {}, str(p))
           for p in sorted((ROOT / "configs").glob("*.yaml"))}

#: How many mutants the default suite tries through the whole chain and through
#: ``load_scenario`` alone (cheap), and ``make fuzz`` (overridable).
SUITE_EXAMPLES = 50
API_EXAMPLES = 300
FUZZ_EXAMPLES = int(os.environ.get("DELAYCOMP_FUZZ_EXAMPLES", "1000"))

#: The run phase caps each case at this many steps beyond its longest delay (a short horizon);
#: a mutant that needs more (a tiny dt) is only validated — resource limits are another test's.
RUN_STEPS = 200
MAX_RUN_STEPS = 20_000
ANALYSIS_POINTS = 200

STATUSES = {"ok", "diverged", "failed"}

# --------------------------------------------------------------------------------------------
# Values a mutation writes
# --------------------------------------------------------------------------------------------


def _schema_bounds() -> list[float]:
    """Every numeric bound (minimum, maximum, exclusive ones) declared in a block's or a
    section's schema, and the magnitude limits of :mod:`delaycomp.scenario.ranges`, with their
    nearest floats on either side."""
    models = [cls.Params for family in names().values() for cls in family.values()]
    models += [obj for obj in vars(scenario_sections).values()
               if isinstance(obj, type) and issubclass(obj, scenario_sections.Section)]
    found: set[float] = set()

    def walk(node) -> None:
        if isinstance(node, dict):
            for key in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
                v = node.get(key)
                if isinstance(v, int | float) and not isinstance(v, bool):
                    found.add(float(v))
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    for model in models:
        walk(model.model_json_schema())
    # bounds checked by validators, not written in the JSON schema
    found.update((MAX_COEFFICIENT, -MAX_COEFFICIENT, MAX_AXIS_LIMIT, -MAX_AXIS_LIMIT,
                  float(scenario_sections.MAX_STEPS)))
    values = set()
    for v in found:
        values.update((v, math.nextafter(v, math.inf), math.nextafter(v, -math.inf)))
    return sorted(values)


BOUNDS = _schema_bounds()

EXTREMES = [0, 0.0, -0.0, -1, -1.0, 1, 1e-300, 5e-324, -1e-6, 1e308, 1.7976931348623157e308,
            -1.7976931348623157e308, math.nan, math.inf, -math.inf, 2**63, -(2**63) - 1,
            10**30, 1e12, 1e13, 0.5]

ODD_STRINGS = ["", " ", "x", "1.5", "1e3", ".nan", "null", "true", "x\n", "main\n",
               "a" * 10_000, "ü∞τ", "tab:red", "-", "0x10", "[1, 2]", "{a: 1}", "é\u200b"]


def _leaf_values() -> st.SearchStrategy:
    return st.one_of(
        st.sampled_from(EXTREMES),
        st.sampled_from(ODD_STRINGS),
        st.sampled_from(BOUNDS),
        st.text(max_size=12),
        st.integers(-(10**20), 10**20),
        st.floats(allow_nan=True, allow_infinity=True),
        st.none(),
        st.booleans(),
        st.lists(st.one_of(st.floats(-1e3, 1e3), st.integers(-5, 5), st.none()), max_size=4),
        st.dictionaries(st.sampled_from(["type", "tau", "num", "x", "dt"]),
                        st.one_of(st.integers(-3, 3), st.text(max_size=4)), max_size=2),
    )


def _block_types() -> dict[str, list[str]]:
    """Block name → every registered block name of the families it belongs to."""
    out: dict[str, set[str]] = {}
    for family in names().values():
        for name in family:
            out.setdefault(name, set()).update(family)
    return {k: sorted(v - {k}) for k, v in out.items()}


BLOCK_TYPES = _block_types()
ALL_BLOCKS = sorted(BLOCK_TYPES)

# --------------------------------------------------------------------------------------------
# Mutations
# --------------------------------------------------------------------------------------------


def _paths(node, prefix=()):
    """Every key path in ``node`` (containers and leaves), the root excluded."""
    if isinstance(node, dict):
        items = list(node.items())
    elif isinstance(node, list):
        items = list(enumerate(node))
    else:
        return
    for k, v in items:
        yield (*prefix, k)
        yield from _paths(v, (*prefix, k))


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def _mutate(draw, doc: dict) -> str:
    """Apply one mutation to ``doc`` in place; return what it did (for the failure report)."""
    paths = list(_paths(doc))
    kind = draw(st.sampled_from(["replace", "replace", "number", "bound", "delete", "add",
                                 "rename", "duplicate", "swap_type"]))
    if kind == "number":
        nums = [p for p in paths if isinstance(_get(doc, p), int | float)
                and not isinstance(_get(doc, p), bool)]
        if nums:
            p = draw(st.sampled_from(nums))
            parent = _get(doc, p[:-1])
            factor = draw(st.sampled_from([0, -1, 1e-9, 1e-3, 0.5, 0.999, 1.001, 2, 10, 1e3, 1e9,
                                           1e300]))
            parent[p[-1]] = parent[p[-1]] * factor
            return f"scale {p} by {factor}"
        kind = "replace"
    if kind == "bound":
        nums = [p for p in paths if isinstance(_get(doc, p), int | float)
                and not isinstance(_get(doc, p), bool)]
        if nums:
            p = draw(st.sampled_from(nums))
            value = draw(st.sampled_from(BOUNDS))
            _get(doc, p[:-1])[p[-1]] = value
            return f"set {p} = {value!r}"
        kind = "replace"
    if kind == "delete":
        dict_keys = [p for p in paths if isinstance(_get(doc, p[:-1]), dict | list)]
        p = draw(st.sampled_from(dict_keys))
        del _get(doc, p[:-1])[p[-1]]
        return f"delete {p}"
    if kind == "add":
        dicts = [(), *(p for p in paths if isinstance(_get(doc, p), dict))]
        p = draw(st.sampled_from(dicts))
        key = draw(st.sampled_from(["unknown", "tau", "type", "dt", "cases", "extra_key",
                                    "name", "seed"]))
        value = draw(_leaf_values())
        _get(doc, p)[key] = value
        return f"add {(*p, key)} = {value!r}"
    if kind == "rename":
        keyed = [p for p in paths if isinstance(_get(doc, p[:-1]), dict)]
        p = draw(st.sampled_from(keyed))
        parent = _get(doc, p[:-1])
        key = draw(st.sampled_from(["x\n", "", "a b", "1", "main", "ü", "x" * 300, "_", "-"]))
        parent[key] = parent.pop(p[-1])
        return f"rename {p} to {key!r}"
    if kind == "duplicate":
        lists = [p for p in paths if isinstance(_get(doc, p), list) and _get(doc, p)]
        if lists:
            p = draw(st.sampled_from(lists))
            items = _get(doc, p)
            i = draw(st.integers(0, len(items) - 1))
            items.insert(i, copy.deepcopy(items[i]))
            return f"duplicate {p}[{i}]"
        kind = "replace"
    if kind == "swap_type":
        typed = [p for p in paths if p[-1] == "type" and isinstance(_get(doc, p), str)]
        if typed:
            p = draw(st.sampled_from(typed))
            same = BLOCK_TYPES.get(_get(doc, p), [])
            new = draw(st.sampled_from(same) if same and draw(st.booleans())
                       else st.sampled_from(ALL_BLOCKS))
            _get(doc, p[:-1])["type"] = new
            return f"swap {p} to {new!r}"
        kind = "replace"
    # replace: any node (leaf or container) by a value of another type or an extreme number
    p = draw(st.sampled_from(paths))
    value = draw(_leaf_values())
    _get(doc, p[:-1])[p[-1]] = value
    return f"replace {p} by {value!r}"


@st.composite
def mutants(draw) -> tuple[str, dict, list[str], bool]:
    """A shipped config's name, its mutated mapping, the mutations applied and whether to merge
    its ``fast:`` overrides."""
    name = draw(st.sampled_from(sorted(CONFIGS)))
    doc = copy.deepcopy(CONFIGS[name])
    # one mutation most often: a mutant with three is nearly always refused, and the run phase
    # needs accepted ones
    done = [draw(_mutate(doc)) for _ in range(draw(st.sampled_from([1, 1, 1, 2, 3])))]
    return name, doc, done, draw(st.booleans())


# --------------------------------------------------------------------------------------------
# The checks
# --------------------------------------------------------------------------------------------


def _hinf_signatures(scenario: Scenario) -> set[str]:
    """The H∞ design inputs of every case whose controller is ``hinf_mixsyn`` (plant and
    weights; not the time limit or the discretisation, which the design cache ignores)."""
    out = set()
    for case in scenario.cases.values():
        ctrl = case.controller.spec()
        if ctrl.get("type") != "hinf_mixsyn":
            continue
        design = {k: v for k, v in ctrl.items()
                  if k not in ("timeout", "discretization", "sample_time", "reduce_above")}
        out.add(json.dumps([case.plant.spec(), design], sort_keys=True, default=str))
    return out


#: The shipped configs' H∞ designs: the run phase builds a mutant only when its H∞ designs are
#: among these (one cold synthesis each, then cached); a mutant that asks for another H∞ design
#: (≈ 5 s to 120 s each) is validated without the build.
KNOWN_HINF = set().union(*(_hinf_signatures(load_scenario(ROOT / "configs" / f"{n}.yaml"))
                           for n in CONFIGS))


def _max_tau(case) -> float:
    tau = 0.0
    for block in (case.delay, case.output_delay):
        try:
            tau = max(tau, float(block.max_tau(case.time.t_end)))
        except NotImplementedError:
            tau = max(tau, case.time.t_end)
    return tau


def _short(scenario: Scenario) -> Scenario | None:
    """The scenario with each case cut to a short horizon (its longest delay plus
    :data:`RUN_STEPS` steps) and its loop analysis to :data:`ANALYSIS_POINTS` frequencies; None
    when a case would still need more than :data:`MAX_RUN_STEPS` steps."""
    cases = {}
    for name, case in scenario.cases.items():
        dt = case.time.dt
        steps = min(case.time.n_steps - 1, math.ceil(_max_tau(case) / dt) + RUN_STEPS)
        if steps > MAX_RUN_STEPS:
            return None
        t_end = max(steps, 1) * dt
        if t_end <= dt:
            t_end = case.time.t_end
        time = case.time.model_copy(update={"t_end": t_end})
        # the loop analysis too: a coarser frequency grid (its cost is per point)
        analysis = case.analysis.model_copy(
            update={"n_omega": min(case.analysis.n_omega, ANALYSIS_POINTS)})
        cases[name] = dataclasses.replace(case, time=time, analysis=analysis)
    return dataclasses.replace(scenario, cases=cases)


def _validate(runner: CliRunner, path: Path, cache: Path, *, build: bool, fast: bool):
    args = ["validate", str(path), "--build" if build else "--no-build", "--quiet"]
    if fast:
        args.append("--fast")
    res = runner.invoke(app, args, env={"DELAYCOMP_CACHE": str(cache)})
    # SystemExit is how typer ends a command with a status; anything else is a traceback
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    assert res.exit_code in (0, 2), res.output
    if res.exit_code == 2:
        assert res.stderr.strip(), "refused without a message"
        assert "Traceback" not in res.stderr
    return res.exit_code


def check_mutant(mutant, tmp: Path, cache: Path, stats: dict) -> None:
    """``validate`` exits 0 or 2 with a message; an accepted mutant loads through the API and
    runs (short horizon) to a status, raising nothing but a :class:`DelaycompError`."""
    source, doc, _done, fast = mutant
    path = tmp / f"{source}.yaml"
    path.write_text(yaml.dump(doc, Dumper=strict_yaml.Dumper, allow_unicode=True,
                                    sort_keys=False), encoding="utf-8")
    runner = CliRunner()
    stats["mutants"] += 1
    if _validate(runner, path, cache, build=False, fast=fast) != 0:
        stats["refused"] += 1
        return
    # the Python API on the same mapping: a scenario, or a documented error
    try:
        scenario = load_scenario(copy.deepcopy(doc), fast=fast)
    except DelaycompError:
        stats["refused_by_api"] += 1
        return
    if not _hinf_signatures(scenario) <= KNOWN_HINF:
        stats["new_hinf"] += 1
        return
    short = _short(scenario)
    if short is None:
        stats["too_long"] += 1
        return
    if _validate(runner, path, cache, build=True, fast=fast) != 0:
        stats["refused_by_build"] += 1
    try:
        result = simulate(short, cache_dir=str(cache), keep_going=True)
    except DelaycompError:
        stats["run_error"] += 1
        return
    assert {c.status for c in result.cases.values()} <= STATUSES
    stats["ran"] += 1


@pytest.fixture(scope="module")
def fuzz_dirs(tmp_path_factory):
    """A folder for the mutant files and a design cache shared by every mutant of the module
    (the shipped H∞ designs are synthesised once, on first use)."""
    return tmp_path_factory.mktemp("mutants"), tmp_path_factory.mktemp("fuzz_cache")


@pytest.fixture(scope="module")
def stats():
    counts = dict.fromkeys(["mutants", "refused", "refused_by_api", "new_hinf", "too_long",
                            "refused_by_build", "run_error", "ran"], 0)
    yield counts
    print(f"\nmutants: {json.dumps(counts)}")


_SETTINGS = {"derandomize": True, "database": None, "deadline": None,
             "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture]}


@settings(max_examples=SUITE_EXAMPLES, **_SETTINGS)
@given(mutant=mutants())
def test_mutants_are_refused_with_a_message_or_run_to_a_status(mutant, fuzz_dirs, stats):
    check_mutant(mutant, *fuzz_dirs, stats)


@settings(max_examples=API_EXAMPLES, **_SETTINGS)
@given(mutant=mutants())
def test_load_scenario_of_a_mutant_mapping_raises_only_documented_errors(mutant):
    _source, doc, _done, fast = mutant
    message = None
    try:
        scenario = load_scenario(doc, fast=fast)
    except DelaycompError as err:
        message = str(err)
    if message is None:
        assert isinstance(scenario, Scenario)
        assert scenario.cases
    else:
        assert message.strip(), "refused without a message"


@pytest.mark.fuzz
@settings(max_examples=FUZZ_EXAMPLES, **_SETTINGS)
@given(mutant=mutants())
def test_fuzz_many_mutants(mutant, fuzz_dirs, stats):
    check_mutant(mutant, *fuzz_dirs, stats)


# --------------------------------------------------------------------------------------------
# What the mutants found, each pinned as its exact input
# --------------------------------------------------------------------------------------------


def _mutated(source: str, path: tuple, value) -> dict:
    doc = copy.deepcopy(CONFIGS[source])
    _get(doc, path[:-1])[path[-1]] = value(_get(doc, path)) if callable(value) else value
    return doc


def test_found_a_subnormal_leading_numerator_coefficient_runs_without_a_warning(fuzz_dirs):
    # fig5_11 with plant.num.0 = -5e-324: scipy's tf2ss warned BadCoefficients (an error here)
    doc = _mutated("fig5_11", ("plant", "num", 0), -5e-324)
    short = _short(load_scenario(doc))
    assert short is not None
    result = simulate(short, cache_dir=str(fuzz_dirs[1]), keep_going=True)
    assert {c.status for c in result.cases.values()} <= {"ok", "diverged"}


@pytest.mark.parametrize(("factor", "status"), [(1e-9, "failed"), (1e9, None)])
def test_found_an_extreme_q_filter_time_constant_is_a_result_not_a_warning(fuzz_dirs, factor,
                                                                            status):
    # maps with a cdob's q_tau ×1e-9: Tustin's (I − A·Ts/2) singular, scipy's LinAlgWarning
    # (now a failed case naming the element); ×1e9: BadCoefficients from tf2ss (now realised)
    doc = _mutated("maps", ("cases", "cdob_t10", "compensators", 0, "q_tau"),
                   lambda v: v * factor)
    short = _short(load_scenario(doc))
    assert short is not None
    res = simulate(short, cache_dir=str(fuzz_dirs[1]), keep_going=True).cases["cdob_t10"]
    if status == "failed":
        assert res.status == "failed"
        assert "'cdob/q_filter': discretising by 'tustin' at 0.05 s is ill-conditioned" in \
            res.reason
    else:
        assert res.status in {"ok", "diverged"}


def test_found_a_q_filter_time_constant_of_1e8_s_validates_without_a_warning(tmp_path, fuzz_dirs):
    # fig5_5 with compensators.0.q_tau = 99999999.99999999 (a bound's neighbour): the DOB's
    # inner-loop margins took python-control's tf poles(), whose scipy normalize warned
    # BadCoefficients about the numerator (an error here); analysis.loop_poles now keeps it out
    doc = _mutated("fig5_5", ("compensators", 0, "q_tau"), 99999999.99999999)
    path = tmp_path / "fig5_5.yaml"
    path.write_text(yaml.dump(doc, Dumper=strict_yaml.Dumper, allow_unicode=True,
                              sort_keys=False), encoding="utf-8")
    assert _validate(CliRunner(), path, fuzz_dirs[1], build=True, fast=False) == 0
