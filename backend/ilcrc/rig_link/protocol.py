"""The UDP protocol between a rig and `ilcrc rig bridge` (docs/api.md, "The rig protocol"), version 1.

Every datagram is a 20-byte little-endian header and `count` float64 values:

    offset  size  field
    0       4     magic b"ILRC"
    4       1     version (1)
    5       1     kind (below)
    6       2     flags: bit 0 RESET (on sample 0 of an ILC trial: the rig has reset its plant)
    8       4     trial, 1-based (the rig's count; 0 in HELLO and WELCOME)
    12      4     sample, 0-based within the trial
    16      2     count of values that follow
    18      2     code: why, in ABORT and STOP (else 0)
    20      8 n   values

    kind  from    values
    1 HELLO    rig     -                                   the rig asks for the controller's sizes
    2 WELCOME  bridge  dt, N, outputs, inputs, resets, trials (resets 1 for ILC, 0 for RC; trials planned)
    3 MEASURE  rig     y: the measured outputs of every axis in the design's order (x, y, z), at sample i
    4 INPUT    bridge  u: the inputs of every axis for that sample (trial and sample echoed)
    5 ABORT    rig     -   the rig abandons trial k at sample i (its deadline rule `stop`): the trial is not kept
    6 END      both    -   the rig has run its trials; the bridge answers END once the measured run is closed
    7 STOP     bridge  -   the bridge ends trial k at sample i (code): the rig starts the next trial or stops

A trial is samples 0 .. N-1 of one trial number; the next trial starts at sample 0 with the next number. For ILC
its first MEASURE carries RESET, and the bridge then applies the controller's between-trial reset; RC never sets it.
A MEASURE of the sample the bridge answered last is answered again with the same INPUT (a reply the rig lost).
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass, field

import numpy as np

__all__ = ["HEADER", "MAGIC", "RESET", "VERSION", "Code", "Datagram", "Kind", "ProtocolError"]

MAGIC = b"ILRC"
VERSION = 1
HEADER = struct.Struct("<4sBBHIIHH")
RESET = 1
"""Flag bit 0: on sample 0 of an ILC trial, the rig reset its plant before measuring it."""


class Kind(enum.IntEnum):
    HELLO = 1
    WELCOME = 2
    MEASURE = 3
    INPUT = 4
    ABORT = 5
    END = 6
    STOP = 7


class Code(enum.IntEnum):
    """Why a trial ended early (ABORT, STOP)."""

    NONE = 0
    LOST = 1
    """Measurements were lost and the bridge's rule is `stop`."""
    DEADLINE = 2
    """An input came after the rig's deadline and the rig's rule is `stop`."""
    PROTOCOL = 3
    """A datagram the receiver cannot use (sizes, a RESET flag that does not fit the scheme)."""
    SHUTDOWN = 4
    """The bridge was stopped (SIGTERM, SIGINT)."""
    LIMIT = 5
    """The measured run has all its trials."""


class ProtocolError(ValueError):
    """Bytes that are not a datagram of this protocol version."""


@dataclass(frozen=True)
class Datagram:
    kind: Kind
    trial: int = 0
    sample: int = 0
    values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    flags: int = 0
    code: Code = Code.NONE

    def encode(self) -> bytes:
        values = np.ascontiguousarray(self.values, dtype="<f8")
        head = HEADER.pack(MAGIC, VERSION, self.kind, self.flags, self.trial, self.sample, values.size, self.code)
        return head + values.tobytes()

    @classmethod
    def decode(cls, data: bytes) -> Datagram:
        """The datagram in `data`; ProtocolError if it is not one of this version."""
        if len(data) < HEADER.size:
            raise ProtocolError(f"{len(data)} bytes: shorter than the {HEADER.size}-byte header")
        magic, version, kind, flags, trial, sample, count, code = HEADER.unpack_from(data)
        if magic != MAGIC:
            raise ProtocolError(f"magic {magic!r} is not {MAGIC!r}")
        if version != VERSION:
            raise ProtocolError(f"protocol version {version}; this side speaks {VERSION}")
        if len(data) != HEADER.size + 8 * count:
            raise ProtocolError(f"{len(data)} bytes for {count} values: expected {HEADER.size + 8 * count}")
        try:
            kind, code = Kind(kind), Code(code)
        except ValueError as exc:
            raise ProtocolError(str(exc)) from None
        values = np.frombuffer(data, dtype="<f8", count=count, offset=HEADER.size).astype(float)
        return cls(kind, trial, sample, values, flags, code)
