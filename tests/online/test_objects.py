"""The step objects' state: save mid-run and continue, reset, the scenario's horizon, and what
is refused (a controller needing a time-varying delay's output, a plant with feedthrough)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from delaycomp.errors import OnlineError
from delaycomp.loop import OnlineCutError
from delaycomp.online import FORMAT, Controller, Plant, pair

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _loop(c, p, n):
    """``n`` closed-loop steps: the command and y_meas of each."""
    out = np.empty((n, 2))
    for k in range(n):
        y = p.measure()
        u = c.step(c.reference(), y)
        p.apply(u)
        out[k] = u, y
    return out


@pytest.mark.parametrize(("config", "case", "t_end"), [("fig6_9", "adaptive_sp", 15.0),
                                                 ("fig7_6", "dob", 15.0),
                                                 ("online_nmp_dob", "online", 3.0)])
def test_saved_mid_run_and_reloaded_continues_bit_identically(config, case, t_end, cache_dir):
    over = {"time.t_end": t_end}
    if case == "online":  # a coarser grid of re-designs: 29 models, not 415
        over["cases.online.compensators.0.grid_ratio"] = 1.08
    c, p = pair(CONFIGS / f"{config}.yaml", case, overrides=over, cache_dir=str(cache_dir))
    n = round(t_end / c.dt)
    whole = _loop(c, p, n)
    c.reset()
    p.reset()
    first = _loop(c, p, n // 2)
    text_c, text_p = c.to_json(), p.to_json()
    assert json.loads(text_c)["format"] == FORMAT
    c2, p2 = Controller.from_json(text_c), Plant.from_json(text_p)
    assert (c2.k, p2.k) == (n // 2, n // 2)
    assert c2.signals == c.signals
    rest = _loop(c2, p2, n - n // 2)
    np.testing.assert_array_equal(np.vstack([first, rest]), whole)
    # reset() of a reloaded object: step 0 again, as a fresh one
    c2.reset()
    p2.reset()
    np.testing.assert_array_equal(_loop(c2, p2, n), whole)


def test_measure_has_no_side_effect_and_reference_is_the_scenarios(cache_dir):
    src = CONFIGS / "fig6_9.yaml"
    c, p = pair(src, "adaptive_sp", overrides=["time.t_end=12"], cache_dir=str(cache_dir))
    assert c.dt == p.dt == 0.05
    ys = [p.measure() for _ in range(3)]
    assert ys[0] == ys[1] == ys[2]
    assert p.k == 0
    assert c.reference() == c.reference()
    assert c.k == 0
    from delaycomp.api import simulate

    r = simulate(src, overrides=["time.t_end=12"]).cases["adaptive_sp"].signals["r"]
    got = []
    for _ in range(r.size):
        got.append(c.reference())
        p.apply(c.step(got[-1], p.measure()))
    np.testing.assert_array_equal(got, r)


def test_horizon(cache_dir):
    """A time-invariant controller runs past t_end; a plant with its disturbance and noise
    samples (and a model-selecting controller) stop there with a clear error."""
    c, p = pair(CONFIGS / "fig7_6.yaml", "dob", overrides=["time.t_end=12"],
                cache_dir=str(cache_dir))
    n = round(12.0 / c.dt) + 1
    assert c.horizon is None
    assert p.horizon == n
    for _ in range(n):
        p.apply(c.step(1.0, p.measure()))
    with pytest.raises(OnlineError, match="beyond the scenario's horizon"):
        p.measure()
    assert np.isfinite([c.step(1.0, 0.0) for _ in range(3 * n)]).all()
    with pytest.raises(OnlineError, match="reference ends"):
        c.reference()
    online = Controller.from_scenario(CONFIGS / "online_nmp_dob.yaml", "online",
                                      overrides=["time.t_end=0.05",
                                                 "cases.online.compensators.0.grid_ratio=1.08"],
                                      cache_dir=str(cache_dir))
    assert online.horizon == 6  # its dither and its model selection's record


def test_overrides_as_mapping_or_strings_and_the_case_argument(cache_dir):
    src = CONFIGS / "fig6_9.yaml"
    a = Controller.from_scenario(src, "adaptive_sp", overrides={"time.t_end": 12.0},
                                 cache_dir=str(cache_dir))
    b = Controller.from_scenario(src, "adaptive_sp", overrides=["time.t_end=12.0"],
                                 cache_dir=str(cache_dir))
    assert a.to_json() == b.to_json()
    with pytest.raises(OnlineCutError, match="name one with case="):
        Controller.from_scenario(src, overrides=["time.t_end=12"])
    with pytest.raises(OnlineCutError, match="no case 'nope'"):
        Controller.from_scenario(src, "nope", overrides=["time.t_end=12"])


ONE_CASE = """
time: {dt: 0.05, t_end: 2.0}
plant: {type: tf, num: [1.0], den: [1.0, 1.0]}
controller: {type: tf, num: [1.0, 1.0], den: [1.0, 0.0], discretization: tustin}
reference: {type: step}
analysis: {margins: false}
"""


def test_a_single_case_needs_no_name_and_a_biproper_plant_without_delay_is_refused():
    c = Controller.from_scenario(ONE_CASE + "delay: {type: constant, tau: 0.1}\n")
    assert c.name.endswith("/main")
    Plant.from_scenario(ONE_CASE + "delay: {type: constant, tau: 0.1}\n")  # a delay: fine
    biproper = ONE_CASE.replace("num: [1.0], den: [1.0, 1.0]", "num: [1.0, 2.0], den: [1.0, 1.0]")
    Plant.from_scenario(biproper + "delay: {type: constant, tau: 0.05}\n")  # one whole step
    with pytest.raises(OnlineCutError, match=r"y_meas\(k\) depends on u\(k\)"):
        Plant.from_scenario(biproper + "delay: {type: constant, tau: 0.0}\n")
    with pytest.raises(OnlineCutError, match=r"y_meas\(k\) depends on u\(k\)"):
        Plant.from_scenario(biproper + "delay: {type: constant, tau: 0.02}\n")  # < dt


def test_a_dob_after_a_time_varying_delay_is_refused(cache_dir):
    with pytest.raises(OnlineCutError, match="input delay varies") as err:
        Controller.from_scenario(
            CONFIGS / "fig7_6.yaml", "dob", cache_dir=str(cache_dir),
            overrides=["time.t_end=12",
                       "delay={type: sinusoidal, mean: 8.0, amplitude: 2.0, period: 80.0}"])
    assert "case 'dob'" in str(err.value)
    assert "dob/d_hat" in str(err.value)


def test_a_saved_text_of_something_else_is_refused(cache_dir):
    c = Controller.from_scenario(CONFIGS / "fig6_9.yaml", "adaptive_sp",
                                 overrides=["time.t_end=12"], cache_dir=str(cache_dir))
    with pytest.raises(OnlineError, match="not a saved step object"):
        Controller.from_json('{"a": 1}')
    with pytest.raises(OnlineError, match="is a Controller, not a Plant"):
        Plant.from_json(c.to_json())


def test_a_saturated_noisy_case_sends_the_saturated_command():
    """With a saturation the command is u_sat (the clipped u); the plant's seeded disturbance
    and noise are the simulator's."""
    text = ONE_CASE + """delay: {type: constant, tau: 0.1}
saturation: {type: saturation, lower: -0.5, upper: 0.5}
disturbance: {type: step, amplitude: 2.0, t0: 1.0}
noise: {type: uniform, amplitude: 0.01, hold: 0.1}
"""
    from delaycomp.api import simulate

    run = simulate(text).cases["main"]
    c, p = pair(text)
    assert c.command == "u_sat"
    n = run.t.size
    got = np.empty((n, 3))
    for k in range(n):
        y = p.measure()
        cmd = c.step(c.reference(), y)
        p.apply(cmd)
        got[k] = y, c.signals["u"], cmd
    np.testing.assert_array_equal(got[:, 0], run.signals["y_meas"])
    np.testing.assert_array_equal(got[:, 1], run.signals["u"])
    np.testing.assert_array_equal(got[:, 2], np.clip(run.signals["u"], -0.5, 0.5))
    assert np.abs(run.signals["u"]).max() > 0.5  # the saturation acted
    assert np.abs(run.signals["noise"]).max() > 0.0


def test_a_non_finite_input_is_refused_and_leaves_the_state_as_it_was(cache_dir):
    # the kernel tests loop signals, not its inputs: a NaN command would sit in the delay line
    # for τ before anything noticed, and be saved with the state
    src = CONFIGS / "fig6_9.yaml"
    c, p = pair(src, "adaptive_sp", overrides=["time.t_end=20"], cache_dir=str(cache_dir))
    for _ in range(10):
        p.apply(c.step(c.reference(), p.measure()))
    before_c, before_p = c.to_json(), p.to_json()
    with pytest.raises(OnlineError, match=r"step 10: an input is nan; expected a finite number"):
        c.step(c.reference(), float("nan"))
    with pytest.raises(OnlineError, match=r"an input is inf"):
        p.apply(float("inf"))
    assert (c.to_json(), p.to_json()) == (before_c, before_p)
