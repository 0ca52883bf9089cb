"""Wall-clock pacing on absolute deadlines: tick k is due at t0 + k·period, never drifting.

A tick sleeps until shortly before it is due, then spins on :func:`time.monotonic` (the OS
wakes a sleeper up to a scheduler quantum late); its jitter is the actual minus the scheduled
time. Method and measured jitter: docs/methods/realtime.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

__all__ = ["JitterStats", "Ticker", "jitter_stats"]

#: Sleep until this long before a tick, then spin (s): a little over Linux's usual timer slack
#: and wake-up latency, so the spin is short and the sleep rarely overshoots the tick.
SPIN = 0.0005


class Ticker:
    """Ticks at ``t0 + k·period`` on :func:`time.monotonic`.

    Parameters
    ----------
    period : float
        s, > 0.
    t0 : float, optional
        The monotonic time of tick 0 (default: now).
    spin : float
        s before a tick at which sleeping gives way to spinning.

    Attributes
    ----------
    scheduled, actual : list of float
        Per tick waited for, the scheduled and the actual monotonic times, s.
    """

    def __init__(self, period: float, t0: float | None = None, spin: float = SPIN):
        if not period > 0:
            raise ValueError(f"period must be > 0 s, found {period}")
        self.period = float(period)
        self.t0 = time.monotonic() if t0 is None else float(t0)
        self.spin = min(float(spin), self.period / 4)
        self.scheduled: list[float] = []
        self.actual: list[float] = []

    def due(self, k: int) -> float:
        """The monotonic time tick ``k`` is due, s."""
        return self.t0 + k * self.period

    def wait(self, k: int) -> float:
        """Block until tick ``k`` is due (at once when it is past); returns the actual time.

        A tick already past is not skipped: the loop runs it late, and its lateness is its
        jitter (an absolute schedule: one late tick does not shift the next).
        """
        due = self.due(k)
        now = time.monotonic()
        if due - now > self.spin:
            time.sleep(due - now - self.spin)
        now = time.monotonic()
        while now < due:
            now = time.monotonic()
        self.scheduled.append(due)
        self.actual.append(now)
        return now

    def jitter(self) -> np.ndarray:
        """Actual − scheduled time of every tick waited for, s."""
        return np.asarray(self.actual) - np.asarray(self.scheduled)


@dataclass(frozen=True)
class JitterStats:
    """Statistics of tick jitter (actual − scheduled), s."""

    n: int
    median: float
    p99: float
    max: float
    #: ticks that started later than the late bound (their step then had less time than it
    #: needed: a late tick)
    late: int

    def to_dict(self) -> dict[str, float | int]:
        return {"n": self.n, "median_s": self.median, "p99_s": self.p99, "max_s": self.max,
                "late_ticks": self.late}


def jitter_stats(jitter, late_after: float) -> JitterStats:
    """Median, 99th percentile (linear interpolation, :func:`numpy.percentile`'s default),
    maximum of ``jitter`` (s), and how many exceed ``late_after`` (s)."""
    j = np.asarray(jitter, dtype=float)
    if j.size == 0:
        nan = float("nan")
        return JitterStats(0, nan, nan, nan, 0)
    return JitterStats(int(j.size), float(np.median(j)), float(np.percentile(j, 99)),
                       float(j.max()), int(np.count_nonzero(j > late_after)))
