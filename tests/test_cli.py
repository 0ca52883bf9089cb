"""The command line: exit codes and messages through Typer's CliRunner."""

from __future__ import annotations

import json
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from delaycomp.cli import app

ROOT = Path(__file__).resolve().parents[1]
BAD = sorted((ROOT / "tests" / "data" / "bad").glob("*.yaml"))

SMALL = """
name: small
time: {dt: 0.01, t_end: 2.0}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [2, 1], den: [1, 0]}
reference: {type: step}
delay: {type: constant, tau: 0.05}
metrics: {reference_case: fast}
cases:
  fast: {delay: {tau: 0}}
  slow: {}
"""


@pytest.fixture
def runner():
    return CliRunner()


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_broken_corpus_exits_2_naming_the_file(runner, path):
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2, res.output
    assert path.name in res.output
    assert "Traceback" not in res.output


def test_run_writes_traces_and_table(runner, tmp_path):
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    res = runner.invoke(app, ["run", str(cfg), "--out", str(tmp_path / "out"), "--no-plot"])
    assert res.exit_code == 0, res.output
    assert "fast" in res.output
    assert "slow" in res.output
    with h5py.File(tmp_path / "out" / "traces.h5") as f:
        assert set(f["cases"]) == {"fast", "slow"}
        assert f["cases/slow"].attrs["status"] == "ok"


def _signals(path: Path) -> dict[str, bytes]:
    with h5py.File(path) as f:
        return {f"{c}/{k}": f[f"cases/{c}/{k}"][()].tobytes()
                for c in f["cases"] for k in ("t", "r", "u", "y")}


def test_several_scenarios_are_all_checked_before_any_runs(runner, tmp_path):
    good = tmp_path / "small.yaml"
    good.write_text(SMALL)
    bad = tmp_path / "broken.yaml"
    bad.write_text(SMALL.replace("t_end: 2.0", "t_end: soon"))
    res = runner.invoke(app, ["run", str(good), str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "broken.yaml" in res.output
    assert "t_end" in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "o").exists()  # nothing ran


def test_several_scenarios_in_worker_processes_match_one_by_one(runner, tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text(SMALL.replace("name: small", "name: first"))
    b = tmp_path / "b.yaml"
    b.write_text(SMALL.replace("name: small", "name: second").replace("tau: 0.05", "tau: 0.1"))
    res = runner.invoke(app, ["run", str(a), str(b), "--jobs", "2", "--no-plot",
                              "--out", str(tmp_path / "pool")])
    assert res.exit_code == 0, res.output
    assert res.output.count("== ") == 2
    for name, cfg in (("first", a), ("second", b)):
        one = runner.invoke(app, ["run", str(cfg), "--no-plot", "--out",
                                  str(tmp_path / "one" / name)])
        assert one.exit_code == 0, one.output
        assert _signals(tmp_path / "pool" / name / "traces.h5") == _signals(
            tmp_path / "one" / name / "traces.h5")


def test_set_override_reaches_the_case(runner, tmp_path):
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    res = runner.invoke(app, ["run", str(cfg), "--out", str(tmp_path / "o"), "--no-plot",
                              "--set", "cases.slow.delay.tau=0.2"])
    assert res.exit_code == 0, res.output
    with h5py.File(tmp_path / "o" / "traces.h5") as f:
        assert f["cases/slow/tau"][0] == pytest.approx(0.2)


def test_bad_set_exits_2(runner, tmp_path):
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    res = runner.invoke(app, ["validate", str(cfg), "--set", "time.dtt=0.1"])
    assert res.exit_code == 2
    assert "did you mean 'dt'" in res.output


def test_missing_file_exits_2(runner, tmp_path):
    res = runner.invoke(app, ["validate", str(tmp_path / "nope.yaml")])
    assert res.exit_code == 2
    assert "nope.yaml" in res.output


def test_inspect_a_non_trace_exits_2(runner, tmp_path):
    f = tmp_path / "x.h5"
    f.write_text("not hdf5")
    res = runner.invoke(app, ["inspect", str(f)])
    assert res.exit_code == 2
    assert "x.h5" in res.output


def test_blocks_lists_every_family(runner):
    res = runner.invoke(app, ["blocks"])
    assert res.exit_code == 0
    for word in ("[signal]", "[lti]", "[delay]", "[noise]", "tower_trainer_60", "hinf_mixsyn",
                 "sinusoidal", "[s]"):
        assert word in res.output


def test_design_mp_approx_is_hurwitz_non_causal_and_beats_5_9(runner, tmp_path):
    import yaml

    out = tmp_path / "mp.yaml"
    res = runner.invoke(app, ["design", "mp-approx", "--starts", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "(5-9)" in res.output
    exported = yaml.safe_load(out.read_text())
    num, den = exported["num"], exported["den"]
    assert abs(num[0]) >= 0.1 - 1e-9                       # non-causal: s² term kept
    assert max(np.roots(num).real) < 0                     # checked on the roots: Hurwitz
    assert max(np.roots(den).real) < 0
    from delaycomp.design.mp_approx import THESIS_APPROXIMATIONS, score

    eq59 = THESIS_APPROXIMATIONS["5-9"]
    assert exported["cost"] < score(eq59.n_p, eq59.num, eq59.den)


def test_design_hinf_prints_margins_and_exports(runner, tmp_path):
    import yaml

    res = runner.invoke(app, ["design", "hinf", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "GM = 38.39 dB" in res.output
    data = yaml.safe_load((tmp_path / "hinf_controller.yaml").read_text())
    assert data  # and it loads back as an `ss` block of a scenario:
    from delaycomp.scenario import build_block

    ss = data["controller"]
    block = build_block("lti", {"type": "ss", "A": ss["A"], "B": ss["B"], "C": ss["C"],
                                "D": ss["D"]})
    assert block.system(None).nstates == 9


def test_two_scenarios_with_one_name_are_refused(runner, tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text(SMALL)
    b = tmp_path / "b.yaml"
    b.write_text(SMALL.replace("tau: 0.05", "tau: 0.1"))
    res = runner.invoke(app, ["run", str(a), str(b), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "b.yaml" in res.output
    assert "'small'" in res.output
    assert not (tmp_path / "o").exists()


def test_design_mp_approx_states_the_dc_error_as_a_magnitude_ratio(runner):
    """N_P = s − 3 (RHP zero at 3): the design's A(0) is more negative than N_P(0) = −3, so its
    magnitude is larger; the text says so, with the ratio A(0)/N_P(0), instead of a negative
    percentage that reads as "too small"."""
    import re

    res = runner.invoke(app, ["design", "mp-approx", "--num=-1,3", "--starts", "2"])
    assert res.exit_code == 0, res.output
    m = re.search(r"DC A\(0\) = (\S+) vs N_P\(0\) = (\S+) \(A\(0\)/N_P\(0\) = (\S+): \|A\(0\)\| "
                  r"(\S+) % (larger|smaller), (same|opposite) sign\)", res.output)
    assert m, res.output
    a0, np0, ratio, pct = (float(m.group(i)) for i in range(1, 5))
    assert np0 == -3.0
    assert ratio == pytest.approx(a0 / np0, rel=1e-3)
    assert pct == pytest.approx(abs(abs(a0 / np0) - 1.0) * 100.0, abs=0.01)
    assert m.group(5) == ("larger" if abs(a0) > abs(np0) else "smaller")
    assert m.group(6) == "same"
    # the thesis's (5-9) against its own N_P: |A(0)| = 10.43 is 16.2 % smaller than 12.45
    from delaycomp.design.mp_approx import dc_ratio_text

    assert dc_ratio_text(-10.431, -12.449) == ("A(0)/N_P(0) = 0.8379: |A(0)| 16.21 % smaller, "
                                               "same sign")
    assert dc_ratio_text(1.0, -2.0).endswith("|A(0)| 50.00 % smaller, opposite sign")


UNSTABLE = """
name: routh
time: {dt: 0.01, t_end: 100.0}
plant: {type: tf, num: [1], den: [1, 2, 1, 0]}
controller: {type: tf, num: [10], den: [1, 10]}
reference: {type: step}
delay: {type: constant, tau: 0.0}
divergence: {bound: 1000.0}
cases:
  k1: {}
  k3: {controller: {num: [30]}}
"""


def _row(output: str, case: str) -> str:
    return next(line for line in output.splitlines() if line.startswith(case + " "))


def test_run_table_prints_no_margins_for_an_unstable_loop(runner, tmp_path):
    """k·10/((s + 10)·s(s + 1)²): s⁴ + 12s³ + 21s² + 10s + 10k is stable for k < 1.68
    (Routh); k = 3 has a right half-plane pair. Checked against python-control."""
    import control

    cfg = tmp_path / "routh.yaml"
    cfg.write_text(UNSTABLE)
    res = runner.invoke(app, ["run", str(cfg), "--out", str(tmp_path / "o"), "--no-plot"])
    assert res.exit_code == 0, res.output
    head = next(line for line in res.output.splitlines() if line.startswith("case "))
    cols = [h.strip() for h in head.split("  ") if h.strip()]
    for col in ("stable", "margins", "diverged at", "growth 1/s", "pole 1/s", "peak |y|",
                "max y", "min y"):
        assert col in cols, col
    ok, bad = _row(res.output, "k1"), _row(res.output, "k3")
    plant = control.tf([1.0], [1, 2, 1, 0])
    gm, pm, _, _ = control.margin(control.tf([10.0], [1, 10]) * plant)
    assert f"GM {20 * np.log10(gm):.2f} dB, PM {pm:.2f}°" in ok
    assert "unstable" not in ok
    assert " yes " in ok
    assert "unstable (Z = 2)" in bad
    assert " no " in bad
    assert "GM" not in bad  # no margin numbers beside it
    # the divergence time with its bound, and the loop's growth rate two ways
    assert re.search(r"\d+(\.\d+)? s \(\|[a-z_]+\| > 1000\)", bad)
    poles = control.feedback(control.tf([30.0], [1, 10]) * plant, 1).poles()
    assert int(np.sum(poles.real > 0)) == 2
    sigma = max(poles.real)
    assert f"{sigma:.3g}±" in bad
    # the trace says the same
    with h5py.File(tmp_path / "o" / "traces.h5") as f:
        m = f["cases/k3/margins"].attrs
        assert m["unstable_poles"] == 2
        assert not m["stable"]
        assert m["max_real_pole"] == pytest.approx(sigma, abs=1e-9)
        assert f["cases/k3"].attrs["divergence_bound"] == 1000.0
        metrics = json.loads(f["cases/k3"].attrs["metrics_json"])
    # the run is the sampled loop (both blocks ZOH at 10 ms): it grows at ln|z|/dt of that
    # loop's poles, within 4 % of the continuous σ
    dt = 0.01
    sampled = control.feedback(control.c2d(control.tf([30.0], [1, 10]), dt, "zoh")
                               * control.c2d(plant, dt, "zoh"), 1).poles()
    rate = float(np.max(np.log(np.abs(sampled)))) / dt
    assert rate == pytest.approx(sigma, rel=0.04)
    assert metrics["growth_rate"] == pytest.approx(rate, rel=2e-3)
    assert metrics["peak"] == max(metrics["max_y"], -metrics["min_y"])


@pytest.mark.parametrize("command", [["run"], ["sweep", "--dry-run"]])
def test_an_out_folder_under_a_file_is_refused_like_a_file(tmp_path, command):
    # review of issue 14, finding 10: no folder can be made under a regular file
    afile = tmp_path / "afile"
    afile.write_text("not a folder", encoding="utf-8")
    cfg = str(ROOT / ("configs/fig5_4.yaml" if command[0] == "sweep" else "configs/fig5_3.yaml"))
    for out in (afile, afile / "sub" / "deeper"):
        res = CliRunner().invoke(app, [*command, cfg, "--fast", "--out", str(out)])
        assert res.exit_code == 2, res.output
        assert "Invalid value for '--out'" in res.output
        assert "Traceback" not in res.output
    assert afile.read_text(encoding="utf-8") == "not a folder"


def test_run_scenario_under_a_file_raises_a_trace_error(tmp_path):
    from delaycomp.api import run_scenario
    from delaycomp.errors import DelaycompError, TraceError

    afile = tmp_path / "afile"
    afile.write_text("", encoding="utf-8")
    with pytest.raises(TraceError, match="expected a folder") as err:
        run_scenario(ROOT / "configs/fig5_3.yaml", fast=True, out_dir=afile / "sub", plot=False)
    assert isinstance(err.value, DelaycompError)
