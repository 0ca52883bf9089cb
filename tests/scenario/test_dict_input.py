"""A scenario given as a Python mapping: the same validation and errors as a file, with
python-control systems, numpy values and a float delay accepted in it."""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest

from delaycomp import simulate
from delaycomp.errors import ScenarioError
from delaycomp.scenario import load_scenario, parse_mapping, parse_scenario
from delaycomp.scenario.plain import plain_data
from delaycomp.scenario.strict_yaml import compose, to_data

DATA = Path(__file__).resolve().parents[1] / "data"
BAD = sorted((DATA / "bad").glob("*.yaml"))
GOOD = sorted((DATA / "good").glob("*.yaml"))


def _as_mapping(path: Path):
    """The file's plain data, read by the scenario reader itself (None when the mistake is in
    the YAML, which a mapping cannot make: syntax, tags, aliases, duplicate keys, no mapping)."""
    text = path.read_text(encoding="utf-8")
    try:
        node = compose(text, str(path))
        raw = to_data(node, (), {}, str(path)) if node is not None else None
    except ScenarioError:
        return None
    return raw if isinstance(raw, dict) else None


BAD_MAPPINGS = [p for p in BAD if _as_mapping(p) is not None]


def test_most_of_the_bad_corpus_is_a_mapping_mistake():
    # the comparison below must cover a real share of the corpus, not a handful of files
    assert len(BAD_MAPPINGS) >= 40


@pytest.mark.parametrize("path", BAD_MAPPINGS, ids=[p.stem for p in BAD_MAPPINGS])
def test_a_mistake_gives_the_same_error_from_a_dict_as_from_the_file(path):
    with pytest.raises(ScenarioError) as from_file:
        load_scenario(path)
    with pytest.raises(ScenarioError) as from_dict:
        load_scenario(_as_mapping(path))
    f, d = from_file.value, from_dict.value
    assert type(d) is type(f)
    assert (d.key, d.message) == (f.key, f.message), (str(f), str(d))
    assert (d.file, d.line) == ("<dict>", None)
    assert str(d) == "<dict>" + (f": {f.key}" if f.key else "") + f": {f.message}"


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_a_good_file_and_its_mapping_give_equal_scenarios(path):
    raw = _as_mapping(path)
    raw.setdefault("name", path.stem)  # a file's default name is its stem
    for fast in (False, True):
        assert load_scenario(raw, fast=fast) == load_scenario(path, fast=fast)


def test_the_mapping_is_not_changed():
    raw = {"time": {"dt": 0.01, "t_end": 1.0}, "plant": control.tf([1], [1, 1]),
           "controller": {"type": "tf", "num": [1], "den": [1]},
           "fast": {"time": {"t_end": 0.5}}}
    before = repr(raw)
    parse_mapping(raw, fast=True, overrides=["time.t_end=0.8"])
    assert repr(raw) == before


def test_yaml_text_and_path_strings_are_told_apart(tmp_path):
    text = ("time: {dt: 0.01, t_end: 1}\nplant: {type: tf, num: [1], den: [1, 1]}\n"
            "controller: {type: tf, num: [1], den: [1]}\n")
    path = tmp_path / "small.yaml"
    path.write_text(text, encoding="utf-8")
    assert load_scenario(text).file == "<string>"
    assert load_scenario(str(path)).file == str(path)
    assert load_scenario(text) == load_scenario(str(path), overrides=["name=scenario"])


# ---------------------------------------------------------------------------------------------
# python-control systems, numpy values, float delays
# ---------------------------------------------------------------------------------------------

BASE = {"time": {"dt": 0.01, "t_end": 3.0}}


def test_python_control_systems_become_the_blocks_a_file_would_give():
    K = control.ss(control.tf([2.0, 1.0], [1.0, 3.0]))
    sc = load_scenario({**BASE, "plant": control.tf([1.0], [1.0, 2.0, 1.0]), "controller": K,
                        "delay": 0.25, "output_delay": np.float32(0.5),
                        "compensators": [{"type": "smith",
                                          "model": control.tf([1.0], [1.0, 2.0, 1.0])}]})
    yaml = parse_scenario(f"""
time: {{dt: 0.01, t_end: 3.0}}
plant: {{type: tf, num: [1.0], den: [1.0, 2.0, 1.0]}}
controller: {{type: ss, A: {K.A.tolist()}, B: {K.B.tolist()}, C: {K.C.tolist()},
              D: {K.D.tolist()}}}
delay: {{type: constant, tau: 0.25}}
output_delay: {{type: constant, tau: 0.5}}
compensators: [{{type: smith, model: {{type: tf, num: [1.0], den: [1.0, 2.0, 1.0]}}}}]
""")
    assert sc == yaml


def test_numpy_scalars_and_arrays_stand_for_numbers_and_lists():
    spec = {**BASE, "time": {"dt": np.float64(0.01), "t_end": np.int64(3)},
            "seed": np.uint8(7),
            "plant": {"type": "tf", "num": np.array([1.0]), "den": np.array([1, 1])},
            "controller": {"type": "ss", "A": np.zeros((1, 1)), "B": np.ones((1, 1)),
                           "C": np.ones((1, 1)), "D": np.array([[0.5]])},
            "record": {"signals": ("t", "y", "u")}}
    assert plain_data(spec)["record"]["signals"] == ["t", "y", "u"]
    assert type(plain_data(spec)["seed"]) is int
    sc = load_scenario(spec)
    case = sc.cases["main"]
    assert case.seed == 7
    assert case.time.t_end == 3.0
    assert case.plant.params.den == (1.0, 1.0)
    assert case.controller.params.D == ((0.5,),)


def test_a_float_delay_is_a_constant_delay_in_every_delay_slot():
    sc = load_scenario({**BASE, "plant": control.tf([1], [1, 1]),
                        "controller": control.tf([1], [1]), "delay": 0.1,
                        "cases": {"a": {}, "b": {"delay": 0.3, "output_delay": 0.2}},
                        "fast": {"cases": {"b": {"delay": 0.05}}}}, fast=True)
    assert sc.cases["a"].delay.constant_tau() == 0.1
    assert sc.cases["b"].delay.constant_tau() == 0.05
    assert sc.cases["b"].output_delay.constant_tau() == 0.2
    with pytest.raises(ScenarioError, match=r"^<dict>: delay\.tau: expected a value >= 0"):
        load_scenario({**BASE, "plant": control.tf([1], [1, 1]),
                       "controller": control.tf([1], [1]), "delay": -0.1})


@pytest.mark.parametrize(("value", "key", "fragment"), [
    (control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]]), "plant",
     "expected a SISO TransferFunction, found one with 1 inputs and 2 outputs"),
    (control.tf([1], [1, 0.5], True), "plant", "unspecified sample time"),
    (control.tf([1, 2, 3], [1, 1]), "plant", "improper transfer function"),
    (object(), "plant", "expected plain data"),
    ({1: "x"}, "plant", "a mapping key must be a string, found 1"),
    (control.tf([1], [1, 1], 0.01) * control.tf([1], [1, 1], 0.01), "plant",
     "pole at z = -1"),
])
def test_a_bad_python_value_is_one_located_error(value, key, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario({**BASE, "plant": value, "controller": control.tf([1], [1])})
    assert info.value.file == "<dict>"
    assert info.value.key == key
    assert fragment in info.value.message


def test_a_discrete_system_must_run_at_the_loops_dt_or_a_multiple():
    Kd = control.sample_system(control.tf([1.0, 1.0], [1.0, 0.0]), 0.02, method="tustin")
    plant = control.tf([1.0], [1.0, 1.0])
    load_scenario({**BASE, "plant": plant, "controller": Kd})  # 0.02 = 2 × 0.01
    with pytest.raises(ScenarioError) as info:
        load_scenario({**BASE, "plant": plant, "controller": Kd,
                       "cases": {"ok": {}, "coarse": {"time": {"dt": 0.015, "t_end": 3.0}}}})
    assert str(info.value) == (
        "<dict>: controller: a discrete system with dt = 0.02 s, but the loop's time.dt = "
        "0.015 s in case 'coarse'; expected a continuous system, or a discrete one sampled at "
        "time.dt (or a whole multiple of it)")
    # fast mode's dt counts only in fast mode
    fast = {"time": {"dt": 0.03, "t_end": 1.0}}
    load_scenario({**BASE, "plant": plant, "controller": Kd, "fast": fast})
    with pytest.raises(ScenarioError, match=r"time\.dt = 0\.03 s"):
        load_scenario({**BASE, "plant": plant, "controller": Kd, "fast": fast}, fast=True)


@pytest.mark.parametrize("as_ss", [False, True])
def test_a_discrete_controller_runs_as_the_given_discrete_system(as_ss):
    # the continuous controller discretised by Tustin in the loop is the same discrete system:
    # the two loops must agree to round-off (an independent check of the Tustin inversion)
    K = control.tf([3.0, 2.0], [1.0, 0.0])
    Kd = control.sample_system(K, 0.02, method="tustin")
    plant = control.tf([1.0], [1.0, 3.0, 2.0])
    common = {"time": {"dt": 0.02, "t_end": 4.0}, "plant": plant, "delay": 0.1,
              "analysis": {"margins": False}}
    given = simulate({**common, "controller": control.ss(Kd) if as_ss else Kd})
    reference = simulate({**common, "controller": {"type": "tf", "num": [3.0, 2.0],
                                                   "den": [1.0, 0.0],
                                                   "discretization": "tustin"}})
    y, y_ref = given.cases["main"].signals["y"], reference.cases["main"].signals["y"]
    assert np.max(np.abs(y - y_ref)) < 1e-9 * np.max(np.abs(y_ref))
    # and the loop is the one python-control computes for the discrete plant and controller
    Pd = control.sample_system(plant, 0.02, method="zoh")
    loop = control.feedback(Pd * Kd * control.tf([1], [1, 0, 0, 0, 0, 0], 0.02), 1)
    t = np.arange(y.size) * 0.02
    expected = control.forced_response(loop, t, np.ones_like(t)).outputs
    np.testing.assert_allclose(y, expected, atol=1e-9)


def test_simulate_takes_a_mapping_a_path_or_yaml_text(tmp_path):
    text = ("time: {dt: 0.05, t_end: 2}\nplant: {type: tf, num: [1], den: [1, 1]}\n"
            "controller: {type: tf, num: [1], den: [1]}\nanalysis: {margins: false}\n")
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    mapping = {"time": {"dt": 0.05, "t_end": 2}, "plant": control.tf([1], [1, 1]),
               "controller": control.tf([1], [1]), "analysis": {"margins": False}}
    runs = [simulate(s) for s in (mapping, path, text, load_scenario(text))]
    for run in runs[1:]:
        np.testing.assert_array_equal(run.cases["main"].signals["y"],
                                      runs[0].cases["main"].signals["y"])
    assert runs[0].source == "<dict>"
    short = simulate(mapping, overrides=["time.t_end=1"])
    assert short.cases["main"].t[-1] == pytest.approx(1.0)
    with pytest.raises(TypeError, match="overrides"):
        simulate(load_scenario(text), overrides=["time.t_end=1"])


@pytest.mark.parametrize(("value", "fragment"), [
    (5, "found 5"), (None, "found null"), ([1, 2], "found [1, 2]"), (b"x.yaml", "found"),
    ("", "found an empty string"), ("  ", "found an empty string"),
])
def test_what_is_no_scenario_is_a_scenario_error(value, fragment):
    # review of issue 14, finding 15: not a TypeError, nor "cannot read: Is a directory"
    for call in (load_scenario, simulate):
        with pytest.raises(ScenarioError, match="expected a scenario: a file path, YAML text "
                                                "or a mapping") as err:
            call(value)
        assert fragment in str(err.value)


def test_a_folder_is_not_a_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match="it is a folder; expected a scenario"):
        load_scenario(tmp_path)


def test_a_mapping_that_contains_itself_is_a_scenario_error():
    scenario = {"time": {"dt": 0.05, "t_end": 5.0}, "plant": control.tf([1.0], [1.0, 1.0]),
                "controller": control.tf([1.0], [1.0])}
    scenario["cases"] = {"main": scenario}
    with pytest.raises(ScenarioError, match="contains itself") as err:
        load_scenario(scenario)
    assert err.value.key.startswith("cases.main")
    # a value shared by two keys is no cycle
    shared = {"type": "step"}
    ok = load_scenario({**{k: v for k, v in scenario.items() if k != "cases"},
                        "reference": shared, "cases": {"a": {"reference": shared}}})
    assert list(ok.cases) == ["a"]


def test_a_mapping_nested_too_deeply_is_a_scenario_error():
    deep: dict = {}
    inner = deep
    for _ in range(5000):
        inner["x"] = {}
        inner = inner["x"]
    with pytest.raises(ScenarioError, match="nested at most 100 levels deep"):
        load_scenario({"time": {"dt": 0.05, "t_end": 5.0}, "description": deep})
