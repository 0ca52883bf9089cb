"""docs/extending.md is real: a package outside delaycomp/ (tests/plugins/delaycomp_toy, with its
own distribution metadata) registers a compensator through the entry-point group
``delaycomp.blocks``, and a scenario runs it — no file of delaycomp/ knows it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from delaycomp.api import simulate
from delaycomp.scenario import parse_scenario
from delaycomp.traces import read_traces

ROOT = Path(__file__).resolve().parents[1]
PLUGINS = ROOT / "tests" / "plugins"

SCENARIO = """
name: toy_fsp
time: {dt: 0.01, t_end: 40}
plant: {type: tf, num: [1], den: [10, 1]}
controller: {type: tf, num: [2, 0.4], den: [1, 0], discretization: tustin}
delay: {type: constant, tau: 5}
compensators: [{type: COMPENSATOR}]
record: {signals: [t, r, u, y, y_meas, EXTRA]}
analysis: {margins: false}
"""


def _cli(*args, cwd):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(PLUGINS), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "delaycomp.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, check=False)


def test_a_plugin_compensator_runs_in_a_scenario(tmp_path):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(SCENARIO.replace("COMPENSATOR", "filtered_smith, t_f: 2.0")
                   .replace("EXTRA", "filtered_smith/correction"), encoding="utf-8")
    listed = _cli("blocks", cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "filtered_smith: filtered Smith predictor" in listed.stdout
    ran = _cli("run", str(cfg), "--out", str(tmp_path / "out"), "--no-plot", cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    toy = read_traces(tmp_path / "out" / "traces.h5").cases["main"]
    assert toy.status == "ok"
    assert toy.attrs["design"]["filtered_smith"]["tau_model"] == 5.0
    # with an exact model and delay the filter sees no model error: the loop is the classical
    # Smith predictor's (eq. 3-2), whatever F is
    smith = simulate(parse_scenario(SCENARIO.replace("COMPENSATOR", "smith")
                                    .replace("EXTRA", "smith/y_hat"))).cases["main"]
    assert np.max(np.abs(toy.signals["filtered_smith/correction"])) < 1e-9
    np.testing.assert_allclose(toy.signals["y"], smith.signals["y"], atol=1e-9)
    assert abs(toy.signals["y"][-1] - 1.0) < 0.02  # and it tracks the step


def test_without_the_plugin_the_block_is_unknown(tmp_path):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(SCENARIO.replace("COMPENSATOR", "filtered_smith").replace(", EXTRA", ""),
                   encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-m", "delaycomp.cli", "validate", str(cfg)],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
                         check=False)
    assert out.returncode == 2
    assert "unknown compensator block 'filtered_smith'" in out.stderr


def test_a_plugin_figure_kind_draws_from_the_trace_file(tmp_path):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(SCENARIO.replace("COMPENSATOR", "filtered_smith").replace(", EXTRA", "")
                   + "figure: {kind: error_band, band: 0.05, title: tracking error}\n",
                   encoding="utf-8")
    bad = _cli("validate", "--set", "figure.band=-1", str(cfg), cwd=tmp_path)
    assert bad.returncode == 2
    assert "figure.band" in bad.stderr  # the kind's own option, validated by its model
    ran = _cli("run", str(cfg), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    assert (tmp_path / "out" / "toy_fsp.png").stat().st_size > 0
    env = {**os.environ, "PYTHONPATH": str(PLUGINS)}
    probe = subprocess.run(
        [sys.executable, "-c", "import json, sys; from delaycomp.figures import figure_data; "
         "d = figure_data(sys.argv[1]); print(json.dumps([[ln['role'], float(ln['y'][0])] "
         "for ln in d['lines']]))", str(tmp_path / "out" / "traces.h5")],
        env=env, capture_output=True, text=True, timeout=300, check=False)
    assert probe.returncode == 0, probe.stderr
    roles = json.loads(probe.stdout)
    assert roles[0] == ["trace", 1.0]  # e(0) = r − y = 1 − 0
    assert roles[1:] == [["reference", 0.05], ["reference", -0.05]]
