"""The report's counts from a record built by hand, and the records' file round trip."""

from __future__ import annotations

import numpy as np
import pytest

from delaycomp.realtime import ControllerRecord, PlantRecord, expected_u_index, loop_report


def _plant(u_index, period=0.01, dt=0.05) -> PlantRecord:
    n = len(u_index)
    k = np.arange(n)
    sched = k * period
    u_index = np.asarray(u_index)
    release = np.where(u_index >= 0, sched[np.maximum(u_index, 0)] + 0.001, np.nan)
    return PlantRecord(period=period, dt=dt, steps=n, deadline=0.5, network_delay="none",
                       session=7, started_at="2026-01-01T00:00:00+00:00", k=k,
                       scheduled=sched, actual=sched + np.linspace(0, 1e-4, n),
                       y=np.linspace(0, 1, n), u=np.ones(n), u_index=u_index,
                       u_release=release, counts={"received": n, "late": 1})


def test_expected_schedule_of_a_delay_of_m_steps():
    assert expected_u_index(5, 0).tolist() == [0, 1, 2, 3, 4]
    assert expected_u_index(5, 2).tolist() == [-1, -1, 0, 1, 2]


def test_misses_and_steps_off_the_schedule():
    # m = 2: steps 0, 1 hold the initial 0; step 4 held u(1) a step longer (u(2) was late)
    rec = _plant([-1, -1, 0, 1, 1, 3, 4])
    rep = loop_report(rec, delay_steps=2, y_sim=rec.y + 0.5)
    assert rep.deadline_misses == 7          # none applied its own u(k)
    assert rep.off_schedule == 1             # step 4
    assert rep.simulated["rms"] == pytest.approx(0.5)
    assert rep.simulated["max_abs"] == pytest.approx(0.5)
    assert not rep.simulated["exact_expected"]
    # the age of each u at its arrival, counted once per u: 1 ms after its own tick
    assert rep.round_trip["median_s"] == pytest.approx(0.001)
    assert rep.jitter["max_s"] == pytest.approx(1e-4)
    on_time = loop_report(_plant([0, 1, 2, 3]), delay_steps=0, y_sim=np.linspace(0, 1, 4))
    assert on_time.deadline_misses == 0
    assert on_time.simulated == {"what": "", "rms": 0.0, "max_abs": 0.0, "exact_expected": True}
    assert "deadline misses: 0 of 4 steps" in on_time.text()


def test_a_varying_delay_has_no_schedule_to_keep():
    rep = loop_report(_plant([0, 1, 1, 3]), delay_steps=None)
    assert rep.off_schedule == 4
    assert rep.deadline_misses == 1


def test_records_round_trip_through_their_file(tmp_path):
    p = _plant([-1, 0, 1])
    back = PlantRecord.load(p.save(tmp_path / "sub" / "p.npz"))
    assert back.counts == p.counts
    assert back.session == 7
    assert back.error is None
    np.testing.assert_array_equal(back.u_release, p.u_release)
    np.testing.assert_array_equal(back.u_index, p.u_index)
    c = ControllerRecord(period=0.01, dt=0.05, steps=2, network_delay="none", session=7,
                         k=np.arange(2), r=np.ones(2), y=np.zeros(2),
                         y_index=np.arange(2), u=np.array([1.5, 2.5]),
                         compute=np.array([1e-5, 2e-5]), sent=np.array([True, False]),
                         counts={"received": 2}, error="the plant went silent")
    back_c = ControllerRecord.load(c.save(tmp_path / "c.npz"))
    assert back_c.error == "the plant went silent"
    np.testing.assert_array_equal(back_c.sent, [True, False])
    # written atomically: no temporary file left beside them
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["c.npz", "p.npz", "sub"]
