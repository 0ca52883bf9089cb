"""The controller process: steps on every measurement y(k) it receives and answers u(k).

It keeps no clock of its own: the plant paces the loop, the controller's step k follows the
step of the y it receives. Protocol: docs/methods/realtime.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ..errors import OnlineError, PeerError
from ..scenario.sections import MAX_STEPS
from .link import Link
from .messages import Datagram, Kind
from .network import NetworkDelay
from .peers import ControllerLike, warm_up
from .records import ControllerRecord

__all__ = ["run_controller"]


def run_controller(controller: ControllerLike, link: Link, *,
                   network_delay: NetworkDelay | None = None, connect_timeout: float = 30.0,
                   silence_timeout: float | None = None,
                   log: Callable[[str], None] | None = None,
                   ready: Callable[[], None] | None = None) -> ControllerRecord:
    """Serve one run of the plant process that says HELLO to ``link``.

    Parameters
    ----------
    controller : ControllerLike
        At its step 0. It is run one step and reset before the handshake (the first step
        compiles the kernel).
    link : Link
        The bound socket (its port is what the plant is given).
    network_delay : NetworkDelay, optional
        Injected delay of the y datagrams (plant → controller), in loop seconds.
    connect_timeout : float
        s to wait for the plant's HELLO.
    silence_timeout : float, optional
        Stop with a :class:`PeerError` when the plant is silent this long, s (default 2 s + 20
        periods + twice the injected delay's bound).
    log : callable, optional
        Progress lines.
    ready : callable, optional
        Called once the controller is warm and waits for the plant (where the command line
        writes its ``--port-file``).

    Returns
    -------
    ControllerRecord

    Raises
    ------
    PeerError
        No HELLO within ``connect_timeout``; another dt; the plant went silent.
    """
    dt = float(controller.dt)
    warm_up(controller)
    if ready is not None:
        ready()
    give_up = time.monotonic() + connect_timeout
    hello = None
    while hello is None:
        got = link.receive(give_up)
        if not got:
            raise PeerError(f"no plant said hello on UDP port {link.port} within "
                            f"{connect_timeout:g} s (start `delaycomp serve-plant --controller "
                            f"HOST:{link.port}`)")
        hello = next((g for g in got if g.datagram.kind == Kind.HELLO), None)
    plant, session = hello.sender, hello.datagram.session
    steps, plant_dt, period = hello.datagram.k, hello.datagram.value, hello.datagram.aux
    welcome = Datagram(Kind.WELCOME, session, steps, dt, period)
    link.send(welcome, plant)
    if not math.isclose(plant_dt, dt, rel_tol=1e-12):
        raise PeerError(f"the plant at {plant[0]}:{plant[1]} runs dt = {plant_dt:g} s, the "
                        f"controller dt = {dt:g} s: start both from the same scenario and case")
    if not (0 <= steps <= MAX_STEPS and period > 0 and math.isfinite(period)):
        raise PeerError(f"the plant's HELLO asks for {steps} steps at a {period} s period "
                        f"(expected 0 … {MAX_STEPS} steps at a finite period > 0)")
    link.session, link.dt = session, dt
    scale = period / dt
    link.delay_line.delay, link.delay_line.time_scale = network_delay, scale
    if silence_timeout is None:
        bound = 0.0 if network_delay is None else network_delay.max_delay
        silence_timeout = 2.0 + 20 * period + 2 * bound * scale
    if log:
        log(f"controller: plant {plant[0]}:{plant[1]}; {steps} steps at {period * 1e3:g} ms")
    n = int(steps)
    r = np.full(n, np.nan)
    y = np.full(n, np.nan)
    u = np.full(n, np.nan)
    y_index = np.full(n, -1, dtype=np.int64)
    compute = np.full(n, np.nan)
    sent = np.zeros(n, dtype=bool)
    counts = dict.fromkeys(("received", "out_of_order"), 0)
    k = 0  # the controller's next step
    held, held_index = math.nan, -1
    heard = time.monotonic()
    done = False
    error = None
    while not done:
        got = link.receive(heard + silence_timeout)
        if not got:
            error = (f"the plant went silent: no datagram for {silence_timeout:g} s after "
                     f"step {k - 1}")
            break
        for g in got:
            d = g.datagram
            heard = g.release
            if d.kind == Kind.HELLO:  # a repeated HELLO: our WELCOME was lost
                link.send(welcome, plant)
                continue
            if d.kind == Kind.END:
                done = True
                break
            if d.kind != Kind.MEASUREMENT:
                continue
            counts["received"] += 1
            if d.k < k or d.k >= n:
                counts["out_of_order"] += 1
                continue
            if held_index < 0:
                held, held_index = d.value, d.k
            # a y lost (or overtaken): run its steps on the last y received, to stay at the
            # plant's step; their u are stale and not sent
            try:
                while k <= d.k:
                    value, index = (d.value, d.k) if k == d.k else (held, held_index)
                    t = time.perf_counter()
                    rk = controller.reference()
                    uk = controller.step(float(rk), value)
                    compute[k] = time.perf_counter() - t
                    r[k], u[k], y[k], y_index[k] = rk, uk, value, index
                    k += 1
            except OnlineError as err:  # beyond its horizon, or a divergence
                error = f"the controller stopped at step {k}: {err}"
                for _ in range(3):  # the plant stops on it, instead of holding u
                    link.send(Datagram(Kind.END, session, k, math.nan,
                                       sent=time.monotonic()), plant)
                done = True
                break
            held, held_index = d.value, d.k
            link.send(Datagram(Kind.CONTROL, session, d.k, float(u[d.k]),
                               sent=time.monotonic()), plant)
            sent[d.k] = True
    counts["rejected"], counts["foreign"] = link.rejected, link.foreign
    return ControllerRecord(
        period=period, dt=dt, steps=k,
        network_delay="none" if network_delay is None else network_delay.text,
        session=session, k=np.arange(k), r=r[:k], y=y[:k], y_index=y_index[:k], u=u[:k],
        compute=compute[:k], sent=sent[:k], counts=counts, error=error)
