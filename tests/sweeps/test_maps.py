"""The delay × uncertainty map (configs/maps.yaml, figure kind delay_map), fast mode."""

from pathlib import Path

import numpy as np
import pytest

from delaycomp.api import run_sweep
from delaycomp.figures import figure_data
from delaycomp.figures.map_plots import CATEGORIES
from delaycomp.traces import read_sweep

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "maps.yaml"
SCHEMES = ("none", "sp", "sp_wrong", "cdob", "asp", "dob", "dob_sp", "dob_asp", "dob_asp_id")


@pytest.fixture(scope="module")
def fast_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("maps")
    res = run_sweep(CONFIG, fast=True, out_dir=out, workers=1)
    return res


def test_fast_map_renders_and_matches_statuses(fast_map):
    assert fast_map.complete
    assert any(str(f).endswith("maps_sweep.png") for f in fast_map.figures)
    data = read_sweep(fast_map.path)
    fig = figure_data(fast_map.path)
    assert fig["sweep_kind"] == "delay_map"
    assert {a["id"] for a in fig["axes"]} == set(SCHEMES)
    level = data.parameters["uncertainty.relative"]
    cells = fig["cells"]
    assert len(cells) == len(data.cases) * len(set(level.tolist()))
    for c in cells:
        st = data.cases[c["case"]].status[np.isclose(level, c["uncertainty"])]
        assert c["n"] == st.size
        assert c["n_ok"] == int(np.sum(st == "ok"))
        assert c["n_diverged"] == int(np.sum(st == "diverged"))
        assert c["stable_share"] == pytest.approx(c["n_ok"] / c["n"])
        # the cell is drawn once per uncertainty level, in its category's colour, and says
        # its number: the median performance, or bounded/samples where some diverged
        drawn = [p for p in fig["patches"] if p["case"] == c["case"]
                 and (p["y0"] + p["y1"]) / 2 == sorted(set(level.tolist())).index(
                     c["uncertainty"])]
        assert len(drawn) == 1
        assert drawn[0]["color"] == dict((k, v) for k, v, _ in CATEGORIES)[c["category"]]
        if c["category"] in ("partly", "unstable"):
            assert drawn[0]["text"] == f"{c['n_ok']}/{c['n']}"
        elif c["perf"] < 10:
            assert float(drawn[0]["text"]) == pytest.approx(c["perf"], abs=0.051)


def test_every_scheme_stable_without_delay_or_error(fast_map):
    cells = figure_data(fast_map.path)["cells"]
    zero = {c["scheme"]: c for c in cells if c["tau"] == 0.0 and c["uncertainty"] == 0.0}
    assert set(zero) == set(SCHEMES)
    for scheme, c in zero.items():
        assert c["n_ok"] == c["n"] > 0, scheme


def test_no_compensator_unstable_at_10s(fast_map):
    # thesis Fig 6.8: the H∞ loop alone diverges at τ = 10 s
    cells = figure_data(fast_map.path)["cells"]
    none10 = [c for c in cells if c["scheme"] == "none" and c["tau"] == 10.0]
    assert none10
    assert all(c["n_ok"] == 0 and c["category"] == "unstable" for c in none10)
    sp10 = [c for c in cells if c["scheme"] == "sp" and c["tau"] == 10.0]
    assert sp10
    assert all(c["n_ok"] == c["n"] for c in sp10)


def test_dob_with_thesis_adaptive_sp_settles_at_the_approximation_dc_ratio(fast_map):
    # The thesis's adaptive SP closes the loop on y_n = P_n·u; the DOB (Q(0) = 1) makes the
    # plant act as Pm = P_n·A/N_P at DC, so y → A(0)/N_P(0) for every delay and every plant.
    from delaycomp.design.mp_approx import THESIS_APPROXIMATIONS

    a = THESIS_APPROXIMATIONS["5-9"]
    ratio = (a.num[-1] / a.den[-1]) / np.polyval(a.n_p, 0.0)
    assert ratio == pytest.approx(0.838, abs=1e-3)
    data = read_sweep(fast_map.path)
    for name in ("dob_asp_t0", "dob_asp_t10"):
        c = data.cases[name]
        assert np.all(c.status == "ok")
        y_end = 1.0 - np.asarray(c.metrics["steady_state_error"])
        np.testing.assert_allclose(y_end, ratio, rtol=0.01)
    for name in ("dob_asp_id_t0", "dob_asp_id_t10"):  # our variant: zero-DC correction
        c = data.cases[name]
        assert np.all(c.status == "ok")
        np.testing.assert_allclose(1.0 - np.asarray(c.metrics["steady_state_error"]), 1.0,
                                   atol=0.02)


def test_thesis_adaptive_sp_turns_plant_error_into_a_gain_error(tmp_path):
    # e = r − (y − ŷ) − y_n with ŷ ≈ y: at rest y_n = P_n·u = r, so y = (k/k_n)·r, k the
    # perturbed plant's velocity gain (Tower Trainer 60 has one integrator)
    from delaycomp.report.maps import final_outputs, velocity_gain_ratio

    res = run_sweep(CONFIG, out_dir=tmp_path, workers=1, plot=False,
                    overrides=["sweep.cases=[asp_t10]", "sweep.grid.uncertainty=[0.2]",
                               "sweep.n=3"])
    data = read_sweep(res.path)
    ratio = velocity_gain_ratio(data, "asp_t10")
    assert np.max(np.abs(ratio - 1.0)) > 0.03  # the samples moved the gain
    np.testing.assert_allclose(final_outputs(data, "asp_t10"), ratio, atol=0.005)


def test_under_a_step_disturbance_only_the_dob_schemes_reject_it(tmp_path):
    # `make maps_disturbance`: an input step of 0.01 at t = 100 s. The adaptive SP alone
    # diverges (ch. 7.4: "adaptive SP design alone is not sufficient"); the NMP-DOB with the
    # classical SP, or with our identified-model adaptive SP, removes it at τ = 10 s
    from delaycomp.report.maps import final_outputs

    res = run_sweep(CONFIG, out_dir=tmp_path, workers=1, plot=False, fast=True,
                    overrides=["disturbance={type: step, amplitude: 0.01, t0: 100}",
                               "time.t_end=200", "sweep.grid.uncertainty=[0.0]",
                               "sweep.cases=[asp_t0, sp_t10, dob_sp_t10, dob_asp_id_t10]"])
    data = read_sweep(res.path)
    assert np.all(data.cases["asp_t0"].status == "diverged")
    for name in ("dob_sp_t10", "dob_asp_id_t10"):
        assert np.all(data.cases[name].status == "ok"), name
        np.testing.assert_allclose(final_outputs(data, name), 1.0, atol=0.02)
    # the classical SP alone keeps the integrating plant's load offset (k·d·τ at rest, and
    # its model output ramps): bounded, but not back at the reference by the end
    assert np.all(data.cases["sp_t10"].status == "ok")
    assert np.all(np.abs(final_outputs(data, "sp_t10") - 1.0) > 0.05)
