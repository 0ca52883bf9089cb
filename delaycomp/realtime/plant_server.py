"""The plant process: ticks on the wall clock, sends y(k), applies the u(k) that has arrived.

Protocol and the rules for late, lost and out-of-order datagrams: docs/methods/realtime.md.
"""

from __future__ import annotations

import datetime
import math
import secrets
import time
from collections.abc import Callable

import numpy as np

from ..errors import OnlineError, PeerError
from .link import Link
from .messages import Datagram, Kind
from .network import DelayLine, NetworkDelay
from .pacing import Ticker
from .peers import PlantLike, warm_up
from .records import PlantRecord

__all__ = ["DEADLINE", "run_plant"]

#: The application deadline of u(k), in periods after tick k: the plant waits this long for
#: u(k), then applies the last u received (zero-order hold).
DEADLINE = 0.5
#: How often HELLO is repeated until the controller answers, s.
HELLO_EVERY = 0.1


def _handshake(link: Link, controller: tuple[str, int], plant: PlantLike, steps: int,
               period: float, timeout: float) -> int:
    """HELLO until WELCOME; returns the session. A :class:`PeerError` when no controller
    answers within ``timeout`` s or it runs another dt."""
    session = secrets.randbits(32)
    link.session = session
    hello = Datagram(Kind.HELLO, session, steps, float(plant.dt), period)
    give_up = time.monotonic() + timeout
    while time.monotonic() < give_up:
        link.send(hello, controller)
        for got in link.receive(min(give_up, time.monotonic() + HELLO_EVERY)):
            d = got.datagram
            if d.kind != Kind.WELCOME:
                continue
            if not math.isclose(d.value, plant.dt, rel_tol=1e-12):
                raise PeerError(f"the controller at {controller[0]}:{controller[1]} runs "
                                f"dt = {d.value:g} s, the plant dt = {plant.dt:g} s: start both "
                                "from the same scenario and case")
            return session
    raise PeerError(f"no controller answered at {controller[0]}:{controller[1]} within "
                    f"{timeout:g} s (is `delaycomp serve-controller` running on that port?)")


def run_plant(plant: PlantLike, controller: tuple[str, int], steps: int, *,
              period: float | None = None, network_delay: NetworkDelay | None = None,
              deadline: float = DEADLINE, connect_timeout: float = 10.0,
              silence_timeout: float | None = None, host: str = "127.0.0.1", port: int = 0,
              log: Callable[[str], None] | None = None) -> PlantRecord:
    """Run ``steps`` plant steps against the controller process at ``controller``.

    Parameters
    ----------
    plant : PlantLike
        At its step 0 (a fresh or reset :class:`delaycomp.online.Plant`). It is run one step
        and reset before the handshake (the first step compiles the kernel).
    controller : (str, int)
        The controller process's address.
    steps : int
        Loop steps to run.
    period : float, optional
        Wall-clock period, s (default ``plant.dt``: real time; shorter runs accelerated).
    network_delay : NetworkDelay, optional
        Injected delay of the u datagrams (controller → plant), in loop seconds.
    deadline : float
        The application deadline of u(k), periods after tick k, in (0, 1).
    connect_timeout : float
        s to wait for the controller's WELCOME.
    silence_timeout : float, optional
        Stop with an error when no u has arrived for this long, s (default 2 s + 20 periods +
        twice the injected delay's bound).
    host, port : str, int
        Where to bind (port 0: any free port).
    log : callable, optional
        Progress lines.

    Returns
    -------
    PlantRecord
        With ``error`` set when the controller went silent (the steps run so far recorded).
    """
    period = float(plant.dt if period is None else period)
    if not 0 < deadline < 1:
        raise ValueError(f"deadline must be in (0, 1) periods, found {deadline}")
    scale = period / float(plant.dt)
    max_delay = 0.0 if network_delay is None else network_delay.max_delay * scale
    if silence_timeout is None:
        silence_timeout = 2.0 + 20 * period + 2 * max_delay
    n = int(steps)
    y = np.full(n, np.nan)
    u = np.full(n, np.nan)
    u_index = np.full(n, -2, dtype=np.int64)
    u_release = np.full(n, np.nan)
    counts = dict.fromkeys(("received", "late", "out_of_order", "duplicates"), 0)
    error = None
    warm_up(plant)
    with Link(host, port, DelayLine(network_delay, scale)) as link:
        session = _handshake(link, controller, plant, n, period, connect_timeout)
        link.dt = float(plant.dt)
        started_at = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        ticker = Ticker(period, time.monotonic() + period)
        if log:
            log(f"plant: controller {controller[0]}:{controller[1]} answered; {n} steps at "
                f"{period * 1e3:g} ms (dt {plant.dt:g} s)")
        best, u_best, t_best = -1, 0.0, math.nan  # the held u: before any arrives, 0
        seen: set[int] = set()
        pending: dict[int, tuple[float, float]] = {}  # u(j) of a step not reached yet
        heard = time.monotonic()
        done = 0  # steps finished (measured, and applied)
        try:
            for k in range(n):
                ticker.wait(k)
                try:
                    y[k] = plant.measure()
                except OnlineError as err:  # beyond its horizon, or a divergence
                    error = f"the plant stopped at step {k}: {err}"
                    break
                link.send(Datagram(Kind.MEASUREMENT, session, k, float(y[k]),
                                   sent=time.monotonic()), controller)
                due = ticker.due(k) + deadline * period
                for j in [j for j in pending if j <= k]:
                    if j > best:
                        best, (u_best, t_best) = j, pending[j]
                    del pending[j]
                while best < k and error is None:
                    got = link.receive(due)
                    if not got:
                        break  # the deadline passed: hold
                    for g in got:
                        d = g.datagram
                        if d.kind == Kind.END:  # the controller stopped (its error says why)
                            error = (f"the controller stopped after its step {d.k - 1}; its "
                                     "own error says why")
                            break
                        if d.kind != Kind.CONTROL:
                            continue
                        heard = g.release
                        counts["received"] += 1
                        if d.k in seen:
                            counts["duplicates"] += 1
                            continue
                        seen.add(d.k)
                        if g.release > ticker.due(d.k) + deadline * period:
                            counts["late"] += 1
                        if d.k > k:
                            pending[d.k] = (d.value, g.release)
                        elif d.k > best:
                            best, u_best, t_best = d.k, d.value, g.release
                        else:
                            counts["out_of_order"] += 1
                if error is not None:
                    break
                try:
                    plant.apply(u_best)
                except OnlineError as err:
                    error = f"the plant stopped at step {k}: {err}"
                    break
                u[k], u_index[k], u_release[k] = u_best, best, t_best - ticker.t0
                done = k + 1
                if time.monotonic() - heard > silence_timeout:
                    error = (f"the controller went silent: no u for {silence_timeout:g} s, "
                             f"stopped after step {k}")
                    break
        finally:
            for _ in range(3):  # UDP may drop one; the controller ignores the extra ones
                link.send(Datagram(Kind.END, session, done, math.nan, sent=time.monotonic()),
                          controller)
        k = done
        counts["undelivered"] = int(k - len([j for j in seen if j < k]))
        counts["rejected"], counts["foreign"] = link.rejected, link.foreign
    t0 = ticker.t0
    return PlantRecord(
        period=period, dt=float(plant.dt), steps=k, deadline=deadline,
        network_delay="none" if network_delay is None else network_delay.text,
        session=session, started_at=started_at, k=np.arange(k),
        scheduled=np.asarray(ticker.scheduled[:k]) - t0,
        actual=np.asarray(ticker.actual[:k]) - t0, y=y[:k], u=u[:k], u_index=u_index[:k],
        u_release=u_release[:k], counts=counts, error=error)
