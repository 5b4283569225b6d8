"""How trial signals are stored: float64, C order, zlib-compressed; the shape is stored beside them."""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["pack", "unpack"]


def pack(array: np.ndarray) -> bytes:
    """zlib-compressed float64 bytes of `array` (exact: no rounding)."""
    return zlib.compress(np.ascontiguousarray(array, dtype=np.float64).tobytes(), level=6)


def unpack(blob: bytes, shape: tuple[int, ...]) -> np.ndarray:
    """The array `pack` stored, reshaped to `shape`."""
    return np.frombuffer(zlib.decompress(blob), dtype=np.float64).reshape(shape)
