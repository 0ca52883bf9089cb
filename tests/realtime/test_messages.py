"""The datagram layout: every kind round-trips bit-exactly; anything else is refused by name."""

from __future__ import annotations

import math
import struct

import pytest

from delaycomp.errors import DatagramError
from delaycomp.realtime import Datagram, Kind
from delaycomp.realtime.messages import DATAGRAM_SIZE, MAGIC, VERSION


@pytest.mark.parametrize("kind", list(Kind))
def test_every_kind_round_trips(kind):
    d = Datagram(kind, 0xDEADBEEF, -(2**40) + 7, -1.2345678901234567e-300, 0.05, 123.456789)
    data = d.pack()
    assert len(data) == DATAGRAM_SIZE == 44
    assert Datagram.unpack(data) == d


def test_values_keep_every_bit():
    # a float64 travels as its 8 bytes: the exact simulator equivalence needs no rounding
    for v in (math.pi, 1e-320, -0.0, math.inf, 2.0**-1074):
        assert struct.pack("!d", Datagram.unpack(Datagram(Kind.CONTROL, 1, 2, v).pack()).value) \
            == struct.pack("!d", v)
    assert math.isnan(Datagram.unpack(Datagram(Kind.END, 1, 2, math.nan).pack()).value)


def test_layout_is_network_byte_order():
    data = Datagram(Kind.MEASUREMENT, 1, 258, 0.0).pack()
    assert data[:4] == MAGIC
    assert data[4] == VERSION
    assert data[5] == int(Kind.MEASUREMENT)
    assert data[12:20] == (258).to_bytes(8, "big", signed=True)


@pytest.mark.parametrize(("data", "message"), [
    (b"x" * 10, "a datagram of 10 bytes, expected 44"),
    (b"XXXX" + Datagram(Kind.END, 1, 0, 0.0).pack()[4:], "magic b'XXXX', expected b'DCRT'"),
    (Datagram(Kind.END, 1, 0, 0.0).pack()[:4] + bytes([VERSION + 1])
     + Datagram(Kind.END, 1, 0, 0.0).pack()[5:], f"protocol version {VERSION + 1}, expected 1"),
    (Datagram(Kind.END, 1, 0, 0.0).pack()[:5] + bytes([99])
     + Datagram(Kind.END, 1, 0, 0.0).pack()[6:], "kind 99, expected one of"),
])
def test_foreign_bytes_are_refused(data, message):
    with pytest.raises(DatagramError, match="^" + message.replace("(", r"\(").replace(")", r"\)")):
        Datagram.unpack(data)
