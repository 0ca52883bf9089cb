"""`delaycomp sweep`: definitions, determinism (workers, Dask, resume), divergence, margins."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from delaycomp.api import run_sweep
from delaycomp.cli import app
from delaycomp.errors import ScenarioError, SweepError, TraceError
from delaycomp.sweeps.study import load_sweep
from delaycomp.traces import read_sweep

ROOT = Path(__file__).resolve().parents[2]

SMALL = """
name: small_sweep
time: {dt: 0.01, t_end: 3.0}
plant: {type: tf, num: [2], den: [1, 3, 2]}
controller: {type: tf, num: [1.5, 1], den: [1, 0]}
reference: {type: step}
noise: {type: uniform, amplitude: 1.0e-3}
sweep:
  n: 12
  seed: 5
  parameters:
    delay.tau: {dist: uniform, low: 0.0, high: 0.2}
    noise.seed: {dist: seed}
  record: {signals: [y, u], every: 5}
cases:
  a: {}
  b: {controller: {num: [3, 1]}}
"""

DIVERGING = """
name: diverging
time: {dt: 0.005, t_end: 4.0}
plant: {type: tf, num: [1], den: [1, 1]}
controller: {type: tf, num: [20], den: [1]}
divergence: {bound: 1.0e3}
sweep:
  n: 16
  seed: 1
  uncertainty: null
  parameters:
    delay.tau: {dist: uniform, low: -0.1, high: 0.6}
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _arrays(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of the sweep group (what must be identical between runs)."""
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f["sweep"].visititems(visit)
    return out


def _assert_same(a: Path, b: Path) -> None:
    x, y = _arrays(a), _arrays(b)
    assert sorted(x) == sorted(y)
    for k in x:
        if x[k].dtype.kind in "fc":
            # bitwise: the same bytes, NaN included
            assert x[k].tobytes() == y[k].tobytes(), k
        else:
            assert np.array_equal(x[k], y[k]), k


@pytest.fixture(scope="module")
def small_serial(tmp_path_factory):
    d = tmp_path_factory.mktemp("serial")
    cfg = _write(d, SMALL)
    res = run_sweep(cfg, out_dir=d / "out", workers=1, plot=False)
    return cfg, res


# ---------------------------------------------------------------------------------------------
# the file
# ---------------------------------------------------------------------------------------------

def test_time_sweep_file_holds_samples_parameters_status_and_definition(small_serial):
    _cfg, res = small_serial
    assert res.complete
    assert res.path.name == "sweep.h5"
    data = read_sweep(res.path)
    assert data.kind == "time"
    assert data.n == 12
    assert data.complete
    assert data.done.all()
    assert set(data.parameters) >= {"delay.tau", "noise.seed", "plant.num.0", "plant.den.0"}
    assert np.all((data.parameters["delay.tau"] >= 0) & (data.parameters["delay.tau"] <= 0.2))
    seeds = data.parameters["noise.seed"]
    assert np.array_equal(seeds, np.round(seeds))
    assert len(set(seeds)) == 12
    # ±10 % uniform on every nonzero plant coefficient (relative δ stored)
    assert data.parameter_info["plant.den.1"]["relative"]
    assert np.all(np.abs(data.parameters["plant.den.1"]) <= 0.1)
    for name in ("a", "b"):
        c = data.cases[name]
        assert list(c.status) == ["ok"] * 12
        assert c.signals["y"].shape == (12, len(range(0, 301, 5)))
        np.testing.assert_allclose(c.t, np.arange(0, 301, 5) * 0.01)
        assert np.allclose(c.plant_den[:, 1] / 3.0 - 1.0, data.parameters["plant.den.1"])
        assert np.all(np.isfinite(c.metrics["iae"]))
    with h5py.File(res.path, "r") as f:
        assert "delay.tau" in f["sweep"].attrs["definition_yaml"]
        assert f.attrs["format"] == "delaycomp-traces"  # `plot`/`inspect` read it
        assert set(f["cases"]) == {"a", "b"}  # the nominal runs
    assert "small_sweep" in res.summary["scenario"]


def test_one_and_two_workers_give_identical_files(small_serial, tmp_path):
    cfg, serial = small_serial
    par = run_sweep(cfg, out_dir=tmp_path / "par", workers=2, plot=False)
    _assert_same(serial.path, par.path)


def test_dask_local_cluster_gives_the_local_result(small_serial, tmp_path, local_cluster):
    distributed = pytest.importorskip("distributed")
    cfg, serial = small_serial
    with local_cluster(n_workers=2, threads_per_worker=1, processes=False) as cluster, \
            distributed.Client(cluster) as client:
        res = run_sweep(cfg, out_dir=tmp_path / "dask", scheduler=client, plot=False)
    _assert_same(serial.path, res.path)


def test_resume_after_an_interrupt_equals_one_run(small_serial, tmp_path):
    cfg, serial = small_serial
    out = tmp_path / "resumed"
    part = run_sweep(cfg, out_dir=out, workers=1, plot=False, stop_after=5,
                     overrides=["sweep.chunk=2"])
    assert not part.complete
    assert part.path.name == ".sweep.h5.partial"
    assert not (out / "sweep.h5").exists()
    assert 5 <= int(read_sweep(part.path).done.sum()) < 12
    # another chunk size (or number of workers) may finish the job
    rest = run_sweep(cfg, out_dir=out, workers=1, plot=False, resume=True,
                     overrides=["sweep.chunk=3"])
    assert rest.complete
    assert rest.computed == 12 - part.computed
    assert not part.path.exists()
    a, b = _arrays(serial.path), _arrays(rest.path)
    for k in a:
        if k != "done":
            assert a[k].tobytes() == b[k].tobytes() if a[k].dtype.kind in "fc" \
                else np.array_equal(a[k], b[k]), k


def test_resume_refuses_a_partial_file_of_another_definition(tmp_path):
    cfg = _write(tmp_path, SMALL)
    run_sweep(cfg, out_dir=tmp_path / "o", workers=1, plot=False, stop_after=2,
              overrides=["sweep.chunk=2"])
    with pytest.raises(SweepError, match="different definition"):
        run_sweep(cfg, out_dir=tmp_path / "o", workers=1, plot=False, resume=True,
                  overrides=["sweep.seed=6"])


def test_diverging_and_failing_samples_are_recorded_and_the_sweep_goes_on(tmp_path):
    res = run_sweep(_write(tmp_path, DIVERGING), out_dir=tmp_path / "o", workers=1)
    data = read_sweep(res.path)
    c = data.cases["main"]
    tau = data.parameters["delay.tau"]
    assert res.complete
    assert set(c.status) <= {"ok", "diverged", "error"}
    err = c.status == "error"
    assert np.array_equal(err, tau < 0)  # a negative delay is refused, the others still run
    assert all("tau" in r for r in c.reason[err])
    div = c.status == "diverged"
    assert div.sum() >= 3
    assert np.all(tau[div] > 0.079)
    assert all(r.startswith("diverged at t =") for r in c.reason[div])
    assert np.all(np.isfinite(c.diverged_at[div]))
    assert np.all(np.isnan(c.diverged_at[~div]))
    assert res.summary["cases"]["main"]["diverged"] == int(div.sum())
    assert res.summary["cases"]["main"]["error"] == int(err.sum())
    assert res.figures
    assert res.figures[0].exists()


# ---------------------------------------------------------------------------------------------
# frequency sweeps (figs 5.4, 5.8)
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fig5_4(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig5_4")
    return run_sweep(ROOT / "configs" / "fig5_4.yaml", out_dir=out, n=12)


def test_fig5_4_batched_margins_match_loop_margins_per_sample(fig5_4):
    from delaycomp.analysis.margins import loop_margins
    from delaycomp.loop import build_case
    from delaycomp.sweeps.samples import case_for_sample

    data = read_sweep(fig5_4.path)
    c = data.cases["nominal"]
    assert c.attrs["method"] == "batched"
    assert c.attrs["stability"] == "eigenvalues"
    plan = fig5_4.plan
    cp = plan.case("nominal")
    for i in (0, 3, 7, 11):
        case, num, _den = case_for_sample(plan, cp, i)
        np.testing.assert_array_equal(num, c.plant_num[i])
        spec = build_case(case).loops["main"]
        m = loop_margins(spec.system, delay=spec.delay)
        assert abs(c.margins.gm_db[i] - m.gm_db) < 1e-3
        assert abs(c.margins.pm_deg[i] - m.pm_deg) < 1e-3
        assert bool(c.margins.stable[i]) == m.stable


def test_fig5_4_figure_is_a_nyquist_overlay_from_the_file(fig5_4):
    from delaycomp.figures import figure_data

    data = figure_data(fig5_4.path)
    roles = [ln["role"] for ln in data["lines"]]
    assert roles.count("sample") == 2 * 12
    assert roles.count("nominal") == 2
    assert {"critical_point", "unit_circle", "histogram"} <= set(roles)
    assert [a["id"] for a in data["axes"]] == ["nyquist", "gm_hist", "pm_hist"]
    assert "unstable" in data["title"]
    assert [p.suffix for p in fig5_4.figures] == [".png", ".pdf"]


def test_nominal_sample_reproduces_the_fig5_3_margins(tmp_path):
    res = run_sweep(ROOT / "configs" / "fig5_4.yaml", out_dir=tmp_path, n=2, plot=False,
                    overrides=["sweep.uncertainty.relative=0"])
    c = read_sweep(res.path).cases["nominal"]
    # README: GM 38.39 dB at 12.0 rad/s, PM 76.26° at 0.445 rad/s (thesis 38.5 dB, 76.1°)
    np.testing.assert_allclose(c.margins.gm_db, 38.39, atol=0.01)
    np.testing.assert_allclose(c.margins.pm_deg, 76.26, atol=0.01)
    with h5py.File(res.path, "r") as f:
        m = f["cases/nominal/margins"].attrs
        assert abs(m["gm_db"] - c.margins.gm_db[0]) < 1e-3
        assert abs(m["pm_deg"] - c.margins.pm_deg[0]) < 1e-3


def test_fig5_8_perturbs_the_real_plant_of_the_dob_inner_loop(tmp_path):
    res = run_sweep(ROOT / "configs" / "fig5_8.yaml", out_dir=tmp_path, n=6, plot=False)
    data = read_sweep(res.path)
    c = data.cases["real_plant"]
    assert c.attrs["loop"] == "dob_inner"
    assert c.attrs["method"] == "batched"
    assert "Pm" in c.attrs["factor"]
    assert len(set(np.round(c.margins.gm_db, 6))) == 6  # every plant gives its own loop
    frozen = res.plan.case("real_plant").spec["compensators"][0]
    assert frozen["model"]["type"] == "tower_trainer_60"
    assert frozen["q_num"] is not None


def test_a_smith_predictors_main_loop_is_analysed_per_sample_as_built(tmp_path):
    # the SP's `main` is its real loop K·[P_i·e^(−sτ) + P_m·(1 − e^(−sτ))] with the nominal
    # model P_m pinned: no factor of the plant, so each sample is analysed as built — neither
    # as P_i·K (what the batched path would take) nor as the ideal K·P_m (the nominal margins)
    import control

    from delaycomp.analysis import DelaySum, loop_margins

    cfg = _write(tmp_path, """
time: {dt: 0.01, t_end: 20}
plant: {type: tf, num: [1], den: [2, 1]}
controller: {type: tf, num: [1, 0.5], den: [1, 0], discretization: tustin}
delay: {type: constant, tau: 1}
compensators: [smith]
sweep: {kind: frequency, n: 5, uncertainty: {relative: 0.3}}
""")
    res = run_sweep(cfg, out_dir=tmp_path / "o", plot=False)
    c = read_sweep(res.path).cases["main"]
    assert c.attrs["method"] == "per-sample"
    with h5py.File(res.path, "r") as f:  # the nominal run's analysis, stored beside them
        pm0 = f["cases/main/margins"].attrs["pm_deg"]
    assert len(set(np.round(c.plant_den[:, 0], 9))) == 5  # the plants did differ
    K = control.tf([1.0, 0.5], [1.0, 0.0])
    Pm = control.tf([1.0], [2.0, 1.0])
    want = [loop_margins(DelaySum([(K * control.tf(c.plant_num[i], c.plant_den[i]), 1.0),
                                   (K * Pm, 0.0), (-K * Pm, 1.0)])).pm_deg
            for i in range(5)]
    # (the built loop is a state-space series, ours transfer functions: their roots agree to
    # ~1e-8)
    np.testing.assert_allclose(c.margins.pm_deg, want, rtol=1e-6)
    assert np.ptp(c.margins.pm_deg) > 1.0  # the model error moves the real loop's margins
    assert loop_margins(K * Pm).pm_deg == pytest.approx(pm0, abs=1e-9)  # nominal: P = P_m


def test_the_controller_is_designed_once_not_per_sample(tmp_path, monkeypatch):
    import delaycomp.design.hinf as hinf

    calls = []
    real = hinf.design_mixsyn
    monkeypatch.setattr(hinf, "design_mixsyn", lambda *a, **k: calls.append(a) or real(*a, **k))
    run_sweep(ROOT / "configs" / "fig5_9.yaml", out_dir=tmp_path, n=3, workers=1, plot=False,
              overrides=["time.t_end=5", "sweep.cases=[controller]"])
    assert len(calls) == 1


# ---------------------------------------------------------------------------------------------
# definitions and errors
# ---------------------------------------------------------------------------------------------

def test_grid_studies_cross_every_axis_with_n_samples_each(tmp_path):
    text = SMALL.replace("""  parameters:
    delay.tau: {dist: uniform, low: 0.0, high: 0.2}
    noise.seed: {dist: seed}
""", """  n: 2
  grid:
    delay: {tau: [0.0, 0.1, 0.2]}
    uncertainty: [0.0, 0.2]
""").replace("  n: 12\n", "")
    _sc, plan = load_sweep(_write(tmp_path, text))
    assert plan.n == 12
    assert plan.grid_names == ("delay.tau", "uncertainty")
    col = {p.name: k for k, p in enumerate(plan.parameters)}
    np.testing.assert_array_equal(plan.values[:, col["delay.tau"]],
                                  np.repeat([0.0, 0.1, 0.2], 4))
    level = plan.values[:, col["uncertainty.relative"]]
    np.testing.assert_array_equal(level, np.tile(np.repeat([0.0, 0.2], 2), 3))
    delta = plan.values[:, col["plant.den.1"]]
    assert np.all(delta[level == 0] == 0)
    assert np.all(np.abs(delta[level > 0]) <= 0.2)


def test_identical_samples_are_simulated_once_and_stored_for_each(tmp_path, monkeypatch):
    from delaycomp.sweeps import samples

    text = SMALL.replace("""  parameters:
    delay.tau: {dist: uniform, low: 0.0, high: 0.2}
    noise.seed: {dist: seed}
""", """  n: 3
  grid:
    uncertainty: [0.0, 0.2]
""").replace("  n: 12\n", "")
    cfg = _write(tmp_path, text)
    simulated = []
    real = samples.time_sample
    monkeypatch.setattr(samples, "time_sample",
                        lambda plan, cp, i: simulated.append(i) or real(plan, cp, i))
    res = run_sweep(cfg, out_dir=tmp_path / "out", workers=1, plot=False)
    # u = 0: the 3 samples are the nominal plant (one simulation); u = 0.2: 3 distinct plants
    assert sorted(set(simulated)) == [0, 3, 4, 5]
    data = read_sweep(res.path)
    for cp in res.plan.cases:
        c = data.cases[cp.name]
        assert np.all(c.status == "ok")
        again = real(res.plan, cp, 2)["metrics"]  # a copy, simulated on its own
        for k in ("iae", "peak"):
            m = np.asarray(c.metrics[k])
            assert m[0] == m[1] == m[2] == again[k]
            assert len(set(m[3:].tolist())) == 3


def test_set_and_n_override_the_sweep(tmp_path):
    cfg = _write(tmp_path, SMALL)
    _sc, plan = load_sweep(cfg, n=3, overrides=["sweep.parameters.delay.tau.high=0.5",
                                                "sweep.uncertainty=null"])
    assert plan.n == 3
    assert [p.name for p in plan.parameters] == ["delay.tau", "noise.seed"]
    assert plan.config.parameters["delay.tau"].high == 0.5
    _sc, fast = load_sweep(ROOT / "configs" / "fig5_4.yaml", fast=True)
    assert fast.n == 20


def test_samples_do_not_depend_on_n(tmp_path):
    cfg = _write(tmp_path, SMALL)
    a = load_sweep(cfg, n=4)[1].values
    b = load_sweep(cfg, n=8)[1].values
    # SeedSequence(seed).spawn(n)[i] is the same stream for any n ≥ i + 1
    np.testing.assert_array_equal(a, b[:4])


@pytest.mark.parametrize(("override", "key", "fragment"), [
    ("sweep.nn=3", "sweep.nn", "did you mean 'n'"),
    ("sweep.n=0", "sweep.n", ">= 1"),
    ("sweep.kind=freq", "sweep.kind", "expected"),
    ("sweep.parameters.delay.tua={dist: uniform, low: 0, high: 1}",
     "sweep.parameters.delay.tua", "no key 'tua'; did you mean 'tau'"),
    ("sweep.parameters.delay.tau.low=0.5", "sweep.parameters.delay.tau.low",
     "must be smaller than high"),
    ("sweep.parameters.disturbance.amplitude={dist: uniform, relative: 0.1}",
     "sweep.parameters.disturbance.amplitude", "null in this case"),
    ("sweep.parameters.name={dist: uniform, low: 0, high: 1}", "sweep.parameters.name",
     "not a per-case key"),
    ("sweep.parameters.plant.den.7={dist: uniform, relative: 0.1}",
     "sweep.parameters.plant.den.7", "no index 7"),
    ("sweep.cases=[a, c]", "sweep.cases.1", "no case named 'c'"),
    ("sweep.record.signals=[y, dob/d_hat]", "sweep.record.signals.1", "dob/d_hat"),
    ("sweep.uncertainty.coefficients=[den.9]", "sweep.uncertainty.coefficients.0", "no den.9"),
])
def test_bad_sweep_keys_are_scenario_errors_at_their_key_path(tmp_path, override, key,
                                                              fragment):
    with pytest.raises(ScenarioError) as info:
        load_sweep(_write(tmp_path, SMALL), overrides=[override])
    assert info.value.key == key, info.value
    assert fragment in info.value.message
    assert info.value.file == "--set"


def test_a_bad_key_in_the_file_is_reported_at_its_line(tmp_path):
    text = SMALL.replace("    delay.tau: {dist: uniform, low: 0.0, high: 0.2}",
                         "    delay.tau: {dist: uniform, low: 0.0, hihg: 0.2}")
    cfg = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_sweep(cfg)
    err = info.value
    assert err.key == "sweep.parameters.delay.tau.hihg"
    assert err.file == str(cfg)
    assert err.line == text.splitlines().index(
        "    delay.tau: {dist: uniform, low: 0.0, hihg: 0.2}") + 1
    assert "did you mean 'high'" in err.message


# ---------------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------------

def test_cli_sweep_prints_the_summary_and_exits_2_on_bad_input(tmp_path):
    runner = CliRunner()
    cfg = _write(tmp_path, SMALL)
    res = runner.invoke(app, ["sweep", str(cfg), "-n", "3", "--workers", "1", "--out",
                              str(tmp_path / "o"), "--no-plot", "--quiet"])
    assert res.exit_code == 0, res.output
    assert "3 samples" in res.output
    assert "sweep.h5" in res.output
    res = runner.invoke(app, ["sweep", str(cfg), "--set", "sweep.n=-1", "--out",
                              str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "sweep.n" in res.output
    assert "Traceback" not in res.output
    res = runner.invoke(app, ["sweep", str(cfg), "--dry-run"])
    assert res.exit_code == 0
    assert "delay.tau" in res.output
    res = runner.invoke(app, ["plot", str(tmp_path / "o" / "sweep.h5"), "--out",
                              str(tmp_path / "fig")])
    assert res.exit_code == 0, res.output


def test_missing_dask_is_a_clear_error(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name.split(".")[0] in ("distributed", "dask"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(SweepError, match=r"pip install 'delaycomp\[dask\]'"):
        run_sweep(_write(tmp_path, SMALL), out_dir=tmp_path / "o", n=2,
                  scheduler="tcp://127.0.0.1:1", plot=False)


def _undone(f: h5py.File) -> None:
    f["sweep/done"][2:] = False


def _replace_ds(path: str, data) -> object:
    def m(f: h5py.File) -> None:
        del f[path]
        f.create_dataset(path, data=data)
    return m


# a partial file --resume must not trust: each breaks one thing the writer relies on
_PARTIAL_MUTATIONS = {
    "done_shorter": _replace_ds("sweep/done", np.zeros(3, bool)),
    "done_missing": lambda f: f["sweep"].__delitem__("done"),
    "done_soft_link": lambda f: (f["sweep"].__delitem__("done"),
                                 f["sweep"].__setitem__("done", h5py.SoftLink("/sweep/index"))),
    "done_external_link": lambda f: (f["sweep"].__delitem__("done"), f["sweep"].__setitem__(
        "done", h5py.ExternalLink(str(f.filename) + ".other", "/x"))),
    "status_missing": lambda f: f["sweep/cases/a"].__delitem__("status"),
    "status_shorter": _replace_ds("sweep/cases/a/status",
                                  np.array(["ok"], dtype=h5py.string_dtype())),
    "metric_missing": lambda f: f["sweep/cases/b/metrics"].__delitem__("iae"),
    "signal_missing": lambda f: f["sweep/cases/a/signals"].__delitem__("u"),
    "signal_integer": _replace_ds("sweep/cases/a/signals/y", np.zeros((12, 61), np.int64)),
    "plant_num_wider": _replace_ds("sweep/cases/a/plant_num", np.zeros((12, 5))),
    "status_unknown": lambda f: f["sweep/cases/a/status"].__setitem__(0, "exploded"),
}


@pytest.fixture(scope="module")
def small_partial(tmp_path_factory) -> tuple[Path, Path]:
    """A partial file of SMALL stopped after 2 samples."""
    d = tmp_path_factory.mktemp("partial")
    cfg = _write(d, SMALL)
    part = run_sweep(cfg, out_dir=d / "o", workers=1, plot=False, stop_after=2,
                     overrides=["sweep.chunk=2"])
    assert not part.complete
    return cfg, part.path


@pytest.mark.parametrize("name", list(_PARTIAL_MUTATIONS))
def test_resume_refuses_a_partial_file_it_cannot_trust(small_partial, tmp_path, name):
    """Review finding 9: --resume checks the partial file as the readers do (links, types,
    lengths) and against the layout its writer makes, before writing a sample into it."""
    cfg, base = small_partial
    out = tmp_path / "o"
    out.mkdir()
    partial = out / base.name
    partial.write_bytes(base.read_bytes())
    with h5py.File(partial, "a") as f:
        with h5py.File(str(partial) + ".other", "w") as other:
            other["x"] = np.ones(12, bool)
        _undone(f) if "done" in f["sweep"] else None
        _PARTIAL_MUTATIONS[name](f)
    before = partial.read_bytes()
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--workers", "1", "--resume",
                                   "--no-plot", "--quiet", "--out", str(out)])
    assert res.exit_code == 2, (res.exit_code, res.output[-1500:], res.exception)
    assert isinstance(res.exception, SystemExit)
    assert "Traceback" not in res.output
    assert str(partial) in res.output
    assert "delete it or run without --resume" in res.output
    assert partial.read_bytes() == before  # refused before it was opened for writing
    assert not (out / "sweep.h5").exists()


@pytest.mark.parametrize(("name", "mutation"), [
    ("metric_boolean", _replace_ds("sweep/cases/a/metrics/iae", np.zeros(12, bool))),
    ("signal_float16", _replace_ds("sweep/cases/a/signals/y", np.zeros((12, 61), np.float16))),
    ("signal_integer", _PARTIAL_MUTATIONS["signal_integer"]),
])
def test_a_time_sweep_file_holds_numbers_as_the_writer_stores_them(small_partial, tmp_path,
                                                                   name, mutation):
    """Review 14 finding 12: metrics are numbers (not booleans), signals float32/float64."""
    _, base = small_partial
    path = tmp_path / "sweep.h5"
    path.write_bytes(base.read_bytes())
    with h5py.File(path, "a") as f:
        mutation(f)
    with pytest.raises(TraceError, match=f"^{path}: /sweep/cases/a/"):
        read_sweep(path)
