"""Both processes on localhost at once (what ``delaycomp realtime`` runs): the controller and
the plant as ``python -m delaycomp serve-…`` subprocesses, then the report of their records."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_files import atomic_write_text
from ..errors import PeerError
from .network import NetworkDelay
from .peers import load_controller, load_plant
from .records import ControllerRecord, PlantRecord
from .reference import simulated_case
from .report import LoopReport, loop_report, replay_controller, replay_plant

__all__ = ["RealtimeRun", "full_report", "record_paths", "run_realtime", "steps_for"]


def record_paths(out: Path, case: str) -> dict[str, Path]:
    """Where a run of ``case`` writes: the two records and the report."""
    return {"plant": out / f"realtime_{case}_plant.npz",
            "controller": out / f"realtime_{case}_controller.npz",
            "report": out / f"realtime_{case}.json"}


def steps_for(dt: float, t_end: float) -> int:
    """Loop steps of a run to ``t_end`` (s): the simulator's samples, ``floor(t_end/dt) + 1``."""
    return math.floor(t_end / dt + 1e-9) + 1


def full_report(config: Any, case: str, overrides: Sequence[str], plant: PlantRecord,
                controller: ControllerRecord | None, delay: NetworkDelay | None, *,
                compare: bool = True) -> LoopReport:
    """The report of a run, with the replays through fresh objects and the simulator's run of
    the same case (its input delay + m·dt under a constant delay of m whole steps).

    Under a delay that is not m whole steps the simulation is the case as written (no network
    delay): the report's RMS is the cost of the delay, not a check.
    """
    m = 0 if delay is None else delay.whole_periods(plant.dt)
    replay = {"Plant": float(np.max(np.abs(replay_plant(load_plant(config, case, overrides),
                                                          plant) - plant.y), initial=0.0))}
    fresh = load_controller(config, case, overrides)
    if controller is not None:
        replay["Controller"] = float(np.max(np.abs(replay_controller(fresh, controller)
                                                   - controller.u), initial=0.0))
    if m and getattr(fresh, "actuator_side", False):
        # a DOB at the plant: the controller holds the input delay and subtracts d̂ after
        # it, so m steps of network delay come after the subtraction — not the simulator's
        # loop with τ_i + m·dt, in which d̂(k) meets u(k − τ_i − m)
        m = None
    y_sim, what = None, ""
    if compare:
        extra = (m or 0) * plant.dt
        y_sim = simulated_case(config, case, overrides, extra_delay=extra)["y"]
        what = (f"{case}, input delay + {m}·dt" if m else case
                + ("" if m is not None else ", without the network delay"))
        if len(y_sim) < plant.steps:
            y_sim = np.concatenate([y_sim, np.full(plant.steps - len(y_sim), np.nan)])
    return loop_report(plant, controller, delay_steps=m, y_sim=y_sim, sim_what=what,
                       replay=replay)


@dataclass(frozen=True)
class RealtimeRun:
    """A finished ``realtime`` run: its report and the files written."""

    report: LoopReport
    files: dict[str, Path]
    exit_codes: dict[str, int | None]


def _delay_args(delay: float | None, profile: str | None) -> list[str]:
    if delay is not None:
        return ["--network-delay", repr(float(delay))]
    if profile is not None:
        return ["--network-delay-profile", profile]
    return []


def run_realtime(config: str | Path, case: str, steps: int, out: Path, *,
                 period: float | None = None, overrides: Sequence[str] = (),
                 network_delay: float | None = None, network_delay_profile: str | None = None,
                 deadline: float | None = None, compare: bool = True,
                 start_timeout: float = 120.0, quiet: bool = True) -> RealtimeRun:
    """Run ``serve-controller`` and ``serve-plant`` of ``case`` as two local processes.

    Parameters
    ----------
    config : path
        The scenario file.
    case : str
    steps : int
    out : Path
        Folder of the records and the report (created).
    period : float, optional
        Wall-clock period, s (default the scenario's dt: real time).
    overrides : sequence of str
        ``--set`` overrides, given to both processes.
    network_delay, network_delay_profile : float or str, optional
        The injected delay of the u datagrams (controller → plant), loop s: a constant, or a
        delay block's YAML (``{type: sinusoidal, ...}``).
    deadline : float, optional
        The plant's application deadline, periods (default
        :data:`~delaycomp.realtime.DEADLINE`).
    compare : bool
        Simulate the case for the report's comparison.
    start_timeout : float
        s each process may take to start (load the scenario, build its objects).
    quiet : bool
        Pass ``--quiet`` to both processes (their errors still reach stderr).

    Raises
    ------
    PeerError
        A process failed (its error is on stderr) or did not start in time.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = record_paths(out, case)
    base = [sys.executable, "-m", "delaycomp", *(["--quiet"] if quiet else [])]
    common = [str(config), "--case", case, *[a for o in overrides for a in ("--set", o)]]
    codes: dict[str, int | None] = {}
    with tempfile.TemporaryDirectory(prefix="delaycomp-realtime-") as tmp:
        port_file = Path(tmp) / "port"
        ctrl = subprocess.Popen([*base, "serve-controller", *common, "--port", "0",
                                 "--port-file", str(port_file), "--out", str(out),
                                 "--connect-timeout", repr(start_timeout)],
                                stdout=subprocess.DEVNULL, start_new_session=True)
        plant = None
        try:
            give_up = time.monotonic() + start_timeout
            while not port_file.exists():
                if ctrl.poll() is not None:
                    raise PeerError(f"serve-controller exited with status {ctrl.returncode} "
                                    "before it listened (its error is above)")
                if time.monotonic() > give_up:
                    raise PeerError(f"serve-controller did not listen within {start_timeout:g} s")
                time.sleep(0.02)
            args = ["--controller", f"127.0.0.1:{port_file.read_text().strip()}",
                    "--steps", str(steps), "--out", str(out),
                    *(["--period", repr(period)] if period is not None else []),
                    *(["--deadline", repr(deadline)] if deadline is not None else []),
                    *_delay_args(network_delay, network_delay_profile)]
            plant = subprocess.Popen([*base, "serve-plant", *common, *args],
                                     stdout=subprocess.DEVNULL, start_new_session=True)
            codes["plant"] = plant.wait()
            if codes["plant"] not in (0, 1):  # refused before it ran: no plant will come
                ctrl.terminate()
            try:
                codes["controller"] = ctrl.wait(timeout=start_timeout)
            except subprocess.TimeoutExpired:
                codes["controller"] = None  # stopped below; its record is not read
        finally:
            # the children run in sessions of their own: a Ctrl-C reaches this process only,
            # which stops them here (one "interrupted" line, not three)
            for proc in (plant, ctrl):
                if proc is not None and proc.poll() is None:
                    proc.terminate()
                    try:
                        proc.wait(timeout=10)
                    except subprocess.TimeoutExpired:
                        proc.kill()
                        proc.wait()
    if codes["plant"] not in (0, 1) or not files["plant"].exists():
        raise PeerError(f"serve-plant exited with status {codes['plant']} and no record "
                        "(its error is above)")
    plant_rec = PlantRecord.load(files["plant"])
    ctrl_rec = (ControllerRecord.load(files["controller"]) if codes["controller"] in (0, 1)
                and files["controller"].exists() else None)
    delay = (NetworkDelay.fixed(network_delay) if network_delay is not None else
             NetworkDelay.from_spec(network_delay_profile) if network_delay_profile else None)
    report = full_report(config, case, overrides, plant_rec, ctrl_rec, delay, compare=compare)
    if ctrl_rec is None:
        report.errors.append(f"serve-controller exited with status {codes['controller']} "
                             "and no record")
    atomic_write_text(files["report"], json.dumps(_plain(report.to_dict()), indent=2) + "\n")
    return RealtimeRun(report, files, codes)


def _plain(value: Any) -> Any:
    """``value`` with non-finite floats as null / "inf" (JSON has neither)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value
