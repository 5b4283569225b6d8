"""The 3D view's Origin check reaches into viser (guard.py): these fail first if an upgrade moves it."""

from __future__ import annotations

import viser
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from ilcrc.origins import OriginPolicy
from ilcrc.viewer import ResultSource, start_viewer
from ilcrc.viewer.guard import guard_handshake

SUBPROTOCOL = f"viser-v{viser.__version__}"


def _status(port: int, origin: str | None) -> int:
    """101 if a websocket with this Origin opens, else the HTTP status of the refusal."""
    try:
        with connect(
            f"ws://127.0.0.1:{port}/",
            origin=origin,
            subprotocols=[SUBPROTOCOL],  # type: ignore[arg-type,list-item]
            open_timeout=30,
        ) as ws:
            ws.recv(timeout=30)
            return 101
    except InvalidStatus as refused:
        return refused.response.status_code


def test_the_installed_viser_lets_the_guard_in() -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        assert guard_handshake(server, OriginPolicy().with_port(server.get_port())) is True
    finally:
        server.stop()


def test_by_default_only_loopback_pages_on_the_views_own_port_connect() -> None:
    handle = start_viewer(ResultSource({}), host="127.0.0.1", port=0)
    try:
        port = handle.port
        assert _status(port, f"http://127.0.0.1:{port}") == 101
        assert _status(port, f"http://[::1]:{port}") == 101
        assert _status(port, None) == 101  # not a browser
        assert _status(port, "http://127.0.0.1:1") == 403  # another local page
        assert _status(port, f"http://evil.example:{port}") == 403  # a DNS-rebound name
    finally:
        handle.stop()


def test_a_policy_adds_hosts_ports_and_origins() -> None:
    policy = OriginPolicy.build(hosts=["lab.example"], ports=[8000], origins=["https://lab.example:8443"])
    handle = start_viewer(ResultSource({}), host="127.0.0.1", port=0, origins=policy)
    try:
        port = handle.port
        assert _status(port, "http://lab.example:8000") == 101
        assert _status(port, f"http://lab.example:{port}") == 101
        assert _status(port, "https://lab.example:8443") == 101
        assert _status(port, "http://127.0.0.1:8000") == 403  # the policy's hosts replace the default ones
    finally:
        handle.stop()
