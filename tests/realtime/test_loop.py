"""The plant and the controller in two processes over localhost UDP, accelerated, with test
doubles (tests/realtime/realtime_doubles.py). What cannot fail by timing is asserted always: the
applied u are the controller's own, a replay of the recorded inputs reproduces both records;
the simulator equality only when the run kept its schedule (it reports whether it did)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from realtime_doubles import FirstOrderPlant, PIController, offline_loop

from delaycomp.errors import PeerError
from delaycomp.realtime import (
    ControllerRecord,
    Link,
    PlantRecord,
    expected_u_index,
    loop_report,
    replay_controller,
    replay_plant,
    run_controller,
    run_plant,
)

PEER = Path(__file__).with_name("realtime_doubles.py")
STEPS = 300
PERIOD = 0.01  # s: ×5 the doubles' dt of 50 ms; 3 s per run


def _run_pair(tmp_path: Path, plant_args=(), controller_args=()) -> tuple[PlantRecord,
                                                                           ControllerRecord]:
    port_file = tmp_path / "port"
    log = tmp_path / "controller.log"
    with open(log, "w") as err:
        ctrl = subprocess.Popen([sys.executable, str(PEER), "controller", "--port-file",
                                 str(port_file), "--out", str(tmp_path / "c.npz"),
                                 *controller_args], stderr=err)
    try:
        give_up = time.monotonic() + 30
        while not port_file.exists():
            assert ctrl.poll() is None, log.read_text()
            assert time.monotonic() < give_up, "the controller never bound its port"
            time.sleep(0.02)
        plant = subprocess.run([sys.executable, str(PEER), "plant", "--controller",
                                f"127.0.0.1:{port_file.read_text()}", "--steps", str(STEPS),
                                "--period", str(PERIOD), "--out", str(tmp_path / "p.npz"),
                                *plant_args], capture_output=True, text=True, timeout=120,
                               check=False)
        assert plant.returncode == 0, plant.stderr
        assert ctrl.wait(timeout=30) == 0, log.read_text()
    finally:
        if ctrl.poll() is None:
            ctrl.kill()
            ctrl.wait()
    return PlantRecord.load(tmp_path / "p.npz"), ControllerRecord.load(tmp_path / "c.npz")


def _timing_independent(p: PlantRecord, c: ControllerRecord) -> None:
    assert p.steps == STEPS
    assert p.error is None
    assert c.error is None
    # every u applied is the controller's u of the step it names, or the initial hold 0
    held = p.u_index >= 0
    assert np.array_equal(p.u[held], c.u[p.u_index[held]])
    assert np.all(p.u[~held] == 0.0)
    assert np.all(p.u_index[~held] == -1)
    assert np.all(p.u_index <= p.k)
    assert np.all(np.diff(p.u_index) >= 0)
    # the controller stepped on the y the plant sent (or held the last one over a lost y)
    assert np.array_equal(c.y, p.y[c.y_index])
    # replays: the records are self-consistent whatever the timing was
    assert np.array_equal(replay_plant(FirstOrderPlant(), p), p.y)
    assert np.array_equal(replay_controller(PIController(), c), c.u)


def _exact_until_first_miss(p: PlantRecord, y_off: np.ndarray, m: int) -> None:
    """Up to its first step off the schedule u(k − m) the run is the offline loop exactly: y
    up to and including that step (y(k + 1) is the first to see the held u)."""
    off = np.flatnonzero(p.u_index != expected_u_index(p.steps, m))
    last = off[0] if off.size else p.steps - 1
    np.testing.assert_allclose(p.y[:last + 1], y_off[:last + 1], rtol=0, atol=1e-12)


def test_two_processes_without_delay_equal_the_offline_loop(tmp_path):
    p, c = _run_pair(tmp_path)
    _timing_independent(p, c)
    y_off, u_off = offline_loop(STEPS)
    _exact_until_first_miss(p, y_off, 0)
    rep = loop_report(p, c, delay_steps=0, y_sim=y_off)
    assert rep.deadline_misses == np.count_nonzero(p.u_index != p.k)
    assert rep.simulated["exact_expected"] == (rep.deadline_misses == 0)
    if rep.deadline_misses == 0:
        np.testing.assert_allclose(p.y, y_off, rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.u, u_off, rtol=0, atol=1e-12)
        assert rep.simulated["max_abs"] <= 1e-12


def test_a_constant_delay_of_two_steps_applies_u_k_minus_2(tmp_path):
    p, c = _run_pair(tmp_path, plant_args=["--network-delay", "0.1"])  # 2·dt
    _timing_independent(p, c)
    _exact_until_first_miss(p, offline_loop(STEPS, 2)[0], 2)
    rep = loop_report(p, c, delay_steps=2, y_sim=offline_loop(STEPS, 2)[0])
    assert rep.off_schedule == np.count_nonzero(p.u_index != expected_u_index(STEPS, 2))
    # held for two steps before the first u arrives, by the delay, not by chance
    assert np.array_equal(p.u_index[:2], [-1, -1])
    assert rep.deadline_misses == STEPS
    if rep.off_schedule == 0:
        np.testing.assert_allclose(p.y, offline_loop(STEPS, 2)[0], rtol=0, atol=1e-12)


def test_a_varying_delay_on_both_paths_replays_exactly(tmp_path):
    profile = "{type: sinusoidal, mean: 0.08, amplitude: 0.06, period: 3.0}"
    p, c = _run_pair(tmp_path, plant_args=["--network-delay-profile", profile],
                     controller_args=["--network-delay-profile", profile])
    _timing_independent(p, c)
    assert p.network_delay.startswith("sinusoidal")
    rep = loop_report(p, c, delay_steps=None, y_sim=offline_loop(STEPS)[0])
    assert rep.deadline_misses > STEPS // 2  # a round trip of 0.04 … 0.28 s misses its step
    assert rep.simulated["rms"] > 0
    assert not rep.simulated["exact_expected"]
    text = rep.text()
    assert "deadline misses" in text
    assert "RMS(y − y_sim)" in text


def test_a_missing_controller_is_a_clear_error(tmp_path):
    with Link() as nobody:  # a bound port no one answers on
        t = time.monotonic()
        with pytest.raises(PeerError, match=rf"no controller answered at 127\.0\.0\.1:"
                                             rf"{nobody.port} within 0\.3 s"):
            run_plant(FirstOrderPlant(), ("127.0.0.1", nobody.port), 10, connect_timeout=0.3)
        assert time.monotonic() - t < 2


def test_a_missing_plant_is_a_clear_error():
    with Link() as link, pytest.raises(PeerError, match=rf"no plant said hello on UDP port "
                                                          rf"{link.port} within 0\.2 s"):
        run_controller(PIController(), link, connect_timeout=0.2)


def test_another_dt_is_refused_on_both_sides():
    errors = []
    with Link() as link:
        def serve():
            try:
                run_controller(PIController(dt=0.01), link, connect_timeout=5)
            except PeerError as err:
                errors.append(str(err))

        th = threading.Thread(target=serve)
        th.start()
        with pytest.raises(PeerError, match=r"runs dt = 0\.01 s, the plant dt = 0\.05 s"):
            run_plant(FirstOrderPlant(), ("127.0.0.1", link.port), 10, connect_timeout=5)
        th.join(10)
    assert errors
    assert "the controller dt = 0.01 s" in errors[0]


def test_a_controller_that_goes_silent_stops_the_plant_with_its_steps_recorded():
    with Link() as link:
        def answer_then_die():  # WELCOME, then nothing: a controller that hung
            got = link.receive(time.monotonic() + 5)
            from delaycomp.realtime import Datagram, Kind

            d = got[0].datagram
            link.send(Datagram(Kind.WELCOME, d.session, d.k, d.value, d.aux), got[0].sender)

        th = threading.Thread(target=answer_then_die)
        th.start()
        rec = run_plant(FirstOrderPlant(), ("127.0.0.1", link.port), 1000, period=0.002,
                        silence_timeout=0.1)
        th.join(5)
    assert rec.error
    assert "the controller went silent" in rec.error
    assert 0 < rec.steps < 1000
    assert np.all(rec.u_index == -1)
    assert np.all(rec.u == 0)
