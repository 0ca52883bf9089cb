"""The real step objects (delaycomp.online) in the two-process UDP loop, accelerated, through
the command line: `delaycomp realtime` against the simulator, `serve-*` errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from delaycomp.cli import app
from delaycomp.online import Controller, Plant
from delaycomp.realtime import (
    ControllerRecord,
    Link,
    PlantRecord,
    expected_u_index,
    record_paths,
    simulated_case,
)

ROOT = Path(__file__).resolve().parents[2]
#: a loop with the adaptive SP (RLS) and no design step: cheap to build in each process
SCENARIO = """
name: rt_small
time: {dt: 0.05, t_end: 15.0}
plant: {type: tf, num: [1.0], den: [1.0, 1.0]}
controller: {type: tf, num: [1.0, 1.0], den: [1.0, 0.0], discretization: tustin}
reference: {type: step}
delay: {type: constant, tau: 0.2}
analysis: {margins: false}
cases:
  adaptive_sp:
    compensators:
      - {type: adaptive_smith, tau_max: 0.5, sample_time: 0.05, forgetting: 0.995, p0: 100.0}
"""
STEPS = 301  # t_end / dt + 1
PERIOD = 0.01  # s: ×5


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("rt") / "rt_small.yaml"
    path.write_text(SCENARIO)
    return path


def _realtime(scenario: Path, out: Path, *extra: str) -> dict:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)}
    proc = subprocess.run([sys.executable, "-m", "delaycomp", "realtime", str(scenario),
                           "--case", "adaptive_sp", "--period", str(PERIOD), "--out", str(out),
                           "--json", "--quiet", *extra], capture_output=True, text=True,
                          env=env, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["ok"]
    assert doc["process_exit_codes"] == {"plant": 0, "controller": 0}
    return doc


def _check(doc: dict, out: Path, scenario: Path, m: int) -> None:
    rep = doc["report"]
    assert rep["steps"] == STEPS
    # timing cannot change these: each process's record replays exactly through fresh objects
    assert rep["replay"] == {"Plant": 0.0, "Controller": 0.0}
    files = record_paths(out, "adaptive_sp")
    assert {k: Path(v) for k, v in doc["files"].items()} == files
    p, c = PlantRecord.load(files["plant"]), ControllerRecord.load(files["controller"])
    held = p.u_index >= 0
    assert np.array_equal(p.u[held], c.u[p.u_index[held]])
    assert np.all(p.u[~held] == 0.0)
    # the simulator with the input delay + m·dt: equal up to the first step off the
    # schedule u(k − m), and everywhere when there was none
    y_sim = simulated_case(scenario, "adaptive_sp", extra_delay=m * 0.05)["y"]
    off = np.flatnonzero(p.u_index != expected_u_index(STEPS, m))
    assert rep["off_schedule"] == off.size
    last = off[0] if off.size else STEPS - 1
    np.testing.assert_allclose(p.y[:last + 1], y_sim[:last + 1], rtol=0, atol=1e-12)
    assert rep["simulated"]["exact_expected"] == (off.size == 0)
    if off.size == 0:
        assert rep["simulated"]["max_abs"] <= 1e-12
    else:
        assert rep["simulated"]["rms"] == pytest.approx(
            float(np.sqrt(np.mean((p.y - y_sim[:STEPS]) ** 2))), rel=1e-12)


def test_realtime_without_delay_equals_the_simulator(scenario, tmp_path):
    doc = _realtime(scenario, tmp_path)
    _check(doc, tmp_path, scenario, 0)
    assert doc["report"]["network_delay"] == "none"
    assert (tmp_path / "realtime_adaptive_sp.json").is_file()


def test_realtime_with_two_steps_of_delay_equals_the_simulator_with_tau_plus_0_1(scenario,
                                                                                tmp_path):
    doc = _realtime(scenario, tmp_path, "--network-delay", "0.1")
    _check(doc, tmp_path, scenario, 2)
    assert doc["report"]["network_delay_steps"] == 2
    assert doc["report"]["deadline_misses"] == STEPS


def test_serve_controller_without_a_plant_exits_1(scenario, tmp_path):
    res = CliRunner().invoke(app, ["serve-controller", str(scenario), "--connect-timeout",
                                   "0.3", "--out", str(tmp_path)])
    assert res.exit_code == 1, res.output
    assert "no plant said hello on UDP port" in res.output
    assert "Traceback" not in res.output


def test_serve_plant_without_a_controller_exits_1(scenario, tmp_path):
    with Link() as nobody:  # a bound port no one answers on
        port = nobody.port
        res = CliRunner().invoke(app, ["serve-plant", str(scenario), "--controller",
                                       f"127.0.0.1:{port}", "--connect-timeout", "0.3",
                                       "--out", str(tmp_path), "--json"])
    assert res.exit_code == 1, res.output
    assert f"no controller answered at 127.0.0.1:{port} within 0.3 s" in res.output
    assert '"exit_code": 1' in res.output


def test_the_step_objects_match_what_the_realtime_loop_assumes(scenario):
    # the loop's premise, checked on the objects it drives: alternating them is the simulator
    c, p = Controller.from_scenario(str(scenario)), Plant.from_scenario(str(scenario))
    y = np.empty(STEPS)
    for k in range(STEPS):
        y[k] = p.measure()
        p.apply(c.step(c.reference(), y[k]))
    np.testing.assert_allclose(y, simulated_case(scenario, None)["y"][:STEPS], rtol=0,
                               atol=1e-12)


def test_ctrl_c_exits_130_without_a_traceback(scenario, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)}
    port = tmp_path / "port"
    with subprocess.Popen([sys.executable, "-m", "delaycomp", "serve-controller",
                           str(scenario), "--port-file", str(port), "--out", str(tmp_path)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          env=env) as proc:
        give_up = time.monotonic() + 120
        while not port.exists() and proc.poll() is None and time.monotonic() < give_up:
            time.sleep(0.05)
        assert port.exists(), proc.stderr.read() if proc.stderr else ""
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert "Traceback" not in err
