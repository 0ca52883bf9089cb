"""Faults under load (issue 14, items 5 and 7): SIGKILL of a sweep and of a run, Dask workers
that die, stale temporary files.

"Identical" below means what `--resume` promises (docs/sweeps.md): every dataset of the
`sweep/` group — parameters, statuses, reasons, metrics, stored signals, plants, `done`, `index`
— has the same bytes (NaN included), and so have the definition attributes (`digest`,
`definition_yaml`, `definition_json`, `grid_json`, `case_order`, `parameter_order`, `n`, `seed`).
Wall-clock and provenance attributes (`timing_json`, `execution_json`, the root's creation time
and command line) differ between any two runs and are not compared.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from delaycomp.atomic_files import atomic_path, remove_stale_temporaries
from delaycomp.cli import app
from delaycomp.errors import SweepFailed
from delaycomp.sweeps.execute import run_chunks
from delaycomp.sweeps.store import has_definition, partial_path
from delaycomp.sweeps.study import load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[2]

# 48 samples of 2 cases, each a few ms to simulate: long enough that a 2-worker sweep is still
# running when its partial file appears, short enough for the default suite
SWEEP = """
name: kill_sweep
time: {dt: 0.01, t_end: 4.0}
plant: {type: tf, num: [2], den: [1, 3, 2]}
controller: {type: tf, num: [1.5, 1], den: [1, 0]}
reference: {type: step}
noise: {type: uniform, amplitude: 1.0e-3}
sweep:
  n: 48
  seed: 11
  chunk: 2
  parameters:
    delay.tau: {dist: uniform, low: 0.0, high: 0.3}
    noise.seed: {dist: seed}
  record: {signals: [y, u], every: 4}
cases:
  a: {}
  b: {controller: {num: [3, 1]}}
"""

DEFINITION_ATTRS = ("digest", "definition_yaml", "definition_json", "grid_json", "case_order",
                    "parameter_order", "n", "n_per_point", "seed", "kind", "format",
                    "format_version")


def _write(folder: Path, text: str = SWEEP, name: str = "kill.yaml") -> Path:
    p = folder / name
    p.write_text(text, encoding="utf-8")
    return p


def _content(path: Path) -> tuple[dict[str, bytes], dict[str, object]]:
    """(dataset → bytes, definition attribute → value) of a sweep file's `sweep/` group."""
    data: dict[str, bytes] = {}
    with h5py.File(path, "r") as f:
        g = f["sweep"]

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                v = obj[()]
                data[name] = v.tobytes() if v.dtype.kind != "O" else repr(v.tolist()).encode()
        g.visititems(visit)
        attrs = {k: g.attrs[k] for k in DEFINITION_ATTRS}
    return data, attrs


def _assert_identical(a: Path, b: Path) -> None:
    (da, aa), (db, ab) = _content(a), _content(b)
    assert sorted(da) == sorted(db)
    for k in da:
        assert da[k] == db[k], k
    for k in DEFINITION_ATTRS:
        assert np.array_equal(np.asarray(aa[k]), np.asarray(ab[k])), k


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    d = tmp_path_factory.mktemp("whole")
    cfg = _write(d)
    res = run_sweep(cfg, out_dir=d / "out", workers=1)
    assert res.complete
    return res.path


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            stat = Path(entry.path, "stat").read_text()
        except OSError:
            continue
        # pid (comm) state ppid ...: comm may hold spaces and parentheses
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[1]) == pid:
            out.append(int(entry.name))
    return out


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _running(pid: int) -> bool:
    """Alive and not a zombie (an orphan's zombie waits for whoever adopts it to reap it)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def _start_sweep(cfg: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "delaycomp.cli", "sweep", str(cfg), "--workers", "2",
         "--no-plot", "--out", str(out), *extra],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=_env())


def _samples_reported(line: str) -> int | None:
    m = re.search(r"(\d+)/(\d+) samples", line)
    return int(m.group(1)) if m else None


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("when", ["first_write", "mid_way"])
def test_a_sigkilled_2_worker_sweep_resumes_to_the_uninterrupted_file(uninterrupted, tmp_path,
                                                                      when):
    """SIGKILL of `delaycomp sweep --workers 2` the moment its partial file appears (the first
    seconds of writing, the issue's case) or once its progress reports a third of the samples:
    the partial file holds the definition and is resumable, the killed parent's workers and
    resource tracker end, and `--resume` gives the uninterrupted file."""
    cfg = _write(tmp_path)
    out = tmp_path / "out"
    partial = partial_path(out / "sweep.h5")
    proc = _start_sweep(cfg, out)
    children: list[int] = []
    try:
        deadline = time.monotonic() + 180
        if when == "first_write":
            # poll the folder (not the file): kill as soon as the partial file is there
            while not partial.exists():
                assert proc.poll() is None, proc.communicate()
                assert time.monotonic() < deadline, "the partial file never appeared"
                time.sleep(0.005)
        else:
            assert proc.stderr is not None
            for line in proc.stderr:
                done = _samples_reported(line)
                if done is not None and done >= 16:
                    break
                assert time.monotonic() < deadline
            else:
                pytest.fail("the sweep ended before reporting 16 samples")
        children = _children(proc.pid)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        assert proc.stderr is not None
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "sweep.h5").exists()
    assert partial.exists()
    assert has_definition(partial)
    # the workers (and multiprocessing's resource tracker) do not outlive their parent
    assert len(children) >= 2, children
    deadline = time.monotonic() + 30
    while any(_running(c) for c in children):
        assert time.monotonic() < deadline, [c for c in children if _running(c)]
        time.sleep(0.1)
    # (one worker is enough to finish: the number of workers does not change a result)
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--workers", "1", "--resume",
                                   "--no-plot", "--quiet", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert not partial.exists()
    _assert_identical(out / "sweep.h5", uninterrupted)
    # nothing of the killed run is left in the folder
    assert sorted(p.name for p in out.iterdir()) == ["sweep.h5"]


def test_a_partial_file_without_a_definition_is_started_over(uninterrupted, tmp_path):
    """What an older delaycomp left after a kill in its first seconds (the nominal runs, no
    `sweep` group): it holds no sample, so `--resume` starts over instead of refusing it."""
    cfg = _write(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    partial = partial_path(out / "sweep.h5")
    with h5py.File(partial, "w") as f:
        f.create_group("cases")
    assert not has_definition(partial)
    res = run_sweep(cfg, out_dir=out, workers=1, resume=True)
    assert res.complete
    assert res.computed == 48
    _assert_identical(res.path, uninterrupted)


# ---------------------------------------------------------------------------------------------
# Dask
# ---------------------------------------------------------------------------------------------

def _worker_pids(client) -> dict[str, int]:
    return client.run(os.getpid)


def _same_results(a: list[dict], b: list[dict]) -> bool:
    for ra, rb in zip(a, b, strict=True):
        for case in ra:
            x, y = ra[case], rb[case]
            if (x["status"], x["reason"]) != (y["status"], y["reason"]):
                return False
            if np.array([*x["metrics"].values()]).tobytes() != \
                    np.array([*y["metrics"].values()]).tobytes():
                return False
            if any(x["signals"][k].tobytes() != y["signals"][k].tobytes() for k in x["signals"]):
                return False
    return True


def test_a_dask_worker_killed_mid_sweep_loses_and_duplicates_no_sample(tmp_path, local_cluster):
    """A process cluster of 2 workers; one worker process is SIGKILLed after the first chunk
    came back. Every chunk is yielded exactly once, with the result computed locally."""
    distributed = pytest.importorskip("distributed")
    from delaycomp.sweeps.samples import time_chunk

    _sc, plan = load_sweep(_write(tmp_path))
    chunks = [tuple(range(i, i + 2)) for i in range(0, plan.n, 2)]
    seen: list[int] = []
    results: dict[tuple[int, ...], list] = {}
    with local_cluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
            distributed.Client(cluster) as client:
        victim = next(iter(_worker_pids(client).values()))
        killed = False
        for indices, res in run_chunks(plan, chunks, fn_name="time_chunk",
                                       scheduler=client, scheduler_timeout=60):
            seen.extend(indices)
            results[tuple(indices)] = res
            if not killed:
                os.kill(victim, signal.SIGKILL)
                killed = True
        assert killed
        assert victim not in _worker_pids(client).values()  # it really went
    assert sorted(seen) == list(range(plan.n))  # each sample exactly once
    for indices, res in results.items():
        assert _same_results(res, time_chunk(plan, indices)), indices


def test_killing_the_last_dask_worker_resubmits_its_chunks(uninterrupted, tmp_path, local_cluster):
    """One worker, SIGKILLed mid-sweep: the plan it held is gone with it (the issue's
    FutureCancelledError); the nanny starts a new worker, the plan is sent again and the lost
    chunks are submitted again — the file equals the local one."""
    distributed = pytest.importorskip("distributed")
    cfg = _write(tmp_path)
    with local_cluster(n_workers=1, threads_per_worker=1, processes=True) as cluster, \
            distributed.Client(cluster) as client:
        victim = next(iter(_worker_pids(client).values()))
        state = {"killed": False}

        def progress(p):
            if p.phase == "samples" and not state["killed"]:
                os.kill(victim, signal.SIGKILL)
                state["killed"] = True

        res = run_sweep(cfg, out_dir=tmp_path / "dask", scheduler=client, progress=progress,
                        scheduler_timeout=60)
    assert state["killed"]
    assert res.complete
    _assert_identical(res.path, uninterrupted)


def test_a_finished_chunk_whose_result_is_lost_at_gather_is_run_again(uninterrupted, tmp_path,
                                                                       monkeypatch, local_cluster):
    """The race the kill tests can hit: a chunk finishes, then its worker dies before the
    result is gathered, and ``Future.result()`` raises FutureCancelledError ("already
    forgotten"). The chunk is submitted again, written once: the file equals the local one.
    Made deterministic by failing three gathers."""
    distributed = pytest.importorskip("distributed")
    from distributed.client import Future, FutureCancelledError

    real_result = Future.result
    seen: list[str] = []  # futures gathered, in order
    failed: list[str] = []

    def flaky_result(self, *args, **kwargs):
        if self.key not in seen:
            seen.append(self.key)
            # the 1st, 3rd and 5th futures gathered are lost (at most 3: within the resubmits)
            if len(seen) in (1, 3, 5) and self.status == "finished":
                failed.append(self.key)
                raise FutureCancelledError(self.key, reason="already forgotten")
        return real_result(self, *args, **kwargs)

    cfg = _write(tmp_path)
    with local_cluster(n_workers=1, threads_per_worker=1, processes=False) as cluster, \
            distributed.Client(cluster) as client:
        monkeypatch.setattr(Future, "result", flaky_result)
        res = run_sweep(cfg, out_dir=tmp_path / "dask", scheduler=client, scheduler_timeout=60)
    assert len(failed) == 3  # the failure path ran
    assert res.complete
    _assert_identical(res.path, uninterrupted)


def test_a_cluster_whose_workers_are_all_gone_fails_with_a_resumable_file(uninterrupted,
                                                                          tmp_path, local_cluster):
    """Every worker leaves mid-sweep and none comes back: after `scheduler_timeout` the sweep
    fails (SweepFailed: exit 1) naming the partial file, which `--resume` completes locally to
    the uninterrupted file."""
    distributed = pytest.importorskip("distributed")
    cfg = _write(tmp_path)
    out = tmp_path / "out"
    with local_cluster(n_workers=1, threads_per_worker=1, processes=False) as cluster, \
            distributed.Client(cluster) as client:
        state = {"gone": False}

        def progress(p):
            if p.phase == "samples" and not state["gone"]:
                state["gone"] = True
                cluster.scale(0)

        t0 = time.monotonic()
        with pytest.raises(SweepFailed, match=r"every worker of the Dask cluster .* is gone "
                                              r".*finished samples are kept in .*--resume"):
            run_sweep(cfg, out_dir=out, scheduler=client, progress=progress,
                      scheduler_timeout=1.0)
        assert time.monotonic() - t0 < 60
    partial = partial_path(out / "sweep.h5")
    assert has_definition(partial)
    with h5py.File(partial, "r") as f:
        assert 0 < int(f["sweep/done"][()].sum()) < 48
    res = run_sweep(cfg, out_dir=out, workers=1, resume=True)
    assert res.complete
    assert res.computed < 48
    _assert_identical(res.path, uninterrupted)


def test_a_cluster_without_workers_is_exit_1_in_seconds(tmp_path, local_cluster):
    """No traceback after 36 s: a clear message, exit 1, within the timeout given."""
    pytest.importorskip("distributed")
    cfg = _write(tmp_path)
    with local_cluster(n_workers=0, processes=False) as cluster:
        t0 = time.monotonic()
        res = CliRunner().invoke(app, ["sweep", str(cfg), "--scheduler",
                                       cluster.scheduler_address, "--scheduler-timeout", "1",
                                       "--no-plot", "--quiet", "--out", str(tmp_path / "o")])
        elapsed = time.monotonic() - t0
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    assert re.search(r"the Dask cluster at \S+ has no workers \(waited 1 s; "
                     r"--scheduler-timeout", res.output)
    assert elapsed < 30


# ---------------------------------------------------------------------------------------------
# `run` killed mid-write; stale temporary files
# ---------------------------------------------------------------------------------------------

RUN = """
name: killed_run
time: {dt: 0.01, t_end: 2.0}
plant: {type: tf, num: [2], den: [1, 3, 2]}
controller: {type: tf, num: [1.5, 1], den: [1, 0]}
reference: {type: step}
cases:
  a: {}
  b: {controller: {num: [3, 1]}}
"""

# `delaycomp run`, SIGKILLed by itself after writing its first case into the trace file
_KILL_MID_WRITE = """
import os, signal, sys
from delaycomp.traces import trace_file
real = trace_file._write_case
def write_case(*args, **kwargs):
    real(*args, **kwargs)
    os.kill(os.getpid(), signal.SIGKILL)
trace_file._write_case = write_case
from delaycomp.cli import main
sys.argv = ["delaycomp", "run", sys.argv[1], "--no-plot", "--quiet", "--out", sys.argv[2]]
main()
"""


def test_a_run_killed_mid_write_leaves_no_partial_file_and_the_next_run_cleans_up(tmp_path):
    cfg = _write(tmp_path, RUN, "run.yaml")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-c", _KILL_MID_WRITE, str(cfg), str(out)],
                          env=_env(), capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert not (out / "traces.h5").exists()  # nothing at the final path
    stale = [p.name for p in out.iterdir()]
    assert len(stale) == 1
    assert re.fullmatch(r"\.traces\.h5\.[0-9]+\.[a-z0-9_]{8}\.tmp", stale[0])
    res = CliRunner().invoke(app, ["run", str(cfg), "--no-plot", "--quiet", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == ["traces.h5"]  # the stale one is gone


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_workers_of_a_sigkilled_run_end_with_it(tmp_path):
    """`delaycomp run A B --workers 2` SIGKILLed once its worker processes are up: they end too
    (they used to run on, with multiprocessing's resource tracker)."""
    cfgs = [_write(tmp_path, RUN.replace("t_end: 2.0", "t_end: 400.0").replace(
        "killed_run", f"killed_run_{k}"), f"r{k}.yaml") for k in range(2)]
    proc = subprocess.Popen([sys.executable, "-m", "delaycomp.cli", "run", *map(str, cfgs),
                             "--workers", "2", "--no-plot", "--quiet", "--out",
                             str(tmp_path / "out")], env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while True:
            workers = [c for c in _children(proc.pid) if b"spawn_main" in _cmdline(c)]
            if len(workers) >= 2:
                break
            assert proc.poll() is None, "the run ended before its workers were seen"
            assert time.monotonic() < deadline
            time.sleep(0.05)
        children = _children(proc.pid)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    deadline = time.monotonic() + 30
    while any(_running(c) for c in children):
        assert time.monotonic() < deadline, [c for c in children if _running(c)]
        time.sleep(0.1)


def test_only_temporaries_of_dead_writers_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead_pid = int(dead.stdout)
    live_pid = os.getppid()  # alive as long as this test runs
    names = {
        f".traces.h5.{dead_pid}.abcd_123.tmp": False,     # a killed writer's: removed
        f".fig.png.{dead_pid}.zzzzzzzz.tmp": False,       # any target's
        f".traces.h5.{live_pid}.abcd_123.tmp": True,      # a running writer's: kept
        f".traces.h5.{os.getpid()}.abcd_123.tmp": True,   # this process's own
        f"traces.h5.{dead_pid}.abcd_123.tmp": True,       # not our pattern (no leading dot)
        f".traces.h5.{dead_pid}.ABCD1234.tmp": True,      # not mkstemp's characters
        ".traces.h5.abcdefgh.tmp": True,                  # the old pattern: no pid to judge
        "notes.txt": True,
    }
    for name in names:
        (tmp_path / name).write_text("x")
    (tmp_path / f".dir.{dead_pid}.abcdefgh.tmp").mkdir()  # a folder is never removed
    removed = remove_stale_temporaries(tmp_path)
    assert sorted(p.name for p in removed) == sorted(n for n, keep in names.items() if not keep)
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {n for n, keep in names.items() if keep} | {f".dir.{dead_pid}.abcdefgh.tmp"}


def test_atomic_path_names_its_temporary_after_the_writer(tmp_path):
    with atomic_path(tmp_path / "x.txt") as tmp:
        assert re.fullmatch(rf"\.x\.txt\.{os.getpid()}\.[a-z0-9_]{{8}}\.tmp", tmp.name)
        tmp.write_text("y")
    assert (tmp_path / "x.txt").read_text() == "y"
