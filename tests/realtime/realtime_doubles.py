"""Test doubles with the step interface of delaycomp.online's Plant and Controller: a discrete
first-order plant behind an input delay of D steps and a PI controller (test fixtures), and a
peer script running one of them as a process of the UDP loop.

Run: python realtime_doubles.py plant|controller ... (what tests/realtime/test_loop.py does)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


class FirstOrderPlant:
    """x(k+1) = a·x(k) + b·u(k − D), y(k) = x(k), from x(0) = 0 and u = 0 before step 0."""

    def __init__(self, dt=0.05, a=0.9, b=0.1, delay_steps=2):
        self.dt, self.a, self.b, self.delay_steps = dt, a, b, delay_steps
        self.reset()

    def reset(self):
        self.k, self.x = 0, 0.0
        self.line = [0.0] * self.delay_steps

    def measure(self):
        return self.x

    def apply(self, u):
        self.line.append(float(u))
        self.x = self.a * self.x + self.b * self.line.pop(0)
        self.k += 1


class PIController:
    """u(k) = kp·e(k) + ki·dt·Σ e(0..k), e = r − y, r a unit step at step 0."""

    def __init__(self, dt=0.05, kp=1.5, ki=1.0):
        self.dt, self.kp, self.ki = dt, kp, ki
        self.reset()

    def reset(self):
        self.k, self.integral = 0, 0.0

    def reference(self):
        return 1.0

    def step(self, r, y):
        e = r - y
        self.integral += self.ki * self.dt * e
        self.k += 1
        return self.kp * e + self.integral


def offline_loop(steps, delay_steps=0, **plant):
    """y and u of the two doubles alternated in one process, u reaching the plant m =
    ``delay_steps`` steps late (0 before): the loop the UDP run must equal."""
    p, c = FirstOrderPlant(**plant), PIController(dt=plant.get("dt", 0.05))
    y, u = np.empty(steps), np.empty(steps)
    for k in range(steps):
        y[k] = p.measure()
        u[k] = c.step(c.reference(), y[k])
        p.apply(u[k - delay_steps] if k >= delay_steps else 0.0)
    return y, u


def main(argv=None):
    # the package under test: the checkout two folders up
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from delaycomp.realtime import Link, NetworkDelay, parse_address, run_controller, run_plant

    ap = argparse.ArgumentParser()
    ap.add_argument("role", choices=["plant", "controller"])
    ap.add_argument("--controller", default=None)
    ap.add_argument("--port-file", type=Path)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--period", type=float, default=None)
    ap.add_argument("--network-delay", type=float, default=None)
    ap.add_argument("--network-delay-profile", default=None)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    delay = (NetworkDelay.fixed(a.network_delay) if a.network_delay is not None else
             NetworkDelay.from_spec(a.network_delay_profile) if a.network_delay_profile else None)
    if a.role == "plant":
        rec = run_plant(FirstOrderPlant(), parse_address(a.controller), a.steps,
                        period=a.period, network_delay=delay)
    else:
        with Link() as link:
            tmp = a.port_file.with_suffix(".tmp")
            tmp.write_text(str(link.port))
            tmp.replace(a.port_file)
            rec = run_controller(PIController(), link, network_delay=delay)
    rec.save(a.out)


if __name__ == "__main__":
    main()
