"""Replay: the recorded r and y_meas of a simulated run, fed into a fresh Controller, give the
simulator's command; a Controller and a Plant stepped in one loop give the simulator's y and u.

Each case runs a short horizon (``time.t_end``) so the module stays fast.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from delaycomp.api import load_scenario, simulate
from delaycomp.errors import OnlineError
from delaycomp.loop import PLANT_EXOGENOUS, build_case
from delaycomp.online import Controller, Plant, pair
from delaycomp.sim import simulate_diagram

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

#: (config, case, t_end, expected command: (trace, delay in s, sign) terms; None: the trace u)
CASES = {
    "hinf_alone": ("fig6_8", "tau10", 20.0, None),
    "classical_sp": ("sp_baselines", "ideal_sp", 30.0, None),
    "cdob": ("sp_baselines", "cdob_mp", 30.0, None),
    "adaptive_sp": ("fig6_9", "adaptive_sp", 30.0, None),
    "oracle_sp_varying_delay": ("fig6_11", "oracle_sp", 30.0, None),
    "nmp_dob": ("fig5_10", "dob", 10.0, (("u", 0.0, 1.0), ("dob/d_hat", 0.0, -1.0))),
    "dob_adaptive_sp": ("fig7_6", "dob_adaptive_sp", 30.0,
                        (("u", 10.0, 1.0), ("dob/d_hat", 0.0, -1.0))),
    "dob_delayed_adaptive_sp": ("fig7_6", "dob_delayed_adaptive_sp", 30.0,
                                (("u", 10.0, 1.0), ("dob_delayed/d_hat", 10.0, -1.0))),
    "combined_fig7_5": ("fig7_5", "adaptive_sp", 30.0, None),
    "online_nmp_dob": ("online_nmp_dob", "online", 5.0,
                       (("u", 0.0, 1.0), ("dob/d_hat", 0.0, -1.0), ("dob/dither", 0.0, 1.0))),
}


def _overrides(name: str) -> list[str]:
    _, case, t_end, _ = CASES[name]
    over = [f"time.t_end={t_end}"]
    if name == "online_nmp_dob":  # a coarser grid of re-designs: 29 models, not 415
        over += [f"cases.{case}.record.add=[dob/dither]",
                 f"cases.{case}.compensators.0.grid_ratio=1.08"]
    return over


_RUNS: dict[str, tuple] = {}


def _run(name: str, cache_dir):
    """The simulator's run of a case and a Controller/Plant pair of it (once per module)."""
    if name not in _RUNS:
        config, case, _, _ = CASES[name]
        src = CONFIGS / f"{config}.yaml"
        result = simulate(src, overrides=_overrides(name), cache_dir=str(cache_dir)).cases[case]
        assert result.status == "ok"
        _RUNS[name] = (result, pair(src, case, overrides=_overrides(name),
                                    cache_dir=str(cache_dir)))
    return _RUNS[name]


def _scale(x: np.ndarray) -> float:
    return max(float(np.max(np.abs(x))), 1.0)


def _shifted(x: np.ndarray, steps: int) -> np.ndarray:
    """``x(k − steps)``, 0 before the start (a delay line's initial value)."""
    out = np.zeros_like(x)
    out[steps:] = x[:x.size - steps]
    return out


def _expected_command(name: str, result, dt: float) -> np.ndarray:
    terms = CASES[name][3]
    if terms is None:
        return result.signals["u"]
    acc = np.zeros_like(result.signals["u"])
    for trace, tau, sign in terms:  # in the plant input's term order, as the kernel sums
        acc = acc + sign * _shifted(result.signals[trace], round(tau / dt))
    return acc


@pytest.mark.parametrize("name", list(CASES))
def test_replay_reproduces_the_simulators_command(name, cache_dir):
    result, (ctrl, _) = _run(name, cache_dir)
    c = Controller.from_json(ctrl.to_json())  # a fresh copy, at step 0
    assert c.k == 0
    r, y = result.signals["r"], result.signals["y_meas"]
    cmd = np.empty(r.size)
    seen: dict[str, list[float]] = {tr: [] for tr in c.signals}
    for k in range(r.size):
        cmd[k] = c.step(r[k], y[k])
        for tr, v in c.signals.items():
            seen[tr].append(v)
    expected = _expected_command(name, result, c.dt)
    assert np.max(np.abs(cmd - expected)) <= 1e-12 * _scale(expected)
    shared = [tr for tr in seen if tr in result.signals]
    assert "u" in shared
    for tr in shared:  # every signal the controller side records: u, ŷ, τ̂, d̂ …
        ref = result.signals[tr]
        assert np.max(np.abs(np.asarray(seen[tr]) - ref)) <= 1e-12 * _scale(ref), tr


def _reordered_simulation(name: str, cache_dir):
    """The whole case with the plant's input summed as the cut sums it: the controller's
    terms first (the command), then the disturbance — for the actuator-side cut."""
    config, case, _, _ = CASES[name]
    scenario = load_scenario(CONFIGS / f"{config}.yaml", overrides=_overrides(name))
    built = build_case(scenario.cases[case], cache_dir=str(cache_dir))
    d = built.diagram
    elements = []
    for el in d.elements:
        if el.name == "plant":
            port = el.inputs[0]
            port = tuple(t for t in port if t.signal not in PLANT_EXOGENOUS) + \
                tuple(t for t in port if t.signal in PLANT_EXOGENOUS)
            el = dataclasses.replace(el, inputs=(port,))
        elements.append(el)
    return simulate_diagram(dataclasses.replace(d, elements=elements)).signals


@pytest.mark.parametrize("name", list(CASES))
def test_controller_and_plant_reproduce_the_whole_case(name, cache_dir):
    result, (ctrl, plant) = _run(name, cache_dir)
    c, p = Controller.from_json(ctrl.to_json()), Plant.from_json(plant.to_json())
    n = result.t.size
    y, u = np.empty(n), np.empty(n)
    for k in range(n):
        y[k] = p.measure()
        p.apply(c.step(c.reference(), y[k]))
        u[k] = c.signals["u"]
    if not c.actuator_side:
        ref = result.signals
    else:
        # the plant receives one number, u_delayed − d̂, and adds d: (a − b) + d, where the
        # simulator sums (a + d) − b — the same loop up to that rounding, exactly the loop
        # whose plant input is summed in the cut's order
        ref = _reordered_simulation(name, cache_dir)
        for tr, got in (("y_meas", y), ("u", u)):
            assert np.max(np.abs(got - result.signals[tr])) <= 1e-6 * _scale(got)
    assert np.max(np.abs(y - ref["y_meas"])) <= 1e-12 * _scale(ref["y_meas"])
    assert np.max(np.abs(u - ref["u"])) <= 1e-12 * _scale(ref["u"])


def test_a_divergence_stops_the_loop_at_the_simulators_step(cache_dir):
    """The classical DOB on the NMP plant (exact inverse: its unstable poles kept) diverges;
    stepped apart, the loop stops with the same step and signal."""
    src, over = CONFIGS / "dob_classical.yaml", ["time.t_end=5"]
    result = simulate(src, overrides=over, cache_dir=str(cache_dir)).cases["classical_dob"]
    assert result.status == "diverged"
    c, p = pair(src, "classical_dob", overrides=over, cache_dir=str(cache_dir))
    k_stop = round(result.diverged_at / c.dt)
    for _ in range(k_stop):
        p.apply(c.step(c.reference(), p.measure()))
    y = p.measure()
    with pytest.raises(OnlineError, match="diverged") as err:
        c.step(c.reference(), y)
    assert f"step {k_stop} " in str(err.value)
    assert result.diverged_signal in str(err.value)
    with pytest.raises(OnlineError, match="reset"):
        c.step(0.0, 0.0)
    c.reset()
    assert c.k == 0
    assert np.isfinite(c.step(c.reference(), 0.0))
