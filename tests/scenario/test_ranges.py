"""Value ranges declared in the schema (issue 14, item 1): what `validate` accepts, `run` survives.

Each reproduction of the issue is one `--set` on a shipped config; through the CLI, `validate`
(without building) and `run` both refuse it with exit 2 and a message at the key path, before
anything is simulated or written.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from delaycomp.blocks.parameters import MAX_MP_GRID, MAX_MP_ITERATIONS, MAX_MP_STARTS
from delaycomp.cli import app
from delaycomp.errors import DesignError, DesignInputError, ScenarioError
from delaycomp.registry import names
from delaycomp.scenario import KEYS, load_scenario
from delaycomp.scenario.docs import render_scenarios_md
from delaycomp.scenario.ranges import (
    MAX_COEFFICIENT,
    MAX_MODEL_ORDER,
    MAX_POLYNOMIAL_LENGTH,
    MAX_SEED,
)
from delaycomp.scenario.sections import LEGEND_LOCATIONS
from delaycomp.traces.layout import MAX_FIGURE_ITEMS, MAX_LABEL_CHARS

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
HUGE = "1.7976931348623157e308"

# (config, override, the key path the message names, a fragment of what was expected)
REPRODUCTIONS = [
    ("fig5_10", "noise.hold=1e-300", "noise.hold", "expected hold >= dt"),
    ("fig5_10", "noise.hold=1e-9", "noise.hold", "expected hold >= dt"),
    ("fig5_5", "compensators.0.q_tau=-1e-6", "compensators.0.q_tau", "> 0"),
    ("fig5_5", "cases.ours.compensators.0.optimise.min_damping=10",
     "cases.ours.compensators.0.optimise.min_damping", "expected a value <= 1"),
    ("fig5_11", f"controller.plant.den.1={HUGE}", "controller.plant.den.1",
     f"|c| <= {MAX_COEFFICIENT:g}"),
    ("fig5_3", f"figure.ylim=[-2.5, {HUGE}]", "figure.ylim.1", "expected a value <= 1e+100"),
    ("fig5_3", "figure.ylim=[1.7, -2.5]", "figure.ylim", "low < high"),
    ("fig5_3", "figure.ylim=[-2.5, .inf]", "figure.ylim.1", "finite"),
    # review of issue 14: the optimiser's grid and starts (1, 2), a model's order (3), a seed
    # that overflows the trace file's int64 attribute (5), figure texts the reader refuses (7)
    ("fig5_11", "cases.optimised.controller.optimise.n_omega=1000000000",
     "cases.optimised.controller.optimise.n_omega", f"expected a value <= {MAX_MP_GRID}"),
    ("fig5_11", "cases.optimised.controller.optimise.starts=1000000000",
     "cases.optimised.controller.optimise.starts", f"expected a value <= {MAX_MP_STARTS}"),
    ("fig5_11", "cases.optimised.controller.optimise.maxiter=1000000000",
     "cases.optimised.controller.optimise.maxiter", f"expected a value <= {MAX_MP_ITERATIONS}"),
    ("fig5_11", f"plant.den=[{', '.join(['1'] + ['0'] * MAX_POLYNOMIAL_LENGTH)}]", "plant.den",
     f"at most {MAX_POLYNOMIAL_LENGTH} items"),
    ("fig5_11", f"plant.den=[{', '.join(['1'] * (MAX_POLYNOMIAL_LENGTH + 1))}]", "plant.den",
     f"at most {MAX_POLYNOMIAL_LENGTH} items"),
    ("fig5_3", f"seed={MAX_SEED + 1}", "seed", "expected a non-negative integer <= 2**63 − 1"),
    ("fig5_3", f"figure.title={'x' * 5000}", "figure.title",
     f"at most {MAX_LABEL_CHARS} characters (MAX_LABEL_CHARS), found 5000"),
    ("fig5_3", f"figure.labels.nominal={'x' * 1500}", "figure.labels.nominal",
     f"at most {MAX_LABEL_CHARS} characters"),
    ("fig6_8", f"figure.signals=[{', '.join(['y'] * (MAX_FIGURE_ITEMS + 1))}]",
     "figure.signals", f"expected at most {MAX_FIGURE_ITEMS} items"),
    ("fig6_8", "figure.legend_loc=upper rigth", "figure.legend_loc",
     "did you mean 'upper right'"),
]


def _cli(*args: str):
    return CliRunner().invoke(app, list(args))


@pytest.mark.parametrize(("config", "override", "key", "expected"), REPRODUCTIONS)
def test_each_reproduction_is_refused_at_its_key_by_validate_and_run(tmp_path, config,
                                                                      override, key, expected):
    path = str(CONFIGS / f"{config}.yaml")
    out = tmp_path / "out"
    for args in (["validate", "--no-build", path], ["run", path, "--out", str(out)]):
        res = _cli(*args, "--fast", "--set", override)
        assert res.exit_code == 2, res.output
        assert "Traceback" not in res.output
        # the value came from --set: the message names the override, not a line of the file
        assert f"--set {override}: {key}: " in res.output, res.output
        assert expected in res.output, res.output
        assert f"{config}.yaml:" not in res.output
    assert not out.exists()  # refused before anything was simulated or written


def test_a_range_is_reported_at_the_line_of_the_file(tmp_path):
    text = (CONFIGS / "fig5_10.yaml").read_text(encoding="utf-8")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("hold: 0.01}", "hold: 0.001}", 1), encoding="utf-8")
    assert bad.read_text(encoding="utf-8") != text
    line = next(i for i, ln in enumerate(bad.read_text().splitlines(), 1) if "hold" in ln)
    res = _cli("validate", "--no-build", str(bad))
    assert res.exit_code == 2
    assert f"{bad}:{line}: noise.hold: hold = 0.001 s is shorter than the loop step " \
           "time.dt = 0.01 s" in res.output


def test_the_hold_may_equal_dt():
    sc = load_scenario(CONFIGS / "fig5_10.yaml", fast=True, overrides=["noise.hold=0.01"])
    assert all(c.noise is None or c.noise.params.hold == 0.01 for c in sc.cases.values())


@pytest.mark.parametrize(("override", "key"), [
    ("plant.sample_time=0.015", "plant.sample_time"),
    ("controller.sample_time=0.005", "controller.sample_time"),
])
def test_a_sample_time_not_a_multiple_of_dt_is_refused_without_building(override, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario(CONFIGS / "fig6_8.yaml", fast=True, overrides=[override])
    assert info.value.key == key
    assert "not a whole multiple of the loop step time.dt = 0.01 s" in info.value.message
    # a multiple is accepted
    load_scenario(CONFIGS / "fig6_8.yaml", fast=True,
                  overrides=[override.split("=")[0] + "=0.02"])


def test_changing_dt_blames_dt_when_dt_was_set_last():
    with pytest.raises(ScenarioError) as info:
        load_scenario(CONFIGS / "fig6_9.yaml", fast=True, overrides=["time.dt=0.03"])
    assert info.value.key == "time.dt"
    assert "sample_time = 0.05 s is not a whole multiple" in info.value.message


def test_an_rls_too_large_is_refused_by_validate_without_building():
    res = _cli("validate", "--no-build", str(CONFIGS / "fig6_9.yaml"), "--fast", "--set",
               "cases.adaptive_sp.compensators.0.tau_max=1e6")
    assert res.exit_code == 2
    assert "cases.adaptive_sp.compensators.0.tau_max: adaptive_smith: tau_max = 1e+06 s at " \
           "sample_time = 0.05 s needs 20000002 FIR taps, more than MAX_PARAMETERS" in res.output


def test_the_largest_coefficient_is_accepted_and_one_beyond_refused():
    path = CONFIGS / "fig5_11.yaml"
    load_scenario(path, fast=True, overrides=[f"controller.plant.den.1={MAX_COEFFICIENT}"])
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, fast=True,
                      overrides=[f"controller.plant.den.1={MAX_COEFFICIENT * 1.000001}"])
    assert info.value.key == "controller.plant.den.1"


@pytest.mark.parametrize(("override", "key"), [
    ("plant={type: zpk, poles: [-1, [-2, 1.0e13]], gain: 1}", "plant.poles.1"),
    ("plant={type: zpk, poles: [-1], gain: 1.0e13}", "plant.gain"),
    ("plant={type: ss, A: [[-1.0e13]], B: [[1]], C: [[1]]}", "plant.A.0.0"),
])
def test_zeros_poles_gains_and_matrices_have_the_coefficient_range(override, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario(CONFIGS / "fig6_8.yaml", fast=True, overrides=[override])
    assert info.value.key == key, info.value
    assert f"{MAX_COEFFICIENT:g}" in info.value.message


@pytest.mark.parametrize(("override", "key"), [
    ("reference={type: ramp, max: .inf}", "reference.max"),
    ("divergence.bound=.nan", "divergence.bound"),
    ("cases.tau10.delay.tau=.inf", "cases.tau10.delay.tau"),
])
def test_no_number_is_infinite_or_nan(override, key):
    with pytest.raises(ScenarioError) as info:
        load_scenario(CONFIGS / "fig6_8.yaml", fast=True, overrides=[override])
    assert info.value.key == key, info.value
    assert "finite" in info.value.message


def test_every_block_and_section_model_refuses_inf_and_nan():
    for family in names().values():
        for cls in family.values():
            assert cls.Params.model_config.get("allow_inf_nan") is False, cls
    for spec in KEYS:
        if spec.model is not None:
            assert spec.model.model_config.get("allow_inf_nan") is False, spec.name


def test_sweep_errors_from_set_name_the_override_not_a_line():
    res = _cli("validate", "--no-build", str(CONFIGS / "fig5_4.yaml"), "--set", "sweep.n=0")
    assert res.exit_code == 2
    assert "--set sweep.n=0: sweep.n: expected a value >= 1, found 0" in res.output
    assert "fig5_4.yaml:" not in res.output
    res = _cli("validate", "--json", "--no-build", str(CONFIGS / "fig5_4.yaml"), "--set",
               "sweep.n=0")
    assert '"override": "sweep.n=0"' in res.output


# -- names: a trailing newline is not a name ----------------------------------------------------

_LOOP = ("time: {dt: 0.01, t_end: 1}\nplant: {type: tf, num: [1], den: [1, 1]}\n"
         "controller: {type: tf, num: [1], den: [1]}\n")


@pytest.mark.parametrize(("stem", "text", "fragment"), [
    ("a", 'name: "x\\n"\n' + _LOOP, "name: expected a scenario name"),
    ("b", _LOOP + 'cases:\n  "a\\n": {}\n', "cases.a\\n: case name 'a\\n' is not an identifier"),
    ("stem\n", _LOOP, "the file name 'stem\\n' is not a valid scenario name"),
])
def test_names_ending_in_a_newline_are_refused(tmp_path, stem, text, fragment):
    path = tmp_path / f"{stem}.yaml"
    path.write_text(text, encoding="utf-8")
    res = _cli("validate", "--no-build", str(path))
    assert res.exit_code == 2
    assert fragment in res.output
    assert not (tmp_path / "results").exists()


def test_a_signal_or_colour_ending_in_a_newline_is_refused():
    for override, key in (('record.add=["dob/d_hat\\n"]', "record.add.0"),
                          ('figure.colors={tau10: "red\\n"}', "figure.colors.tau10")):
        with pytest.raises(ScenarioError) as info:
            load_scenario(CONFIGS / "fig6_8.yaml", fast=True, overrides=[override])
        assert info.value.key == key, info.value


# -- design functions: their own error type, a ValueError, naming the argument --------------------

def test_design_input_errors_are_design_errors_and_value_errors():
    from delaycomp.design.mp_approx import mp_approximation
    from delaycomp.design.plants import tower_trainer_60_family
    from delaycomp.design.polynomials import as_polynomial
    from delaycomp.design.qfilter import binomial_q

    cases = [
        (lambda: binomial_q(-1e-6, 2), "tau"),
        (lambda: binomial_q(0.1, 0), "order"),
        (lambda: mp_approximation((1.0, -12.449088), min_damping=10.0), "min_damping"),
        (lambda: mp_approximation((1.0, -12.449088), cost="nonsense"), "cost"),
        (lambda: as_polynomial([], "den"), None),
        (lambda: tower_trainer_60_family(gain=math.nan), None),
    ]
    for call, argument in cases:
        with pytest.raises(ValueError) as info:  # noqa: PT011 - the type is what is tested
            call()
        assert isinstance(info.value, DesignInputError)
        assert isinstance(info.value, DesignError)
        assert info.value.argument == argument


def test_hinf_input_errors_are_design_input_errors():
    from delaycomp.design.hinf import design_mixsyn
    from delaycomp.design.plants import TOWER_TRAINER_60_DEN, TOWER_TRAINER_60_NUM

    with pytest.raises(DesignInputError, match="wt_gain must be > 0") as info:
        design_mixsyn(TOWER_TRAINER_60_NUM, TOWER_TRAINER_60_DEN, (1.0, 1.84, 0.846),
                      (0.001, 1.002, 1.84, 1.84e-06), wt_gain=-1.0, cache_dir=False)
    assert info.value.argument == "wt_gain"


# -- the docs show the ranges -----------------------------------------------------------------------

def test_the_docs_show_the_dt_rules_and_the_coefficient_range():
    text = render_scenarios_md()
    hold = [ln for ln in text.splitlines() if ln.startswith("| `hold` |")]
    assert hold
    assert all(">= time.dt" in ln for ln in hold)
    sample = [ln for ln in text.splitlines() if ln.startswith("| `sample_time` |")]
    assert sample
    assert all("a whole multiple of time.dt" in ln for ln in sample)
    assert f"|c| <= {MAX_COEFFICIENT:g}".replace("|", "\\|") in text
    ylim = [ln for ln in text.splitlines() if ln.startswith("| `ylim` |")]
    assert ylim
    assert all("low < high" in ln for ln in ylim)


def test_the_optimise_options_declare_the_design_s_costs_and_are_documented():
    import typing

    from delaycomp.blocks.parameters import MP_OPTION_NAMES, MPOptionValues
    from delaycomp.design.mp_approx import COSTS

    cost = MPOptionValues.model_fields["cost"].annotation
    literal = next(a for a in typing.get_args(cost) if typing.get_origin(a) is typing.Literal)
    assert typing.get_args(literal) == COSTS
    assert tuple(MPOptionValues.model_fields) == MP_OPTION_NAMES
    text = render_scenarios_md()
    assert "| `min_damping` | number (>= 0, <= 1) or null |" in text


def test_the_bounds_leave_the_shipped_configs_and_the_defaults_well_inside():
    # every shipped model far below the order cap, the optimiser's defaults far below theirs
    orders = []
    for path in sorted(CONFIGS.glob("*.yaml")):
        for case in load_scenario(path).cases.values():
            for blk in (case.plant, case.controller, *case.compensators):
                for name in ("num", "den"):
                    value = getattr(getattr(blk, "params", None), name, None)
                    if isinstance(value, tuple):
                        orders.append(len(value) - 1)
    assert orders
    assert max(orders) <= MAX_MODEL_ORDER / 10
    # the optimiser's defaults (n_omega 200, starts 8, maxiter 500) at least 10× inside
    assert MAX_MP_GRID >= 10 * 200
    assert MAX_MP_STARTS >= 10 * 8
    assert MAX_MP_ITERATIONS >= 10 * 500


def test_the_largest_order_and_seed_are_accepted():
    den = "[" + ", ".join(["1"] + ["0"] * (MAX_MODEL_ORDER - 1) + ["1"]) + "]"
    sc = load_scenario(CONFIGS / "fig5_11.yaml", overrides=[f"plant.den={den}",
                                                            f"seed={MAX_SEED}"])
    case = sc.cases["original"]
    assert len(case.plant.params.den) == MAX_POLYNOMIAL_LENGTH
    assert case.seed == MAX_SEED


@pytest.mark.parametrize(("override", "key"), [
    (f"poles=[{', '.join(['-1'] * (MAX_MODEL_ORDER + 1))}]", "plant.poles"),
    (f"zeros=[{', '.join(['-1'] * (MAX_MODEL_ORDER + 1))}]", "plant.zeros"),
])
def test_a_zpk_model_has_the_order_cap(override, key):
    res = _cli("validate", "--no-build", str(CONFIGS / "fig5_3.yaml"), "--set",
               "plant={type: zpk, poles: [-1], gain: 1}", "--set", f"plant.{override}")
    assert res.exit_code == 2, res.output
    assert f"{key}: expected at most {MAX_MODEL_ORDER} items" in res.output
    assert "Traceback" not in res.output


def test_a_lone_surrogate_in_a_figure_text_is_refused_at_its_line(tmp_path):
    text = (CONFIGS / "fig5_3.yaml").read_text(encoding="utf-8")
    bad = tmp_path / "bad.yaml"
    title = 'title: "Fig 5.3 — Nyquist diagram of the nominal system"'
    assert title in text
    bad.write_text(text.replace(title, 'title: "bad \\ud800 title"'), encoding="utf-8")
    line = next(i for i, ln in enumerate(bad.read_text(encoding="utf-8").splitlines(), 1)
                if "ud800" in ln)
    out = tmp_path / "out"
    for args in (["validate", "--no-build", str(bad)], ["run", str(bad), "--out", str(out)]):
        res = _cli(*args)
        assert res.exit_code == 2, res.output
        assert f"{bad}:{line}: figure.title: expected text (valid UTF-8)" in res.output
        assert "Traceback" not in res.output
    assert not out.exists()


def test_every_matplotlib_legend_location_is_accepted():
    import matplotlib.legend

    # the names listed (validate does not import matplotlib) are matplotlib's own
    assert set(LEGEND_LOCATIONS) == set(matplotlib.legend.Legend.codes)
    for loc in LEGEND_LOCATIONS:
        sc = load_scenario(CONFIGS / "fig6_8.yaml", overrides=[f"figure.legend_loc={loc}"])
        assert sc.figure.legend_loc == loc


def test_a_sweep_seed_beyond_int64_is_refused_by_validate_and_sweep(tmp_path):
    override = f"sweep.seed={MAX_SEED + 1}"
    path = str(CONFIGS / "fig5_4.yaml")
    out = tmp_path / "out"
    for args in (["validate", "--no-build", path], ["sweep", path, "--out", str(out)]):
        res = _cli(*args, "--fast", "--set", override)
        assert res.exit_code == 2, res.output
        assert f"--set {override}: sweep.seed: expected a value <= {MAX_SEED}" in res.output
        assert "Traceback" not in res.output
    assert not out.exists()
