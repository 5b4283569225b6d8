"""How a page chooses what its viewer tab shows: run and trial in the websocket URL's path.

viser's client connects to the URL given by its `?websocket=` page parameter, so an embedding
page opens

    http://HOST:PORT/?websocket=<url-encoded ws://HOST:PORT/run/ID/trial/K>

and the server reads run ID and trial K from that client's websocket handshake. (A path, not a
query: viser rewrites its page URL with the websocket URL unencoded, and an `&` would split it.) viser 1.1.1 has
no public accessor for the handshake, so `requested_view` reads it from the server's connection
table; if that is ever missing, the tab simply starts on the defaults and its GUI still works.
"""

from __future__ import annotations

import dataclasses
import urllib.parse

import viser


@dataclasses.dataclass(frozen=True)
class ViewRequest:
    """Run id and 1-based trial a tab asked for; None where it asked for nothing."""

    run: int | None = None
    trial: int | None = None

    @classmethod
    def parse(cls, path: str) -> ViewRequest:
        """Read run and trial from a request path such as `/run/3/trial/7`; ignore bad values."""
        parts = urllib.parse.urlsplit(path).path.strip("/").split("/")
        fields = dict(zip(parts[::2], parts[1::2]))

        def positive(key: str) -> int | None:
            value = fields.get(key, "")
            return int(value) if value.isdigit() and int(value) > 0 else None

        return cls(run=positive("run"), trial=positive("trial"))


def page_url(host: str, port: int, run: int, trial: int) -> str:
    """The viewer page URL that shows trial `trial` of run `run` (what web/viewer.js builds)."""
    socket = f"ws://{host}:{port}/run/{run}/trial/{trial}"
    return f"http://{host}:{port}/?websocket={urllib.parse.quote(socket, safe='')}"


def requested_view(server: viser.ViserServer, client: viser.ClientHandle) -> ViewRequest:
    """What the client's websocket URL asked for (empty if the handshake cannot be read)."""
    connections = getattr(getattr(server, "_websock_server", None), "_live_connections", {})
    connection = connections.get(client.client_id)
    request = getattr(connection, "request", None)
    return ViewRequest.parse(request.path) if request is not None else ViewRequest()
