"""What a page's view keeps when the page reloads it (a new trial): camera and playback settings."""

from __future__ import annotations

import collections
import dataclasses
import threading
from typing import ClassVar

import numpy as np


@dataclasses.dataclass(frozen=True)
class TabMemory:
    """Camera pose and playback settings of one embedding page's view."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    speed: float
    loop: bool
    ghost: bool

    DEFAULT: ClassVar[TabMemory]
    """Settings of a view seen for the first time (its camera is chosen by the server)."""

    @staticmethod
    def vector(value: np.ndarray) -> tuple[float, float, float]:
        """A camera vector as plain floats."""
        x, y, z = (float(v) for v in value)
        return x, y, z


TabMemory.DEFAULT = TabMemory(position=(0.0, 0.0, 0.0), look_at=(0.0, 0.0, 0.0), speed=1.0, loop=True, ghost=False)


class Memories:
    """TabMemory by page token, the least recently stored dropped beyond `size`."""

    def __init__(self, size: int = 256) -> None:
        self._size = size
        self._items: collections.OrderedDict[str, TabMemory] = collections.OrderedDict()
        self._lock = threading.Lock()

    def store(self, token: str, memory: TabMemory) -> None:
        """Remember `memory` for the page `token`."""
        with self._lock:
            self._items[token] = memory
            self._items.move_to_end(token)
            while len(self._items) > self._size:
                self._items.popitem(last=False)

    def recall(self, token: str) -> TabMemory | None:
        """The last memory stored for `token`, if any."""
        with self._lock:
            return self._items.get(token)
