"""The real-time run's report: deadline misses, jitter, datagrams, and the closed-loop result
against the simulator and against a replay of the recorded inputs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .pacing import jitter_stats
from .peers import ControllerLike, PlantLike
from .records import ControllerRecord, PlantRecord

__all__ = ["LoopReport", "expected_u_index", "loop_report", "replay_controller", "replay_plant"]


def replay_plant(plant: PlantLike, record: PlantRecord) -> np.ndarray:
    """y of a fresh ``plant`` driven by the recorded applied u (the run's own plant, replayed
    off line: timing cannot change it)."""
    y = np.empty(record.steps)
    for k in range(record.steps):
        y[k] = plant.measure()
        plant.apply(float(record.u[k]))
    return y


def replay_controller(controller: ControllerLike, record: ControllerRecord) -> np.ndarray:
    """u of a fresh ``controller`` fed the recorded r and y of every step."""
    return np.array([controller.step(float(r), float(y))
                     for r, y in zip(record.r, record.y, strict=True)])


def expected_u_index(steps: int, m: int) -> np.ndarray:
    """The u(j) a loop without misses applies at step k under a delay of m whole steps:
    j = k − m, the initial hold (−1) before."""
    j = np.arange(steps) - m
    return np.where(j < 0, -1, j)


def _stats(x: np.ndarray) -> dict[str, float]:
    if x.size == 0:
        return {"median_s": math.nan, "p99_s": math.nan, "max_s": math.nan}
    return {"median_s": float(np.median(x)), "p99_s": float(np.percentile(x, 99)),
            "max_s": float(x.max())}


@dataclass
class LoopReport:
    """What a real-time run measured (times in s, see :func:`loop_report`)."""

    steps: int
    period: float
    dt: float
    network_delay: str
    delay_steps: int | None
    deadline_misses: int
    off_schedule: int
    jitter: dict[str, Any]
    round_trip: dict[str, float]
    compute: dict[str, float]
    plant_counts: dict[str, int]
    controller_counts: dict[str, int]
    y_final: float
    simulated: dict[str, Any] = field(default_factory=dict)
    replay: dict[str, float] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"steps": self.steps, "period_s": self.period, "dt_s": self.dt,
                "speed": self.dt / self.period, "network_delay": self.network_delay,
                "network_delay_steps": self.delay_steps,
                "deadline_misses": self.deadline_misses, "off_schedule": self.off_schedule,
                "jitter": self.jitter, "round_trip": self.round_trip,
                "controller_compute": self.compute,
                "plant_datagrams": self.plant_counts,
                "controller_datagrams": self.controller_counts, "y_final": self.y_final,
                "simulated": self.simulated, "replay": self.replay, "errors": self.errors}

    def text(self) -> str:
        """The report as the command line prints it."""
        j, c, p, rt = self.jitter, self.compute, self.plant_counts, self.round_trip

        def us(x: float) -> str:
            return f"{x * 1e6:.0f} µs" if math.isfinite(x) else "-"

        lines = [
            f"real-time loop: {self.steps} steps at {self.period * 1e3:g} ms (dt {self.dt:g} s, "
            f"speed ×{self.dt / self.period:g}), network delay {self.network_delay}",
            f"  deadline misses: {self.deadline_misses} of {self.steps} steps applied a held u"
            + (f" ({self.off_schedule} off the schedule u(k − {self.delay_steps}))"
               if self.delay_steps else ""),
            f"  tick jitter: median {us(j['median_s'])}, p99 {us(j['p99_s'])}, "
            f"max {us(j['max_s'])}; {j['late_ticks']} ticks late past the deadline",
            f"  round trip (tick j → u(j) at the plant): median {us(rt['median_s'])}, "
            f"p99 {us(rt['p99_s'])}, max {us(rt['max_s'])}",
            *([f"  controller compute: median {us(c['median_s'])}, p99 "
               f"{us(c['p99_s'])}, max {us(c['max_s'])}"]
              if math.isfinite(c["median_s"]) else []),
            f"  u datagrams at the plant: {p.get('received', 0)} received, "
            f"{p.get('late', 0)} late, {p.get('out_of_order', 0)} out of order (dropped), "
            f"{p.get('undelivered', 0)} undelivered; y datagrams dropped by the controller: "
            f"{self.controller_counts.get('out_of_order', 0)}",
            f"  closed loop: y(end) = {self.y_final:.6g}",
        ]
        s = self.simulated
        if s:
            lines.append(f"  vs the simulator ({s['what']}): RMS(y − y_sim) = {s['rms']:.3g}, "
                         f"max |y − y_sim| = {s['max_abs']:.3g}"
                         + (f" (exact expected: {'yes' if s['exact_expected'] else 'no'})"))
        for name, err in self.replay.items():
            lines.append(f"  replay of the recorded inputs through a fresh {name}: max |Δ| = "
                         f"{err:.3g}")
        lines += [f"  error: {e}" for e in self.errors]
        return "\n".join(lines)


def loop_report(plant: PlantRecord, controller: ControllerRecord | None = None, *,
                delay_steps: int | None = 0, y_sim: np.ndarray | None = None,
                sim_what: str = "", replay: dict[str, float] | None = None) -> LoopReport:
    """Collect the report of one run.

    Parameters
    ----------
    plant, controller : PlantRecord, ControllerRecord
        The two processes' records (the controller's optional).
    delay_steps : int or None
        The injected constant network delay in whole steps m (0: none; None: not constant or
        not whole): the schedule without misses applies u(k − m).
    y_sim : ndarray, optional
        The simulator's y of the same case (input delay + m·dt), from step 0.
    sim_what : str
        How the report names that simulation.
    replay : dict, optional
        ``{"Plant": max |Δy|, "Controller": max |Δu|}`` of :func:`replay_plant` /
        :func:`replay_controller`.

    Notes
    -----
    A deadline miss is a step that applied a held u instead of its own u(k). With a delay of
    m steps every step misses by design; ``off_schedule`` counts the steps that did not apply
    u(k − m), and only a run with none is expected to equal the simulator exactly.
    """
    n = plant.steps
    off = (int(np.count_nonzero(plant.u_index != expected_u_index(n, delay_steps)))
           if delay_steps is not None else n)
    js = jitter_stats(plant.actual - plant.scheduled, plant.deadline * plant.period)
    compute = _stats(controller.compute) if controller is not None else _stats(np.empty(0))
    # the age of each u applied when it arrived: from the tick of its own step j
    used = plant.u_index >= 0
    first = used & np.r_[True, plant.u_index[1:] != plant.u_index[:-1]]
    trip = _stats(plant.u_release[first] - plant.scheduled[plant.u_index[first]])
    sim: dict[str, Any] = {}
    if y_sim is not None:
        d = plant.y - np.asarray(y_sim)[:n]
        sim = {"what": sim_what, "rms": float(np.sqrt(np.mean(d**2))) if n else math.nan,
               "max_abs": float(np.max(np.abs(d))) if n else math.nan,
               "exact_expected": off == 0}
    errors = [e for e in (plant.error, controller.error if controller else None) if e]
    return LoopReport(
        steps=n, period=plant.period, dt=plant.dt, network_delay=plant.network_delay,
        delay_steps=delay_steps, deadline_misses=int(np.count_nonzero(plant.misses)),
        off_schedule=off, jitter=js.to_dict(), round_trip=trip, compute=compute,
        plant_counts=dict(plant.counts),
        controller_counts=dict(controller.counts) if controller else {},
        y_final=float(plant.y[-1]) if n else math.nan, simulated=sim,
        replay=dict(replay or {}), errors=errors)
