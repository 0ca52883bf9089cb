"""Scenario loading: the broken-input corpus, good files, merge rules, ``--set``, ``fast``, YAML
safety, the resolved-YAML round trip and the generated docs."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pydantic
import pytest
import yaml

from delaycomp import registry
from delaycomp.blocks.base import Compensator, Params
from delaycomp.errors import ScenarioError
from delaycomp.scenario import (
    KEYS,
    STANDARD_SIGNALS,
    apply_override,
    load_scenario,
    parse_scenario,
)

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
BAD = sorted((DATA / "bad").glob("*.yaml"))
GOOD = sorted((DATA / "good").glob("*.yaml"))
DOCS = ROOT / "docs" / "scenarios.md"

#: bad file stem → (key path, line, further message fragments). Every file in tests/data/bad/ has
#: exactly one entry; the error must carry exactly this key and line.
EXPECTED: dict[str, tuple[str | None, int | None, list[str]]] = {
    "analysis_omega_order": ("analysis.omega_min", 5, ["must be smaller than omega_max"]),
    "block_not_a_mapping": ("plant", 2, ["expected an lti block", "found [1, 2, 3]"]),
    "block_without_type": ("plant", 2, ["needs a 'type' key", "tf"]),
    "case_bad_value_dt_zero": ("cases.coarse.time.dt", 7, ["expected a value > 0", "found 0"]),
    "case_delay_longer_than_run": ("cases.tau10.delay.tau", 8,
                                   ["reaches 10 s", "t_end = 10 s", "expected a delay < t_end"]),
    "case_name_not_identifier": ("cases.tau 10", 5, ["not an identifier"]),
    "case_output_delay_schedule_longer_than_run": ("cases.varying.output_delay.values", 10,
                                                   ["output delay", "reaches 11 s"]),
    "case_replaces_block_type_missing_param": ("cases.varying.delay.amplitude", 8,
                                               ["required key 'amplitude' is missing"]),
    "case_sets_scenario_wide_key": ("cases.nominal.figure", 6,
                                    ["scenario-wide key", "cannot be set per case"]),
    "case_unknown_key_dleay": ("cases.delayed.dleay", 7, ["did you mean 'delay'?"]),
    "cases_empty": ("cases", 4, ["at least one case"]),
    "cases_not_a_mapping": ("cases", 4, ["expected a mapping", "found ['a', 'b']"]),
    "compensator_unknown": ("compensators.0.type", 5, ["unknown compensator block 'dobb'", "did you mean 'dob'"]),
    "delay_longer_than_run": ("delay.tau", 6, ["reaches 12 s", "t_end = 10 s"]),
    "delay_negative_tau": ("delay.tau", 4, ["expected a value >= 0", "found -0.5"]),
    "delay_null": ("delay", 4, ["cannot be null", "{type: constant, tau: 0}"]),
    "dt_not_less_than_t_end": ("time.dt", 2, ["dt (10.0 s) must be smaller than t_end (5.0 s)"]),
    "duplicate_case_name": ("cases.a", 7, ["duplicate key 'a'", "first at line 5"]),
    "duplicate_key": ("delay", 5, ["duplicate key 'delay'", "first at line 4"]),
    "empty_file": (None, None, ["empty", "expected a mapping"]),
    "fast_unknown_case": ("fast.cases.tau01", 6, ["did you mean 'tau0_1'?"]),
    "fast_unknown_key": ("fast.tme", 5, ["did you mean 'time'?"]),
    "figure_bad_color": ("figure.colors.main", 5, ["not a matplotlib colour", "found 'gren'"]),
    "figure_colors_unknown_case": ("figure.colors.tau_10", 7, ["did you mean 'tau10'?"]),
    "figure_kind_nyquits": ("figure.kind", 5, ["did you mean 'nyquist'?", "found 'nyquits'"]),
    "missing_plant": ("plant", None, ["required key 'plant' is missing", "lti block"]),
    "missing_time": ("time", None, ["required key 'time' is missing", "t_end"]),
    "name_with_path_separator": ("name", 1, ["found '../../etc'"]),
    "non_string_key": ("cases", 5, ["must be a string", "found 1"]),
    "poly_den_all_zeros": ("plant.den", 5, ["all zeros", "[0, 0]"]),
    "poly_missing_den": ("plant.den", 2, ["required key 'den' is missing"]),
    "poly_non_finite": ("controller.num", 5, ["finite", "inf"]),
    "poly_num_empty": ("plant.num", 4, ["empty", "at least one coefficient"]),
    "poly_num_string": ("plant.num", 4, ["list of coefficients", "'s+1'"]),
    "record_every_zero": ("record.every", 4, ["expected a value >= 1", "found 0"]),
    "record_unknown_signal_ymeas": ("record.signals.1", 7, ["did you mean 'y_meas'?"]),
    "run_too_many_steps": ("time.dt", 2, ["1e+11 steps", "expected at most 1e+08"]),
    "saturation_lower_above_upper": ("saturation", 4, ["lower (1.0) must be below upper"]),
    "seed_float": ("cases.b.seed", 6, ["non-negative integer", "found 1.5"]),
    "seed_negative": ("seed", 2, ["non-negative integer", "found -3"]),
    "sum_term_unknown_type_stpe": ("reference.terms.0.type", 7, ["did you mean 'step'?"]),
    "tag_binary": ("description", 4, ["!!binary", "not allowed"]),
    "tag_custom": ("delay", 4, ["!delay", "not allowed"]),
    "tag_omap": ("cases", 4, ["!!omap", "not allowed"]),
    "tag_on_key": (None, 4, ["!!python/object/apply:os.system", "not allowed"]),
    "tag_python_name": ("controller", 3, ["!!python/name:os.system", "not allowed"]),
    "tag_python_object_apply_os_system": ("description", 4,
                                          ["!!python/object/apply:os.system", "not allowed"]),
    "tag_set": ("record.signals", 5, ["!!set", "not allowed"]),
    "tf_improper": ("plant", 2, ["improper"]),
    "top_level_list": (None, 1, ["expected a mapping", "found a list"]),
    "top_level_scalar": (None, 1, ["expected a mapping", "'just a string'"]),
    "unknown_block_param_tua": ("delay.tua", 6, ["unknown key 'tua'", "did you mean 'tau'?"]),
    "unknown_block_type_tf2": ("plant.type", 3, ["unknown lti block 'tf2'",
                                                 "did you mean 'tf'?"]),
    "unknown_noise_type_gausian": ("noise.type", 4, ["did you mean 'gaussian'?"]),
    "unknown_reference_case": ("metrics.reference_case", 5, ["did you mean 'no_delay'?"]),
    "unknown_time_key_tend": ("time.tend", 3, ["unknown key 'tend'", "did you mean 't_end'?"]),
    "unknown_top_level_key_contoller": ("contoller", 3, ["did you mean 'controller'?"]),
    "wrong_type_dt_string": ("time.dt", 2, ["expected a number (s)", "found 'fast'"]),
    "wrong_type_t_end_bool": ("time.t_end", 3, ["expected a number (s)", "found true"]),
    "wrong_value_dt_negative": ("time.dt", 2, ["expected a value > 0", "found -1"]),
    "yaml_alias": (None, 5, ["aliases", "not supported"]),
    "yaml_merge_key": ("cases.a", 6, ["merge keys", "not supported"]),
    "yaml_multiple_documents": (None, 4, ["YAML syntax error", "single document"]),
    "yaml_syntax_bad_indentation": (None, 3, ["YAML syntax error", "column"]),
    "yaml_syntax_unclosed_flow": (None, 2, ["YAML syntax error", "column"]),
}

SMALL = """\
time: {dt: 0.01, t_end: 10}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [1], den: [1]}
"""


def _error(text: str, **kw) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, file="x.yaml", **kw)
    return info.value


# ---------------------------------------------------------------------------------------------
# the broken-input corpus
# ---------------------------------------------------------------------------------------------

def test_every_bad_file_has_its_expectations():
    assert {p.stem for p in BAD} == set(EXPECTED)


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_file_gives_one_located_error(path):
    key, line, fragments = EXPECTED[path.stem]
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    text = str(err)
    assert err.file == str(path), text
    assert (err.key, err.line) == (key, line), text
    # the one-line message leads with file:line: key:
    where = str(path) + (f":{line}" if line is not None else "") + (f": {key}" if key else "")
    assert text.startswith(where + ": "), text
    for fragment in fragments:
        assert fragment in text, text
    assert "Traceback" not in text
    assert "pydantic" not in text.lower()


# ---------------------------------------------------------------------------------------------
# good files
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("fast", [False, True])
@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_good_file_loads_and_round_trips(path, fast):
    sc = load_scenario(path, fast=fast)
    assert sc.cases
    again = parse_scenario(sc.resolved_yaml())
    assert again == sc
    assert again.resolved_yaml() == sc.resolved_yaml()


def test_minimal_file_takes_every_default():
    sc = load_scenario(DATA / "good" / "minimal.yaml")
    assert sc.name == "minimal"
    assert sc.description == ""
    assert sc.seed == 0
    assert list(sc.cases) == ["main"]
    c = sc.cases["main"]
    assert c.reference.spec() == {"type": "step", "amplitude": 1.0, "t0": 0.0, "offset": 0.0}
    assert c.delay.spec() == {"type": "constant", "tau": 0.0}
    assert c.output_delay.spec() == {"type": "constant", "tau": 0.0}
    assert (c.disturbance, c.output_disturbance, c.noise, c.saturation) == (None,) * 4
    assert c.compensators == ()
    assert c.record.signals == STANDARD_SIGNALS
    assert c.record.every == 1
    assert c.divergence.bound == 1e6
    assert (c.analysis.margins, c.analysis.omega_min, c.analysis.omega_max,
            c.analysis.n_omega) == (True, 1e-4, 1e4, 2000)
    assert sc.metrics.reference_case is None
    assert sc.metrics.band == 0.02
    assert sc.figure.kind == "time"
    assert sc.figure.options.signals == ("y",)  # the time kind's own option
    assert c.time.n_steps == 501  # t = 0, 0.01, ..., 5.00


def test_n_steps_survives_round_off():
    sc = parse_scenario("time: {dt: 0.01, t_end: 30}\n" + SMALL.split("\n", 1)[1])
    assert sc.cases["main"].time.n_steps == 3001


def test_every_key_file_sets_every_key():
    sc = load_scenario(DATA / "good" / "every_key.yaml")
    written = yaml.safe_load((DATA / "good" / "every_key.yaml").read_text())
    assert set(written) == {k.name for k in KEYS}
    assert list(sc.cases) == ["nominal", "noisy"]
    assert sc.cases["nominal"].noise is None
    assert sc.cases["noisy"].noise.registry_name == "gaussian"
    assert sc.cases["noisy"].seed == 8
    assert sc.cases["nominal"].seed == 7
    assert sc.cases["nominal"].saturation.params.upper == 5.0
    assert sc.figure.colors == {"nominal": "#1f77b4", "noisy": "tab:orange"}


def test_yaml_12_scalars_and_shorthand():
    sc = load_scenario(DATA / "good" / "shorthand_and_yaml12.yaml")
    assert list(sc.cases) == ["no", "on", "yes"]  # strings in YAML 1.2, not booleans
    assert sc.description == "2020-01-01"  # not a date
    c = sc.cases["no"]
    assert c.divergence.bound == 1e6
    assert c.time.dt == 0.01
    assert c.plant.registry_name == "tower_trainer_60"
    assert sc.cases["on"].reference.params.amplitude == 2.0
    assert sc.cases["yes"].reference.registry_name == "sine"


# ---------------------------------------------------------------------------------------------
# merge rules
# ---------------------------------------------------------------------------------------------

def test_case_params_merge_over_the_top_level_block():
    sc = parse_scenario(SMALL + "delay: {type: constant, tau: 0.5}\n"
                        "cases: {a: {}, b: {delay: {tau: 2}}}\n")
    assert sc.cases["a"].delay.params.tau == 0.5
    assert sc.cases["b"].delay.params.tau == 2.0


def test_case_merges_over_the_default_when_the_top_level_has_no_block():
    sc = parse_scenario(SMALL + "cases: {tau10: {delay: {tau: 5}}, ref: {reference: {t0: 1}}}\n")
    assert sc.cases["tau10"].delay.spec() == {"type": "constant", "tau": 5.0}
    assert sc.cases["ref"].reference.params.t0 == 1.0


def test_a_changed_type_replaces_the_block_whole():
    sc = parse_scenario(SMALL + "delay: {type: constant, tau: 0.5}\n"
                        "cases:\n"
                        "  v: {delay: {type: sinusoidal, mean: 2, amplitude: 1, period: 4}}\n")
    assert sc.cases["v"].delay.spec() == {"type": "sinusoidal", "mean": 2.0, "amplitude": 1.0,
                                          "period": 4.0, "phase": 0.0}


def test_a_same_type_override_merges_and_shorthand_counts_as_type():
    sc = parse_scenario(SMALL + "reference: {type: step, amplitude: 3}\n"
                        "cases: {same: {reference: step}, other: {reference: sine}}\n")
    assert sc.cases["same"].reference.params.amplitude == 3.0
    assert sc.cases["other"].reference.spec()["type"] == "sine"
    assert sc.cases["other"].reference.params.amplitude == 1.0  # replaced, not merged


def test_null_turns_an_optional_key_off():
    sc = parse_scenario(SMALL + "noise: {type: gaussian, std: 0.01}\n"
                        "disturbance: {type: step, amplitude: 0.1}\n"
                        "cases: {quiet: {noise: null, disturbance: null}, noisy: {}}\n")
    assert sc.cases["quiet"].noise is None
    assert sc.cases["quiet"].disturbance is None
    assert sc.cases["noisy"].noise.params.std == 0.01


def test_sections_merge_deeply_and_lists_are_replaced():
    sc = parse_scenario(SMALL + "record: {signals: [y, u], every: 5}\n"
                        "cases: {a: {record: {every: 2}}, b: {record: {signals: [r]}},"
                        " c: {time: {t_end: 3}}}\n")
    assert sc.cases["a"].record.signals == ("y", "u")
    assert sc.cases["a"].record.every == 2
    assert sc.cases["b"].record.signals == ("r",)
    assert sc.cases["b"].record.every == 5
    assert sc.cases["c"].time.t_end == 3.0
    assert sc.cases["c"].time.dt == 0.01


def test_cases_keep_file_order_and_raw_is_the_merged_mapping():
    sc = parse_scenario(SMALL + "cases: {zeta: {}, alpha: {}, mid: {}}\n")
    assert list(sc.cases) == ["zeta", "alpha", "mid"]
    assert sc.raw["time"] == {"dt": 0.01, "t_end": 10}
    assert list(sc.raw["cases"]) == ["zeta", "alpha", "mid"]


def test_case_errors_name_the_case_key_top_level_errors_the_top_key():
    from_case = _error(SMALL + "cases:\n  a: {}\n  b:\n    delay: {tau: -1}\n")
    assert (from_case.key, from_case.line) == ("cases.b.delay.tau", 7)
    top = _error(SMALL + "delay: {type: constant, tau: -1}\ncases: {a: {}, b: {}}\n")
    assert (top.key, top.line) == ("delay.tau", 4)
    assert "(in case 'a')" in top.message


def test_a_relation_blames_the_key_the_case_changed():
    err = _error(SMALL + "cases:\n  a:\n    time: {dt: 20}\n")
    assert (err.key, err.line) == ("cases.a.time.dt", 6)
    err = _error(SMALL + "cases:\n  a:\n    time: {t_end: 0.001}\n")
    assert (err.key, err.line) == ("cases.a.time.t_end", 6)


def test_the_delay_check_uses_the_case_time():
    err = _error(SMALL + "delay: {type: constant, tau: 2}\ncases: {long: {}, short: "
                 "{time: {t_end: 1}}}\n")
    assert err.key == "delay.tau"
    assert "(in case 'short')" in err.message


# ---------------------------------------------------------------------------------------------
# fast mode
# ---------------------------------------------------------------------------------------------

FAST = SMALL + """\
delay: {type: constant, tau: 0}
fast:
  time: {t_end: 4}
  cases:
    tau2: {delay: {tau: 1}}
cases:
  no_delay: {}
  tau2: {delay: {tau: 2}}
"""


def test_fast_applies_only_with_fast_true():
    normal = parse_scenario(FAST)
    fast = parse_scenario(FAST, fast=True)
    assert [c.time.t_end for c in normal.cases.values()] == [10.0, 10.0]
    assert [c.time.t_end for c in fast.cases.values()] == [4.0, 4.0]
    assert normal.cases["tau2"].delay.params.tau == 2.0
    assert fast.cases["tau2"].delay.params.tau == 1.0
    assert "fast" in normal.raw
    assert "fast" not in fast.raw


def test_a_fast_only_problem_shows_only_in_fast_mode():
    text = SMALL + "delay: {type: constant, tau: 5}\nfast: {time: {t_end: 3}}\n"
    parse_scenario(text)
    err = _error(text, fast=True)
    assert err.key == "delay.tau"
    assert "fast mode" in err.message


def test_fast_keys_are_checked_even_without_fast():
    err = _error(SMALL + "fast: {time: {t_ned: 3}}\n", fast=True)
    assert err.key == "fast.time.t_ned"
    assert "did you mean 't_end'?" in err.message
    err = _error(SMALL + "fast: {name: other}\n")
    assert err.key == "fast.name"


# ---------------------------------------------------------------------------------------------
# --set
# ---------------------------------------------------------------------------------------------

def test_set_reaches_the_top_level_and_one_case():
    sc = parse_scenario(FAST, overrides=["time.t_end=50", "cases.tau2.delay.tau=5"])
    assert [c.time.t_end for c in sc.cases.values()] == [50.0, 50.0]
    assert sc.cases["tau2"].delay.params.tau == 5.0
    assert sc.cases["no_delay"].delay.params.tau == 0.0


def test_set_wins_over_fast_and_later_sets_win():
    sc = parse_scenario(FAST, fast=True, overrides=["time.t_end=7", "time.t_end=8"])
    assert sc.cases["no_delay"].time.t_end == 8.0


def test_set_values_are_yaml_and_merge_by_the_case_rules():
    sc = parse_scenario(SMALL + "noise: {type: gaussian}\n", overrides=[
        "disturbance={type: step, amplitude: 0.1}", "noise=", "delay={type: sinusoidal, "
        "mean: 1, amplitude: 0.5, period: 3}", "record.signals=[y, u]", "description=a b"])
    c = sc.cases["main"]
    assert c.disturbance.params.amplitude == 0.1
    assert c.noise is None
    assert c.delay.registry_name == "sinusoidal"
    assert c.record.signals == ("y", "u")
    assert sc.description == "a b"


def test_set_can_address_the_implicit_main_case():
    sc = parse_scenario(SMALL, overrides=["cases.main.delay.tau=0.5"])
    assert sc.cases["main"].delay.params.tau == 0.5


def test_an_invalid_set_value_is_reported_at_set():
    err = _error(SMALL, overrides=["time.dtt=0.1"])
    assert (err.file, err.key, err.line) == ("--set", "time.dtt", None)
    assert "did you mean 'dt'?" in err.message
    err = _error(SMALL + "cases: {a: {}}\n", overrides=["cases.a.delay.tau=20"])
    assert (err.file, err.key) == ("--set", "cases.a.delay.tau")


@pytest.mark.parametrize(("override", "fragment"), [
    ("time.t_end", "expected key.path=value"),
    ("=5", "key path"),
    ("time..dt=1", "key path"),
    ("time.dt-x=1", "key path"),
    ("delay.tau=[1, 2", "YAML syntax error"),
    ("delay.tau=!!python/object/apply:os.system [ls]", "not allowed"),
    ("delay.tau=*alias", "aliases"),
    ("fast.time.t_end=1", "cannot change 'fast'"),
    ("cases.tua2.delay.tau=1", "did you mean 'tau2'?"),
    ("time.dt.x=1", "not a mapping"),
])
def test_bad_set_is_one_error_naming_the_override(override, fragment):
    err = _error(FAST, overrides=[override])
    assert err.file == "--set"
    assert err.line is None
    assert fragment in err.message
    assert str(err).startswith("--set")
    if override.startswith(("time.t_end", "=5")):
        assert repr(override) in err.message


def test_apply_override_updates_the_mapping_in_place():
    raw = {"time": {"dt": 0.01}, "cases": {"tau10": {"delay": {"tau": 10}}}}
    out = apply_override(raw, "cases.tau10.delay.tau=5")
    assert out is raw
    assert raw["cases"]["tau10"]["delay"] == {"tau": 5}
    apply_override(raw, "time.t_end=3")
    assert raw["time"] == {"dt": 0.01, "t_end": 3}
    with pytest.raises(ScenarioError, match=r"expected key\.path=value"):
        apply_override(raw, "nonsense")


# ---------------------------------------------------------------------------------------------
# YAML safety
# ---------------------------------------------------------------------------------------------

def _tagged(marker: Path) -> list[str]:
    return [
        SMALL + f'description: !!python/object/apply:os.system ["touch {marker}"]\n',
        SMALL + f'? !!python/object/apply:os.system ["touch {marker}"]\n: 1\n',
        SMALL + f"noise: !!python/object/new:pathlib.Path [{marker}]\n",
        SMALL + f'cases: {{a: {{description: !!python/object/apply:subprocess.call [["touch", '
                f'"{marker}"]]}}}}\n',
    ]


def test_a_yaml_tag_never_runs(tmp_path):
    marker = tmp_path / "pwned"
    for text in _tagged(marker):
        with pytest.raises(ScenarioError, match="not allowed"):
            parse_scenario(text)
    with pytest.raises(ScenarioError, match="not allowed"):
        parse_scenario(SMALL, overrides=[f'description=!!python/object/apply:os.system '
                                         f'["touch {marker}"]'])
    assert not marker.exists()


def test_the_loader_refuses_construction_even_through_yaml_load(tmp_path):
    # defence in depth: the loader class has no constructors at all
    from delaycomp.scenario.strict_yaml import Loader

    marker = tmp_path / "pwned"
    with pytest.raises(yaml.YAMLError):
        yaml.load(f'!!python/object/apply:os.system ["touch {marker}"]', Loader=Loader)
    assert not marker.exists()


def test_plain_core_tags_restate_plain_data():
    sc = parse_scenario(SMALL + "description: !!str 12\nseed: !!int 3\n")
    assert sc.description == "12"
    assert sc.seed == 3


def test_unreadable_files_are_scenario_errors(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match="cannot read") as info:
        load_scenario(missing)
    assert info.value.file == str(missing)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"description: caf\xe9\n")
    with pytest.raises(ScenarioError, match="UTF-8"):
        load_scenario(latin)
    with pytest.raises(ScenarioError, match="nested too deeply"):
        parse_scenario("a: " + "[" * 5000 + "]" * 5000)


# ---------------------------------------------------------------------------------------------
# the objects
# ---------------------------------------------------------------------------------------------

def test_scenario_and_cases_are_frozen():
    sc = parse_scenario(SMALL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.name = "x"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.cases["main"].seed = 3  # type: ignore[misc]
    with pytest.raises(pydantic.ValidationError):
        sc.cases["main"].time.dt = 1.0  # type: ignore[misc]


def test_equality_ignores_where_the_scenario_came_from():
    a = parse_scenario(SMALL + "name: same\n", file="a.yaml")
    b = parse_scenario(SMALL + "name: same\n", file="b.yaml")
    assert a == b
    assert a.file != b.file
    assert parse_scenario(SMALL + "name: same\nseed: 1\n") != a


def test_resolved_yaml_spells_out_every_case_and_is_plain():
    sc = parse_scenario(FAST, overrides=["cases.tau2.delay.tau=3"])
    text = sc.resolved_yaml()
    doc = yaml.safe_load(text)
    assert list(doc["cases"]) == ["no_delay", "tau2"]
    per_case = [k.name for k in KEYS if k.scope == "case"]
    assert all(list(c) == per_case for c in doc["cases"].values())
    assert doc["cases"]["tau2"]["delay"] == {"type": "constant", "tau": 3.0}
    assert "!" not in text
    assert "&" not in text
    assert "*" not in text
    assert parse_scenario(text) == sc


def test_resolved_yaml_quotes_strings_that_look_like_numbers():
    sc = parse_scenario(SMALL + "description: '1e6'\nname: '1e3'\n")
    again = parse_scenario(sc.resolved_yaml())
    assert again.description == "1e6"
    assert again.name == "1e3"


def test_standard_signals_match_the_loop():
    from delaycomp.loop import STANDARD_RECORD

    assert set(STANDARD_SIGNALS) == {"t", *STANDARD_RECORD}


class _GainParams(Params):
    gain: float = pydantic.Field(1.0, gt=0, description="test gain")


class _TestCompensator(Compensator):
    summary = "test-only compensator"
    slot = "feedback"
    Params = _GainParams


@pytest.fixture
def test_compensator():
    # registered only for the test: the registry (and so docs/scenarios.md) stays as shipped
    registry.register("test_gain", kind="compensator")(_TestCompensator)
    yield _TestCompensator
    registry.unregister("test_gain", kind="compensator")


def test_compensators_are_built_in_order(test_compensator):
    sc = parse_scenario(SMALL + "compensators: [test_gain, {type: test_gain, gain: 2}]\n"
                        "cases: {none: {compensators: null}, both: {}}\n")
    assert sc.cases["none"].compensators == ()
    assert [c.params.gain for c in sc.cases["both"].compensators] == [1.0, 2.0]
    err = _error(SMALL + "compensators:\n  - {type: test_gain, gain: -1}\n")
    assert (err.key, err.line) == ("compensators.0.gain", 5)
    assert parse_scenario(sc.resolved_yaml()) == sc


# ---------------------------------------------------------------------------------------------
# the schema and its docs
# ---------------------------------------------------------------------------------------------

def test_the_schema_is_documented():
    for key in KEYS:
        assert key.description
        if key.model is not None:
            for name, field in key.model.model_fields.items():
                assert field.description, f"{key.name}.{name} has no description"


def test_committed_docs_match_the_generator():
    from delaycomp.scenario.docs import render_scenarios_md

    if not DOCS.exists():
        pytest.skip("docs/scenarios.md is absent; generate it with "
                    "`python -m delaycomp.scenario.docs > docs/scenarios.md`")
    assert DOCS.read_text(encoding="utf-8") == render_scenarios_md(), (
        "docs/scenarios.md is stale: run `python -m delaycomp.scenario.docs > docs/scenarios.md`")


def test_docs_cover_keys_blocks_merge_rules_and_the_loop():
    from delaycomp.scenario.docs import render_scenarios_md

    text = render_scenarios_md()
    for key in KEYS:
        assert f"| `{key.name}` |" in text
    for kind, table in registry.names().items():
        assert f"### Family `{kind}`" in text
        for name in table:
            assert f"#### `type: {name}`" in text
    for fragment in ("## The loop", "plant_input", "feedback", "input delay tau_i",
                     "output delay tau_o", "y_meas", "replaced whole", "--set", "rad/s",
                     "does not state the units"):
        assert fragment in text


def test_a_figure_takes_the_options_of_its_kind_and_of_its_sweeps_kind():
    # each kind owns its options: view_radius is a Nyquist option, not a time one ...
    err = _error(SMALL + "figure: {kind: time, view_radius: 2}\n")
    assert (err.key, err.line) == ("figure.view_radius", 4)
    assert "option of nyquist, nyquist_overlay figures" in err.message
    # ... unless the scenario's frequency sweep draws a Nyquist overlay from the same section
    text = SMALL + "figure: {kind: time, view_radius: 2}\nsweep: {kind: frequency, n: 2}\n"
    sc = parse_scenario(text)
    assert sc.figure.to_json()["view_radius"] == 2
    assert sc.figure.to_json()["signals"] == ["y"]  # the time figure's own default
    assert parse_scenario(sc.resolved_yaml()) == sc
    # an option of another kind set to null is nothing to draw with: changing the kind by
    # --set works when the old kind's option is cleared
    sc = parse_scenario(SMALL + "figure: {kind: time, signals: [y]}\n",
                        overrides=["figure.kind=bode", "figure.signals="])
    assert sc.figure.kind == "bode"
    assert "signals" not in sc.figure.to_json()
    err = _error(SMALL + "figure: {kind: time, signals: [y]}\n", overrides=["figure.kind=bode"])
    assert err.key == "figure.signals"
    assert "remove it, or set it to null" in err.message
