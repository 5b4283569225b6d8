"""The viser 3D view of the gantry (first cut: a static scene; playback follows)."""

from __future__ import annotations

from typing import Any, Protocol

import viser


class RunSource(Protocol):
    """Where the viewer reads runs from (the service's repository, or a test double)."""

    def list_runs(self) -> list[dict[str, Any]]: ...

    def trial(self, run_id: int, k: int) -> dict[str, Any]: ...


class ViewerHandle:
    """A running viewer; `stop()` shuts its server down."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self.port: int = server.get_port()

    def stop(self) -> None:
        """Stop the viser server and its threads."""
        self.server.stop()


def start_viewer(source: RunSource, *, host: str = "127.0.0.1", port: int = 8080) -> ViewerHandle:
    """Start the viser server on host:port (port 0: any free port) and return its handle."""
    server = viser.ViserServer(host=host, port=port, verbose=False)
    server.scene.add_grid("/ground", width=2.0, height=2.0, cell_size=0.1, section_size=0.5)
    server.scene.add_box("/gantry/rail_left", color=(120, 120, 130), dimensions=(1.2, 0.05, 0.05), position=(0.0, -0.4, 0.8))
    server.scene.add_box("/gantry/rail_right", color=(120, 120, 130), dimensions=(1.2, 0.05, 0.05), position=(0.0, 0.4, 0.8))
    return ViewerHandle(server)


__all__ = ["start_viewer", "ViewerHandle", "RunSource"]
