"""The scripts in examples/ run, each in a fresh interpreter as a user would run it, writing
only into a temporary folder."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: script → lines its output must contain (what the example is there to show).
EXPECTED = {
    "smith_predictor.py": ["max |y_smith(t) - y_no_delay(t - tau)| = 0.00e+00",
                           "outputs: ['y', 'u'] inputs: ['r', 'd']"],
    "nmp_dob_design.py": ["RHP zeros: [2.0]", "inner loop: GM 6.01 dB", "stable",
                          "nmp_dob  after the disturbance"],
    "plot_traces_pandas.py": ["units: {'t': 's'", "dataset: {'case': 2, 't': 501}"],
    "online_loop.py": ["steps: 1201, dt = 0.05 s, delay estimate at t = 60 s: 10.00 s",
                       "max |u - u_sim| = 0.00e+00, max |y - y_sim| = 0.00e+00"],
    # timing-independent lines only: misses and jitter depend on the machine's load
    "realtime_loop.py": ["fig6_9 / adaptive_sp: 60 s of loop time at a 5 ms period",
                         "replay of the recorded inputs through a fresh Plant: max |Δ| = 0\n",
                         "replay of the recorded inputs through a fresh Controller: max |Δ| = "
                         "0\n", "vs the simulator (adaptive_sp)"],
}
#: script → its arguments: the real-time example runs accelerated (×10: 6 s, not 60)
ARGS = {"realtime_loop.py": ["--speed", "10"]}


def _repo_state() -> str:
    # what a script could leave in the checkout: anything new under results/ or examples/
    return subprocess.run(["git", "status", "--porcelain", "--ignored", "--", "results",
                           "examples"], cwd=ROOT, capture_output=True, text=True,
                          check=False).stdout


def test_every_example_is_tested():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(EXPECTED)


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_example_runs(script, tmp_path):
    before = _repo_state()
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg", "DELAYCOMP_CACHE": str(tmp_path / "cache"),
           "DELAYCOMP_EXAMPLE_OUT": str(out),
           "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH"))
                                         if p)}
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), *ARGS.get(script, [])],
                          cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    for fragment in EXPECTED[script]:
        assert fragment in proc.stdout, proc.stdout
    assert _repo_state() == before
    if script == "plot_traces_pandas.py":
        assert (out / "traces.h5").is_file()
        assert (out / "y_u.png").stat().st_size > 0
    if script == "nmp_dob_design.py":
        _check_dob_estimate(proc.stdout)
    if script == "realtime_loop.py":
        assert (out / "realtime_adaptive_sp_plant.npz").is_file()
        assert (out / "realtime_adaptive_sp.json").is_file()


def _check_dob_estimate(stdout: str) -> None:
    """The NMP-DOB's estimate at rest is d + r·(1/Pm(0) − 1/P(0)), not d: the printed estimate
    equals the printed theory to 1e-3, and that theory follows from the printed DC mismatch."""
    est = re.search(r"DOB estimate d_hat at t = 50 s: ([\d.]+) \(at rest: it moved ([\d.e+-]+)"
                    r" in the last 5 s\); theory d \+ r·\(1/Pm\(0\) − 1/P\(0\)\) = .* = "
                    r"([\d.]+), not d = 0\.5", stdout)
    assert est, stdout
    estimate, moved, theory = float(est[1]), float(est[2]), float(est[3])
    assert moved < 1e-4  # settled: the run is long enough for the theory to apply
    assert estimate == pytest.approx(theory, abs=1e-3)
    dc = re.search(r"N_approx\(0\)/\(D_approx\(0\)·N_P\(0\)\) = ([\d.]+): P\(0\) = 2,", stdout)
    assert dc, stdout
    p0, r, d = 2.0, 1.0, 0.5  # P(0) = 6/3; a unit step reference; the 0.5 input step
    assert theory == pytest.approx(d + r * (1.0 / (p0 * float(dc[1])) - 1.0 / p0), abs=1e-3)
    assert abs(theory - d) > 0.1  # the mismatch is no rounding: the estimate is not d
