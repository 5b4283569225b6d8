"""How signals are stored.

A run's reference r (`RunAxis.r`) is a zlib stream of float64, C order, the shape stored beside it. Its blocks
are stored, not deflated (level 0): doubles whose low mantissa bytes are noise gave deflate at level 6 1.5 % of
the gantry's default run for 0.2 s of CPU per run, and `unpack` reads either kind.

A run's series (`AxisSeries`: every trial of one signal or metric of an axis) are the bare little-endian
float64 bytes, trial-major (`pack_series`): trial k of a series of `size` bytes per trial is the byte range
[k size, (k + 1) size), which a reader slices out in SQL without reading the rest.
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["LEVEL", "SERIES_DTYPE", "pack", "pack_series", "unpack", "unpack_series"]

LEVEL = 0
"""zlib level of new blobs: 0 stores the bytes (a checksum, no search for matches)."""

SERIES_DTYPE = np.dtype("<f8")
"""A series' bytes: little-endian float64 on every machine."""


def pack(array: np.ndarray) -> bytes:
    """A zlib stream of the float64 bytes of `array` (exact: no rounding)."""
    return zlib.compress(np.ascontiguousarray(array, dtype=np.float64).tobytes(), level=LEVEL)


def unpack(blob: bytes, shape: tuple[int, ...]) -> np.ndarray:
    """The array `pack` stored (at any zlib level), reshaped to `shape`."""
    return np.frombuffer(zlib.decompress(blob), dtype=np.float64).reshape(shape)


def pack_series(array: np.ndarray) -> bytes:
    """The bytes of `array` (trials first), exact, as a series stores them."""
    return np.ascontiguousarray(array, dtype=SERIES_DTYPE).tobytes()


def unpack_series(blob: bytes, shape: tuple[int, ...]) -> np.ndarray:
    """Trials of a series (or a slice of one) as float64, reshaped to `shape` (-1 for the trials)."""
    return np.frombuffer(blob, dtype=SERIES_DTYPE).astype(np.float64, copy=False).reshape(shape)
