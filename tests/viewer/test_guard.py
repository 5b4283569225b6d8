"""The 3D view's Host and Origin checks and its headers reach into viser (guard.py): these fail first if an
upgrade moves them."""

from __future__ import annotations

import socket

import httpx
import viser
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from ilcrc.origins import OriginPolicy
from ilcrc.viewer import ResultSource, start_viewer
from ilcrc.viewer.guard import guard_handshake

SUBPROTOCOL = f"viser-v{viser.__version__}"


def _status(port: int, origin: str | None, *, host: str = "127.0.0.1") -> int:
    """101 if a websocket with this Origin (to the view on loopback, asked for as `host`) opens, else the HTTP
    status of the refusal."""
    try:
        with connect(
            f"ws://{host}:{port}/",
            sock=socket.create_connection(("127.0.0.1", port), timeout=10),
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
        assert _status(port, "http://lab.example:8000", host="lab.example") == 101
        assert _status(port, f"http://lab.example:{port}", host="lab.example") == 101
        assert _status(port, "https://lab.example:8443", host="lab.example") == 101
        assert _status(port, "http://127.0.0.1:8000", host="lab.example") == 403  # its hosts replace the defaults
        assert _status(port, None) == 400  # nor does it answer to 127.0.0.1 any more
    finally:
        handle.stop()


def test_the_views_page_answers_only_its_hosts_and_says_who_may_frame_it() -> None:
    policy = OriginPolicy.build(hosts=["127.0.0.1", "lab.example"], ports=[8000], origins=["https://lab.example:8443"])
    handle = start_viewer(ResultSource({}), host="127.0.0.1", port=0, origins=policy)
    try:
        page = f"http://127.0.0.1:{handle.port}/"
        for host in ("evil.example", f"evil.example:{handle.port}", ""):
            refused = httpx.get(page, headers={"Host": host}, timeout=10)
            assert refused.status_code == 400, (host, refused.status_code, refused.text[:200])
        answer = httpx.get(page, headers={"Host": f"lab.example:{handle.port}"}, timeout=10)
        assert answer.status_code == 200 and "<html" in answer.text.lower()
        sources = answer.headers["content-security-policy"].split()
        assert sources[:2] == ["frame-ancestors", "'self'"], sources
        assert set(sources[2:]) == {
            "127.0.0.1",  # on the scheme's own port: a dashboard behind a proxy on 443
            "lab.example",
            "127.0.0.1:8000",
            f"127.0.0.1:{handle.port}",
            "lab.example:8000",
            f"lab.example:{handle.port}",
            "https://lab.example:8443",
        }
        assert answer.headers["x-content-type-options"] == "nosniff"
        assert answer.headers["referrer-policy"] == "same-origin"
        assert "x-frame-options" not in answer.headers  # it cannot name the dashboard's port
    finally:
        handle.stop()
