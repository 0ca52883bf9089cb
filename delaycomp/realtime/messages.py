"""The datagram the plant and controller processes exchange: one fixed 44-byte binary layout.

Layout (network byte order, :mod:`struct` format ``!4sBBHIqddd``): magic ``b"DCRT"``, version,
kind, reserved, session, step ``k``, value, aux, send time. Protocol: docs/methods/realtime.md.
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

from ..errors import DatagramError

__all__ = ["DATAGRAM_SIZE", "MAGIC", "VERSION", "Datagram", "Kind"]

MAGIC = b"DCRT"
#: Bumped when the layout or the meaning of a field changes.
VERSION = 1
_LAYOUT = struct.Struct("!4sBBHIqddd")
#: Bytes of every datagram.
DATAGRAM_SIZE = _LAYOUT.size


class Kind(enum.IntEnum):
    """What a datagram carries (its ``value`` and ``k`` fields)."""

    #: plant → controller: ``k`` the number of steps to run, ``value`` the plant's loop step dt
    #: (s), ``aux`` the wall-clock period (s)
    HELLO = 0
    #: controller → plant: the answer to HELLO; ``k`` and ``aux`` echoed, ``value`` the
    #: controller's dt (s), so either side can refuse a mismatch
    WELCOME = 1
    #: plant → controller: the measurement y(k)
    MEASUREMENT = 2
    #: controller → plant: the control input u(k)
    CONTROL = 3
    #: plant → controller: the run is over (``k`` the steps run); the controller stops
    END = 4


@dataclass(frozen=True)
class Datagram:
    """One datagram.

    Parameters
    ----------
    kind : Kind
        What it carries.
    session : int
        The run it belongs to (an unsigned 32-bit number the plant draws; the controller echoes
        it), so a datagram of an earlier run on the same port is not taken for this one's.
    k : int
        The loop step (signed 64-bit).
    value : float
        y(k) or u(k), in the loop's units; dt (s) in HELLO / WELCOME.
    aux : float
        The period (s) in HELLO / WELCOME; unused (NaN) otherwise.
    sent : float
        The sender's monotonic clock when it was sent, s (:func:`time.monotonic`; comparable
        between processes of one machine only).
    """

    kind: Kind
    session: int
    k: int
    value: float
    aux: float = math.nan
    sent: float = math.nan

    def pack(self) -> bytes:
        """The datagram's bytes (:data:`DATAGRAM_SIZE` of them)."""
        return _LAYOUT.pack(MAGIC, VERSION, int(self.kind), 0, self.session, self.k,
                            self.value, self.aux, self.sent)

    @classmethod
    def unpack(cls, data: bytes) -> Datagram:
        """Read a datagram; anything else is a :class:`DatagramError` naming what was wrong."""
        if len(data) != DATAGRAM_SIZE:
            raise DatagramError(f"a datagram of {len(data)} bytes, expected {DATAGRAM_SIZE}")
        magic, version, kind, _reserved, session, k, value, aux, sent = _LAYOUT.unpack(data)
        if magic != MAGIC:
            raise DatagramError(f"magic {magic!r}, expected {MAGIC!r}")
        if version != VERSION:
            raise DatagramError(f"protocol version {version}, expected {VERSION}")
        try:
            kind = Kind(kind)
        except ValueError:
            raise DatagramError(f"kind {kind}, expected one of "
                                f"{[int(x) for x in Kind]}") from None
        return cls(kind, session, k, value, aux, sent)
