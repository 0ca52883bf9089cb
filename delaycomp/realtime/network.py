"""An injected network delay: a timed queue releasing each datagram d(t) after it arrived.

d(t) is a delay schedule in the loop's own time (the scenario's seconds): a constant, or any of
the scenario's delay-block types (``{type: sinusoidal, mean: 0.1, amplitude: 0.05, period:
20}``). An accelerated run (a period shorter than dt) scales it with the clock, so the loop
sees the same delay in its own time. Method: docs/methods/realtime.md.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["DelayLine", "NetworkDelay"]


class NetworkDelay:
    """The schedule d(t) of an injected delay, s of loop time.

    Parameters
    ----------
    schedule : callable
        ``schedule(t)``: the delay (s, ≥ 0, finite) of a datagram arriving at loop time ``t`` (s).
    text : str
        How the report names it (``"constant 0.1 s"``).
    constant : float or None
        The delay when it is constant, s (what the simulator equivalence needs).
    max_delay : float
        An upper bound of d(t), s (the silence a receiver must tolerate).
    """

    def __init__(self, schedule: Callable[[float], float], text: str,
                 constant: float | None = None, max_delay: float = 0.0):
        self.schedule = schedule
        self.text = text
        self.constant = constant
        self.max_delay = float(max_delay if constant is None else constant)

    @classmethod
    def fixed(cls, tau: float) -> NetworkDelay:
        """A constant delay ``tau``, s ≥ 0."""
        tau = float(tau)
        if not (math.isfinite(tau) and tau >= 0):
            raise ValueError(f"a network delay must be finite and >= 0 s, found {tau}")
        return cls(lambda t: tau, f"constant {tau:g} s", constant=tau, max_delay=tau)

    @classmethod
    def from_spec(cls, spec: Any, *, key: str = "--network-delay-profile") -> NetworkDelay:
        """A delay from a scenario delay block: ``{type: ..., **params}`` (a mapping, or its
        YAML text); a :class:`~delaycomp.errors.ScenarioError` at ``key`` when invalid."""
        from .. import blocks  # noqa: F401  (registers the built-in delay types)
        from ..scenario.block_spec import build_block

        if isinstance(spec, str):
            import yaml

            from ..errors import ScenarioError

            try:
                spec = yaml.safe_load(spec)
            except yaml.YAMLError as err:
                raise ScenarioError(f"not YAML: {err}", file=key) from None
        block = build_block("delay", spec, key=key)
        constant = block.constant_tau()

        def schedule(t: float) -> float:
            return float(np.asarray(block.schedule(np.asarray([t])))[0])

        params = ", ".join(f"{k}: {v}" for k, v in block.params.model_dump().items())
        return cls(schedule, f"{spec['type'] if isinstance(spec, dict) else spec} ({params})",
                   constant=None if constant is None else float(constant),
                   max_delay=float(block.max_tau(math.inf)))

    def whole_periods(self, dt: float) -> int | None:
        """The constant delay in whole loop steps ``m`` (d = m·dt to 1e-9 of a step), else None."""
        if self.constant is None:
            return None
        m = round(self.constant / dt)
        return m if abs(self.constant - m * dt) <= 1e-9 * dt else None


class DelayLine:
    """Datagrams held until their release time: arrival + d(t)·time_scale (wall clock, s).

    Parameters
    ----------
    delay : NetworkDelay or None
        None: every datagram is released when it arrives.
    time_scale : float
        Wall seconds per loop second (``period / dt``; 1 in real time).

    Notes
    -----
    d is read at the loop time ``t`` the sender was at (``k·dt`` of the datagram's step), so
    both ends see one schedule without sharing a clock.
    """

    def __init__(self, delay: NetworkDelay | None, time_scale: float = 1.0):
        self.delay = delay
        self.time_scale = float(time_scale)
        self._queue: list[tuple[float, int, Any]] = []
        self._order = itertools.count()  # equal release times leave in arrival order

    def release_time(self, arrival: float, t: float) -> float:
        """When a datagram of loop time ``t`` (s) arriving at wall time ``arrival`` (s) is
        released, s."""
        if self.delay is None:
            return arrival
        d = self.delay.schedule(t)
        if not (math.isfinite(d) and d >= 0):
            raise ValueError(f"the network delay schedule gave {d} s, expected finite and >= 0")
        return arrival + d * self.time_scale

    def push(self, item: Any, arrival: float, t: float = 0.0, *, hold: bool = True) -> float:
        """Hold ``item`` of loop time ``t`` (s) arriving at wall time ``arrival`` (s); with
        ``hold`` False it is released on arrival. Returns its release time, s."""
        release = self.release_time(arrival, t) if hold else arrival
        heapq.heappush(self._queue, (release, next(self._order), item))
        return release

    def pop_ready(self, now: float) -> list[tuple[float, Any]]:
        """``(release time, item)`` of every item due by ``now``, in release order."""
        out = []
        while self._queue and self._queue[0][0] <= now:
            release, _, item = heapq.heappop(self._queue)
            out.append((release, item))
        return out

    def next_release(self) -> float | None:
        """The earliest release time still held, s (None when empty)."""
        return self._queue[0][0] if self._queue else None

    def __len__(self) -> int:
        return len(self._queue)
