"""The rig protocol's datagrams (docs/api.md, "The rig protocol"): the header's layout byte by byte, values exact,
and what is not a datagram of this version refused with the reason."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from ilcrc.rig_link import address
from ilcrc.rig_link.protocol import RESET, Code, Datagram, Kind, ProtocolError


def test_a_measure_is_the_documented_bytes_and_reads_back_exactly() -> None:
    values = np.array([0.1, -2.5e-7, 1 / 3])
    data = Datagram(Kind.MEASURE, 7, 199, values, flags=RESET).encode()
    assert data[:4] == b"ILRC" and data[4] == 1 and data[5] == 3
    assert struct.unpack_from("<HIIHH", data, 6) == (1, 7, 199, 3, 0)
    assert len(data) == 20 + 24 and np.frombuffer(data[20:], "<f8").tolist() == values.tolist()
    back = Datagram.decode(data)
    assert (back.kind, back.trial, back.sample, back.flags, back.code) == (Kind.MEASURE, 7, 199, RESET, Code.NONE)
    assert back.values.tolist() == values.tolist()
    stop = Datagram.decode(Datagram(Kind.STOP, 3, 12, code=Code.LOST).encode())
    assert (stop.kind, stop.code, stop.values.size) == (Kind.STOP, Code.LOST, 0)


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"ILRC\x01", "shorter than the 20-byte header"),
        (b"ILRX" + bytes(16), "magic"),
        (b"ILRC\x02\x03" + bytes(14), "protocol version 2"),
        (struct.pack("<4sBBHIIHH", b"ILRC", 1, 3, 0, 1, 0, 2, 0) + bytes(8), "expected 36"),
        (struct.pack("<4sBBHIIHH", b"ILRC", 1, 9, 0, 1, 0, 0, 0), "9 is not a valid Kind"),
        (struct.pack("<4sBBHIIHH", b"ILRC", 1, 7, 0, 1, 0, 0, 99), "99 is not a valid Code"),
    ],
)
def test_what_is_not_a_datagram_is_refused_with_the_reason(data: bytes, reason: str) -> None:
    with pytest.raises(ProtocolError, match=reason):
        Datagram.decode(data)


def test_an_address_is_host_and_port() -> None:
    assert address("127.0.0.1:9000") == ("127.0.0.1", 9000)
    for bad in ("127.0.0.1", ":9000", "host:port", "h:70000"):
        with pytest.raises(ValueError, match="is not HOST:PORT"):
            address(bad)
