"""The real-time commands' usage errors: exit 2 and one line, before any process starts."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from delaycomp.cli import app

SMALL = """
name: small
time: {dt: 0.05, t_end: 2.0}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [2, 1], den: [1, 0]}
reference: {type: step}
delay: {type: constant, tau: 0.1}
cases:
  slow: {}
  fast: {delay: {tau: 0}}
"""


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path


@pytest.mark.parametrize(("args", "message"), [
    (["realtime", "{f}", "--case", "nope"], "--case: no case 'nope', expected one of slow, fast"),
    (["realtime", "{f}"], "--case: the scenario has 2 cases (slow, fast); name one"),
    (["realtime", "{f}", "--case", "slow", "--period", "0"], "expected finite and > 0, found 0"),
    (["realtime", "{f}", "--case", "slow", "--period", "inf"],
     "expected finite and > 0, found inf"),
    (["serve-controller", "{f}", "--case", "slow", "--connect-timeout", "1e400"],
     "expected finite and > 0, found inf"),
    (["realtime", "{f}", "--case", "slow", "--period", "0.01", "--speed", "2"],
     "give --period or --speed, not both"),
    (["realtime", "{f}", "--case", "slow", "--steps", "5", "--t-end", "1"],
     "give --steps or --t-end, not both"),
    (["realtime", "{f}", "--case", "slow", "--network-delay", "0.1",
      "--network-delay-profile", "{type: constant, tau: 0.1}"],
     "give --network-delay or --network-delay-profile, not both"),
    (["realtime", "{f}", "--case", "slow", "--network-delay-profile", "{type: sine}"],
     "--network-delay-profile"),
    (["serve-plant", "{f}", "--case", "slow", "--controller", "localhost"],
     "--controller: expected HOST:PORT with a port in 1…65535, found 'localhost'"),
    (["serve-plant", "{f}", "--case", "slow", "--controller", ":1", "--deadline", "1.5"],
     "expected in (0, 1), found 1.5"),
    (["serve-controller", "{f}", "--case", "slow", "--connect-timeout", "-1"],
     "expected finite and > 0, found -1"),
])
def test_usage_errors_exit_2_with_one_message(scenario, args, message):
    res = CliRunner().invoke(app, [str(scenario) if a == "{f}" else a for a in args])
    assert res.exit_code == 2, res.output
    assert message in res.output
    assert "Traceback" not in res.output


def test_every_real_time_command_has_json_and_quiet():
    for command in ("realtime", "serve-plant", "serve-controller"):
        res = CliRunner().invoke(app, [command, "--help"])
        assert res.exit_code == 0
        assert "--json" in res.output
        assert "--quiet" in res.output
