"""The resource guard (issue 14, item 2): a case's memory footprint is estimated before anything
is allocated, bounds what a run really allocates, and an estimate over the limit is refused with
exit 2, naming the key path, the term and how to shrink it."""

from __future__ import annotations

import os
import re
import tracemalloc
from pathlib import Path

import pytest
from typer.testing import CliRunner

from delaycomp import simulate
from delaycomp.cli import app
from delaycomp.errors import ResourceError, ScenarioError
from delaycomp.loop import STANDARD_RECORD, LoopBuilder, build_case
from delaycomp.loop import footprint as fp
from delaycomp.runner import simulate_case
from delaycomp.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[2]

#: noise, a delay and an extra recorded signal: 300 001 steps, the per-step arrays dominate
NOISY = """
name: noisy
time: {dt: 0.01, t_end: 3000.0}
plant: {type: tf, num: [1.0], den: [1.0, 1.0]}
controller: {type: tf, num: [1.0, 1.0], den: [1.0, 0.0], discretization: tustin}
reference: {type: step}
delay: {type: constant, tau: 0.2}
noise: {type: uniform, amplitude: 0.01, hold: 0.05}
"""

#: an adaptive Smith predictor: an RLS element (P, θ history, delay lines) besides the grid
ADAPTIVE = """
name: adaptive
time: {dt: 0.05, t_end: 10000.0}
plant: {type: tf, num: [1.0], den: [1.0, 1.0]}
controller: {type: tf, num: [1.0, 1.0], den: [1.0, 0.0], discretization: tustin}
reference: {type: step}
delay: {type: constant, tau: 0.1}
compensators:
  - {type: adaptive_smith, tau_max: 0.2, model: {type: tf, num: [1.0], den: [1.0, 1.0]}}
"""

GIB = 2**30


def _bytes(text: str) -> float:
    """``57.4 GiB`` → bytes (the guard's own format)."""
    value, unit = text.split()
    return float(value) * {"B": 1, "KiB": 2**10, "MiB": 2**20, "GiB": 2**30, "TiB": 2**40}[unit]


def _needs(message: str) -> float:
    return _bytes(re.search(r"needs about ([0-9.]+ [KMGT]?i?B)", message).group(1))


@pytest.fixture
def no_allocation(monkeypatch):
    """Fail the test if a case is built, compiled or run (where the per-step arrays are
    allocated)."""
    def refuse(*_args, **_kwargs):
        raise AssertionError("the guard let a case be built")

    monkeypatch.setattr(LoopBuilder, "prepare", refuse)
    monkeypatch.setattr("delaycomp.runner.compile_diagram", refuse)
    monkeypatch.setattr("delaycomp.runner.run_compiled", refuse)


@pytest.mark.parametrize("text", [NOISY, ADAPTIVE], ids=["noise_delay", "adaptive_smith"])
def test_the_estimate_bounds_what_a_case_allocates_within_a_factor_two(text, cache_dir):
    case = next(iter(parse_scenario(text).cases.values()))
    simulate_case(case, cache_dir=cache_dir)  # designs and kernels warm: not counted
    built = build_case(case, cache_dir=cache_dir)
    estimate = fp.diagram_footprint(built.diagram, case, loops=len(built.loops)).total
    del built
    tracemalloc.start()
    try:
        simulate_case(case, cache_dir=cache_dir)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # measured by the allocator (NumPy reports its buffers to tracemalloc), not by the model
    assert peak > 20 * 2**20  # the per-step arrays dominate: the comparison means something
    assert peak <= estimate <= 2 * peak, (peak, estimate)
    # before the build, from the case alone: the same grid, records and delays
    before = fp.case_footprint(case).total
    assert before <= estimate
    if text is NOISY:  # nothing a compensator adds: the two agree
        assert before == estimate


def test_the_terms_follow_the_arrays_the_compiler_and_kernel_allocate(cache_dir):
    from delaycomp.sim import compile_diagram

    case = next(iter(parse_scenario(ADAPTIVE).cases.values()))
    built = build_case(case, cache_dir=cache_dir)
    terms = {t.name: t.nbytes for t in
             fp.diagram_footprint(built.diagram, case, loops=len(built.loops)).terms}
    c = compile_diagram(built.diagram)
    n = case.time.n_steps
    # the kernel's record array is (recorded signals, n_steps) float64
    assert terms["the recorded signals"] == len(c.record) * n * 8
    # the exogenous matrix is part of the per-step term
    assert terms["the time grid and per-step signals"] >= c.exo.nbytes + n * 8
    # the RLS stores: P, θ history (and its copy), delay lines
    r = c.rls
    assert terms["the RLS covariance"] >= 8 * (r.p_size + 2 * r.hist_size + r.buf_size)
    assert terms["the RLS covariance"] <= 2 * 8 * (r.p_size + 2 * r.hist_size + r.buf_size
                                                   + 8 * r.w_size)


def test_a_footprint_of_hundreds_of_gib_is_refused_before_allocation(no_allocation):
    # the 224 GiB (noise.hold=1e-9) by a route the schema allows: a µs step over 74.7 s
    # (7.47e7 steps) in the 14 cases of sp_baselines
    args = ["configs/sp_baselines.yaml", "--set", "time.dt=1e-6", "--set", "time.t_end=74.7"]
    sc = load_scenario(ROOT / args[0], overrides=["time.dt=1e-6", "time.t_end=74.7"])
    # independently: each case keeps at least its standard records and 5 exogenous signals
    lower = sum((len(STANDARD_RECORD) + 5) * c.time.n_steps * 8 for c in sc.cases.values())
    runner = CliRunner()
    tracemalloc.start()
    try:
        for command in (["validate"], ["validate", "--no-build"], ["run", "--no-plot"]):
            res = runner.invoke(app, [*command, str(ROOT / args[0]), *args[1:]])
            assert res.exit_code == 2, res.output
            assert "Traceback" not in res.output
            msg = res.stderr
            assert "--set time.t_end=74.7: time.t_end:" in msg
            assert "the time grid and per-step signals" in msg
            assert "use a larger time.dt or a shorter time.t_end" in msg
            assert "(--max-memory / max_memory)" in msg
            assert _needs(msg) >= lower
            assert _needs(msg) > 200 * GIB  # the order of magnitude
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 256 * 2**20  # nothing per-step was allocated


def test_a_huge_frequency_grid_is_refused_naming_n_omega(no_allocation):
    res = CliRunner().invoke(app, ["validate", "--no-build", str(ROOT / "configs/fig5_10.yaml"),
                                   "--fast", "--set", "analysis.n_omega=1000000000"])
    assert res.exit_code == 2, res.output
    assert "--set analysis.n_omega=1000000000: analysis.n_omega:" in res.stderr
    assert "use a smaller analysis.n_omega" in res.stderr
    # 1e9 frequencies: ω and L(jω) alone are 24 GB per case
    assert _needs(res.stderr) >= 3 * 24e9


def test_the_limit_is_an_option_and_the_key_has_its_line(no_allocation, tmp_path):
    cfg = tmp_path / "noisy.yaml"
    cfg.write_text(NOISY, encoding="utf-8")
    case = next(iter(load_scenario(cfg).cases.values()))
    need = fp.case_footprint(case).total
    runner = CliRunner()
    # just below the estimate: refused, at the line of t_end
    res = runner.invoke(app, ["run", str(cfg), "--max-memory", str(need - 1)])
    assert res.exit_code == 2, res.output
    lines = NOISY.splitlines()
    line = lines.index(next(s for s in lines if s.startswith("time:"))) + 1
    assert f"{cfg}:{line}: time.t_end:" in res.stderr
    assert f"limit {fp.format_size(need - 1)}" in res.stderr
    with pytest.raises(ResourceError, match=r"time\.t_end: scenario 'noisy'"):
        simulate(load_scenario(cfg), max_memory=need - 1)
    assert issubclass(ResourceError, ScenarioError)
    bad = runner.invoke(app, ["validate", str(cfg), "--max-memory", "lots"])
    assert bad.exit_code == 2
    assert "--max-memory" in bad.output
    assert "expected a size" in bad.output


def test_a_compensators_estimator_is_counted_once_built_before_it_compiles(cache_dir,
                                                                           monkeypatch):
    # 1802 taps (tau_max 90 s at the 50 ms rate) over a short run: P (n²) dominates
    sc = parse_scenario(ADAPTIVE.replace("t_end: 10000.0", "t_end: 100.0")
                        .replace("tau_max: 0.2", "tau_max: 90.0, algorithm: exact"))
    case = sc.cases["main"]
    before = fp.case_footprint(case).total
    built = build_case(case, cache_dir=cache_dir)
    after = fp.diagram_footprint(built.diagram, case, loops=len(built.loops)).total
    assert after > before
    limit = (before + after) // 2  # passes the case's estimate, not the built loop's

    def refuse(*_args, **_kwargs):
        raise AssertionError("compiled although over the limit")

    monkeypatch.setattr("delaycomp.runner.compile_diagram", refuse)
    with pytest.raises(ResourceError) as info:
        simulate(sc, cache_dir=cache_dir, max_memory=limit)
    msg = str(info.value)
    assert info.value.key == "compensators.0"
    assert "<string>:" in msg
    assert ": compensators.0: case 'main' needs about" in msg
    assert "the largest term is the RLS covariance" in msg
    assert "a slower estimator rate" in msg
    # independently: the covariance P of n = 1802 taps alone, 8 bytes a value
    assert _needs(msg) >= 1802 * 1802 * 8


def test_a_sweep_file_beyond_the_limit_is_refused_naming_sweep_n(no_allocation):
    cfg = ROOT / "configs/fig5_10.yaml"
    sc = load_scenario(cfg, overrides=["sweep.n=100000"])
    signals = [s for s in sc.raw["sweep"]["record"]["signals"] if s != "t"] \
        if "record" in sc.raw["sweep"] else None
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--dry-run", "-n", "100000",
                                   "--max-file-size", "1GiB"])
    assert res.exit_code == 2, res.output
    assert "sweep.n:" in res.stderr
    assert "(--max-file-size / max_file_size)" in res.stderr
    assert "fewer samples (sweep.n)" in res.stderr
    # independently: samples × stored values, every swept case
    m = re.search(r"([0-9,]+) samples × ([0-9]+) signal\(s\) × ([0-9,]+) values", res.stderr)
    n, k, per = (int(g.replace(",", "")) for g in m.groups())
    assert n == 100000
    if signals is not None:
        assert k == len(signals)
    steps = sc.cases["nominal"].time.n_steps
    every = sc.raw["sweep"].get("record", {}).get("every", 10)
    assert per == len(range(0, steps, every))
    assert _needs(res.stderr) >= len(sc.cases) * n * k * per * 8 * 0.99


@pytest.mark.parametrize(("text", "expected"), [
    ("4GiB", 4 * 2**30), ("500M", 500 * 10**6), ("1e9", 10**9), ("2.5 GB", 25 * 10**8),
    ("64kib", 64 * 1024), ("123", 123), (2048, 2048)])
def test_sizes_are_parsed(text, expected):
    assert fp.parse_size(text) == expected


@pytest.mark.parametrize("text", ["", "lots", "4 parsecs", "-1G", "0", "nan", True])
def test_bad_sizes_are_refused(text):
    with pytest.raises(ValueError, match="size"):
        fp.parse_size(text)


def test_the_default_limit_is_half_the_physical_memory(monkeypatch):
    phys = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    assert fp.default_memory_limit() == int(0.5 * phys)

    def unknown(name):
        raise ValueError(name)

    monkeypatch.setattr(os, "sysconf", unknown)
    assert fp.default_memory_limit() == int(0.5 * 8 * 2**30)


@pytest.mark.parametrize("fast", [False, True])
def test_every_shipped_config_fits_the_default_limit(fast):
    for cfg in sorted((ROOT / "configs").glob("*.yaml")):
        sc = load_scenario(cfg, fast=fast)
        total = fp.check_scenario(sc).total
        assert total < fp.default_memory_limit(), cfg


def test_the_optimisers_grid_is_counted_and_refused_before_the_design_runs(monkeypatch):
    # review of issue 14, finding 1: `approximation: optimise` allocates its own frequency grid
    def refuse(*_args, **_kwargs):
        raise AssertionError("the guard let the MP approximation be designed")

    monkeypatch.setattr("delaycomp.design.mp_approx.mp_approximation", refuse)
    cfg = str(ROOT / "configs/fig5_11.yaml")
    key = "cases.optimised.controller.optimise.n_omega"
    sc = load_scenario(cfg, overrides=[f"{key}=20000"])
    term = next(t for t in fp.scenario_footprint(sc).terms if "optimiser" in t.name)
    assert (term.case, term.key) == ("optimised", "controller.optimise.n_omega")
    # 20 000 points × (320 + 32 · 4 coefficients of degrees 2/1) B
    assert term.nbytes == 20000 * (16 * 20 + 32 * 4)
    need = fp.scenario_footprint(sc).total
    res = CliRunner().invoke(app, ["validate", cfg, "--set", f"{key}=20000",
                                   "--max-memory", str(need - 1)])
    assert res.exit_code == 2, res.output
    assert f"--set {key}=20000: {key}: " in res.stderr
    assert "the MP-approximation optimiser's grid" in res.stderr
    assert "use a smaller controller.optimise.n_omega" in res.stderr
    assert "Traceback" not in res.output


@pytest.mark.parametrize(("value", "expected"), [
    ("1e400", "expected a finite size"), ("1e-9", "at least 1 byte"), ("0", "at least 1 byte"),
])
def test_a_limit_must_be_finite_and_at_least_a_byte(value, expected):
    res = CliRunner().invoke(app, ["validate", "--no-build", str(ROOT / "configs/fig5_3.yaml"),
                                   "--max-memory", value])
    assert res.exit_code == 2, res.output
    assert "--max-memory" in res.output
    assert expected in res.output
    with pytest.raises(ValueError, match=expected):
        fp.parse_size(value)
    assert fp.parse_size("1") == 1
