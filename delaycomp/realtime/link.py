"""One end of the loop's UDP link: a socket, the datagram layout and an optional delay line.

Every datagram received is stamped with its arrival (monotonic) time, passed through the
:class:`~delaycomp.realtime.network.DelayLine` and handed on once released. Datagrams that are
not ours (bad bytes, another session) are counted and dropped.
"""

from __future__ import annotations

import contextlib
import socket
import time
from dataclasses import dataclass

from ..errors import DatagramError, PeerError
from .messages import DATAGRAM_SIZE, Datagram, Kind
from .network import DelayLine

__all__ = ["Link", "Received", "parse_address"]


@dataclass(frozen=True)
class Received:
    """A datagram released to its receiver: what came, from where, when (monotonic s)."""

    datagram: Datagram
    sender: tuple[str, int]
    arrival: float
    release: float


def parse_address(text: str, *, option: str = "--controller") -> tuple[str, int]:
    """``HOST:PORT`` (or ``:PORT`` for localhost) as ``(host, port)``; a :class:`ValueError`
    naming the option otherwise."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"{option}: expected HOST:PORT with a port in 1…65535, found {text!r}")
    return (host or "127.0.0.1"), int(port)


class Link:
    """A bound UDP socket with a delay line on what it receives.

    Parameters
    ----------
    host : str
        Address to bind (``127.0.0.1``: localhost only).
    port : int
        Port to bind; 0 lets the OS choose one (read it from :attr:`port`).
    delay_line : DelayLine, optional
        Held received datagrams (default: none, released on arrival).
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0,
                 delay_line: DelayLine | None = None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((host, port))
        except OSError as err:
            self.sock.close()
            raise PeerError(f"cannot bind UDP {host}:{port}: {err.strerror or err}") from None
        self.delay_line = delay_line if delay_line is not None else DelayLine(None)
        self.session: int | None = None
        #: the loop step, s: a datagram of step k is delayed by d(k·dt)
        self.dt = 0.0
        #: datagrams dropped: not a delaycomp datagram, or of another session
        self.rejected = 0
        self.foreign = 0

    @property
    def port(self) -> int:
        """The bound port."""
        return int(self.sock.getsockname()[1])

    def send(self, datagram: Datagram, to: tuple[str, int]) -> None:
        """Send ``datagram`` to ``to``; a refused send (no one listening, a full buffer) is the
        same as a lost datagram, as UDP has it."""
        with contextlib.suppress(OSError):
            self.sock.sendto(datagram.pack(), to)

    def _read(self, timeout: float) -> None:
        """Read what arrives within ``timeout`` s (and everything already waiting) into the
        delay line."""
        self.sock.settimeout(timeout if timeout > 0 else 0.0)  # 0: non-blocking
        while True:
            try:
                data, sender = self.sock.recvfrom(DATAGRAM_SIZE + 1)
            except (BlockingIOError, TimeoutError):
                return
            except ConnectionRefusedError:  # an ICMP port unreachable of an earlier send
                self.sock.settimeout(0.0)
                continue
            arrival = time.monotonic()
            try:
                d = Datagram.unpack(data)
            except DatagramError:
                self.rejected += 1
            else:
                if self.session is not None and d.session != self.session:
                    self.foreign += 1
                else:
                    # the handshake is not delayed: only the loop's own datagrams are
                    self.delay_line.push((d, sender, arrival), arrival, d.k * self.dt,
                                         hold=d.kind not in (Kind.HELLO, Kind.WELCOME))
            self.sock.settimeout(0.0)  # drain what else is waiting, without blocking

    def receive(self, until: float) -> list[Received]:
        """The datagrams released by monotonic time ``until`` (s): waits until the first is
        released or ``until`` passes, then returns every one due (none: ``until`` passed)."""
        while True:
            now = time.monotonic()
            ready = self.delay_line.pop_ready(now)
            if ready:
                return [Received(d, s, a, r) for r, (d, s, a) in ready]
            nxt = self.delay_line.next_release()
            wake = until if nxt is None else min(until, nxt)
            if now >= until:
                self._read(0.0)
                ready = self.delay_line.pop_ready(time.monotonic())
                return [Received(d, s, a, r) for r, (d, s, a) in ready]
            self._read(wake - now)

    def close(self) -> None:
        self.sock.close()

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
