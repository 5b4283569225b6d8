"""The viewer's server: one viser server, one session per browser tab, one playback ticker."""

from __future__ import annotations

import asyncio
import collections
import concurrent.futures
import logging
import threading
import time

import numpy as np
import viser

from ..origins import OriginPolicy, local_hosts
from .guard import guard_handshake
from .link import ViewRequest, requested_view
from .memory import Memories, TabMemory
from .placement import CAMERA_LOOK_AT, CAMERA_POSITION, FOV, frame
from .projection import Camera
from .scene import build_static_scene
from .session import Session
from .source import RunSource, TrialCache

FPS = 30.0
HOLD_S = 10.0
"""How long after a view connects its camera is set again when the browser reports viser's initial pose."""
SMALL_VIEW_PX = 760
"""Below this width (in the client's pixels), as in an embedded view (`/embed/1`), the controls start folded."""


class ViewerHandle:
    """A running viewer: its port, its sessions, its achieved frame rate, and `stop()`."""

    def __init__(self, source: RunSource, *, host: str, port: int, origins: OriginPolicy | None = None) -> None:
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.port: int = self.server.get_port()
        self.origins = (origins or OriginPolicy(hosts=local_hosts(host))).with_port(self.port)
        if not guard_handshake(self.server, self.origins):
            self.server.stop()
            raise RuntimeError(
                f"the 3D view cannot check Origins with viser {viser.__version__} "
                "(see ilcrc/viewer/guard.py); not serving it unchecked"
            )
        self._cache = TrialCache(source)
        self._sessions: dict[int, Session] = {}
        self._memories = Memories()
        self._lock = threading.Lock()
        self._ticks: collections.deque[float] = collections.deque(maxlen=int(2 * FPS))
        self.server.initial_camera.position = CAMERA_POSITION
        self.server.initial_camera.look_at = CAMERA_LOOK_AT
        self.server.initial_camera.fov = FOV
        self.server.gui.configure_theme(show_share_button=False, show_logo=False)
        build_static_scene(self.server.scene)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self._ticker: concurrent.futures.Future[None] = asyncio.run_coroutine_threadsafe(
            self._tick_forever(), self.server.get_event_loop()
        )

    def _connect(self, client: viser.ClientHandle) -> None:
        request = requested_view(self.server, client)
        memory = self._recall(request)
        camera = client.camera
        width, height = request.size or (
            (camera.image_width, camera.image_height) if camera.image_height > 0 else (800, 600)
        )
        view = (
            frame(width, height)
            if memory is None
            else Camera(memory.position, memory.look_at, fov=FOV, width=width, height=height)
        )
        hold_camera(camera, view)
        compact = request.embed or 0 < camera.image_width < SMALL_VIEW_PX
        session = Session(client, self._cache, request, compact=compact, memory=memory, camera=view)
        with self._lock:
            self._sessions[client.client_id] = session

    def _recall(self, request: ViewRequest) -> TabMemory | None:
        """The page's previous view settings: from its view still open, else from the last one closed."""
        if request.tab is None:
            return None
        with self._lock:
            live = [session for session in self._sessions.values() if session.tab == request.tab]
        return live[-1].memory() if live else self._memories.recall(request.tab)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self._sessions.pop(client.client_id, None)
        if session is not None and session.tab is not None:
            self._memories.store(session.tab, session.memory())

    async def _tick_forever(self) -> None:
        """Advance every session's playback FPS times a second, on viser's event loop."""
        period = 1.0 / FPS
        last = deadline = time.perf_counter()
        while True:
            deadline += period
            await asyncio.sleep(max(0.0, deadline - time.perf_counter()))
            now = time.perf_counter()
            deadline = max(deadline, now - period)  # after a stall, carry on rather than burst
            with self._lock:
                sessions = tuple(self._sessions.values())
            for session in sessions:
                try:
                    session.tick(now - last)
                except Exception:  # one broken tab must not stop the others' playback
                    logging.getLogger(__name__).exception("viewer tick failed")
            self._ticks.append(now)
            last = now

    def tab(self, tab: str) -> Session | None:
        """The newest open view of the page whose token is `tab` (None if that page has none open)."""
        with self._lock:
            live = [session for session in self._sessions.values() if session.tab == tab]
        return live[-1] if live else None

    def sessions(self) -> dict[int, Session]:
        """The connected tabs' sessions by viser client id."""
        with self._lock:
            return dict(self._sessions)

    def frame_rate(self) -> float:
        """Ticks per second achieved over the last two seconds (0 before two ticks)."""
        ticks = tuple(self._ticks)
        return (len(ticks) - 1) / (ticks[-1] - ticks[0]) if len(ticks) > 1 and ticks[-1] > ticks[0] else 0.0

    def stop(self) -> None:
        """Stop the ticker and the viser server."""
        self._ticker.cancel()
        self.server.stop()


def hold_camera(camera: viser.CameraHandle, view: Camera) -> None:
    """Set the browser's camera to `view`, and again each time the browser reports viser's initial pose
    (CAMERA_POSITION) in the first HOLD_S.

    viser sends a new client the initial camera as well, and its client applies that one in a React effect
    (InitialCameraSetter, viser 1.1 client/src/CameraControls.tsx): a busy browser can run the effect after it
    applied ours, and would then show the initial pose for good. A user's own pose is another one."""
    until = time.monotonic() + HOLD_S

    def show() -> None:
        camera.position, camera.look_at = view.position, view.look_at

    def check(reported: viser.CameraHandle) -> None:
        if time.monotonic() < until and np.allclose(reported.position, CAMERA_POSITION, atol=1e-3):
            show()

    show()
    camera.on_update(check)


def start_viewer(
    source: RunSource, *, host: str = "127.0.0.1", port: int = 8080, origins: OriginPolicy | None = None
) -> ViewerHandle:
    """Start the 3D view on host:port (0: any free port) in viser's own threads and return its handle.

    Websockets are accepted from pages `origins` allows plus its hosts on the view's own port
    (default: the loopback names and a specific bound address, on that port only)."""
    return ViewerHandle(source, host=host, port=port, origins=origins)
