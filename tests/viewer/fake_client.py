"""A minimal viser websocket client for tests: connects, says hello with a camera, decodes what it gets.

viser's wire format: 8 bytes raw size, 8 bytes compressed size, a zstd-compressed msgpack
`{"messages": [...]}`, then raw array buffers (ignored here).
"""

from __future__ import annotations

import asyncio
import queue
import threading
from typing import Any

import msgspec
import viser
import websockets
import zstandard

HELLO = {
    "type": "ViewerCameraMessage",
    "wxyz": [1.0, 0.0, 0.0, 0.0],
    "position": [1.0, -1.0, 1.0],
    "fov": 1.3,
    "near": 0.01,
    "far": 100.0,
    "image_height": 600,
    "image_width": 800,
    "look_at": [0.0, 0.0, 0.3],
    "up_direction": [0.0, 0.0, 1.0],
}


def decode(frame: bytes) -> list[dict[str, Any]]:
    """The messages of one websocket frame."""
    raw, packed = int.from_bytes(frame[:8], "little"), int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + packed], max_output_size=raw)
    return list(msgspec.msgpack.decode(inner)["messages"])


class FakeClient:
    """One tab, on its own thread. viser counts a client as connected after its first camera message."""

    def __init__(self, port: int, path: str = "/") -> None:
        self.url = f"ws://127.0.0.1:{port}{path}"
        self._received: list[dict[str, Any]] = []
        self._stop = threading.Event()
        self._outbox: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()
        self._thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self._thread.start()

    async def _run(self) -> None:
        protocol = websockets.Subprotocol(f"viser-v{viser.__version__}")
        async with websockets.connect(self.url, subprotocols=[protocol], max_size=None) as ws:
            await ws.send(msgspec.msgpack.encode(HELLO))
            while not self._stop.is_set():
                while not self._outbox.empty():
                    await ws.send(msgspec.msgpack.encode(self._outbox.get()))
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.05)
                except TimeoutError:
                    continue
                except websockets.ConnectionClosed:
                    return
                self._received.extend(decode(frame))

    def messages(self) -> list[dict[str, Any]]:
        """Every message the server sent so far, as decoded dicts with a "type"."""
        return list(self._received)

    def report_camera(self, position: tuple[float, ...], look_at: tuple[float, ...]) -> None:
        """Tell the server the browser's camera moved to this pose, as a browser does after each change."""
        self._outbox.put({**HELLO, "position": list(position), "look_at": list(look_at)})

    def close(self) -> None:
        """Disconnect and wait for the thread."""
        self._stop.set()
        self._thread.join(5.0)
