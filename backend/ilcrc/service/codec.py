"""How trial signals are stored: float64, C order, in a zlib stream; the shape is stored beside them.

The stream's blocks are stored, not deflated (level 0). Trial signals are doubles whose low mantissa
bytes are noise: deflate at level 6 saved 1.5 % of the bytes of the gantry's default run and cost
0.2 s of CPU per run (600 signals of 200 samples), a third of a run's time through the service.
Stored blocks cost a copy and a checksum, and `unpack` reads either kind, so rows written before
decode unchanged.
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["LEVEL", "pack", "unpack"]

LEVEL = 0
"""zlib level of new blobs: 0 stores the bytes (a checksum, no search for matches)."""


def pack(array: np.ndarray) -> bytes:
    """A zlib stream of the float64 bytes of `array` (exact: no rounding)."""
    return zlib.compress(np.ascontiguousarray(array, dtype=np.float64).tobytes(), level=LEVEL)


def unpack(blob: bytes, shape: tuple[int, ...]) -> np.ndarray:
    """The array `pack` stored (at any zlib level), reshaped to `shape`."""
    return np.frombuffer(zlib.decompress(blob), dtype=np.float64).reshape(shape)
