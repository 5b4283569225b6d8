"""How a page chooses what its viewer tab shows: run and trial in the websocket URL's path.

viser's client connects to the URL given by its `?websocket=` page parameter, so an embedding
page opens

    http://HOST:PORT/?websocket=<url-encoded ws://HOST:PORT/run/ID/trial/K[/tab/TOKEN][/embed/1][/size/WxH][/play/0]>

and the server reads run ID and trial K from that client's websocket handshake. TOKEN (optional,
1-32 letters, digits, `-` or `_`) names the embedding page: when a page reloads its view with a new
trial, the view keeps that page's camera and playback settings (see memory.py). WxH (optional) is the
view's size in CSS pixels, which frames the camera and places the labels (placement.py). `/play/0` starts the
view paused at the trial's first sample (a still trial: a link to it, or a page that only looks). (A path, not a
query: viser rewrites its page URL with the websocket URL unencoded, and an `&` would split it.) viser 1.1.1 has
no public accessor for the handshake, so `requested_view` reads it from the server's connection
table; if that is ever missing, the tab simply starts on the defaults and its GUI still works.
"""

from __future__ import annotations

import dataclasses
import re
import urllib.parse

import viser

TOKEN = re.compile(r"[A-Za-z0-9_-]{1,32}")
SIZE = re.compile(r"([1-9][0-9]{0,4})x([1-9][0-9]{0,4})")


@dataclasses.dataclass(frozen=True)
class ViewRequest:
    """Run id, 1-based trial and page token a tab asked for; None where it asked for nothing."""

    run: int | None = None
    trial: int | None = None
    tab: str | None = None
    embed: bool = False
    """The view is embedded in a page (`/embed/1`): its controls start folded away, whatever its size."""
    size: tuple[int, int] | None = None
    """The view's width and height in CSS pixels when the page opened it (`/size/WxH`): the client reports
    its canvas in device pixels, scaled by its adaptive pixel ratio, which do not say where its controls go."""
    play: bool = True
    """Whether the view plays its trial at once (`/play/0`: it starts paused, until its Play button is pressed)."""

    @classmethod
    def parse(cls, path: str) -> ViewRequest:
        """Read run, trial and tab from a path such as `/run/3/trial/7/tab/a1b2`; ignore bad values."""
        parts = urllib.parse.urlsplit(path).path.strip("/").split("/")
        fields = dict(zip(parts[::2], parts[1::2], strict=False))  # a trailing key without a value is ignored

        def positive(key: str) -> int | None:
            value = fields.get(key, "")
            return int(value) if value.isdigit() and int(value) > 0 else None

        tab = fields.get("tab", "")
        size = SIZE.fullmatch(fields.get("size", ""))
        return cls(
            run=positive("run"),
            trial=positive("trial"),
            tab=tab if TOKEN.fullmatch(tab) else None,
            embed=fields.get("embed") == "1",
            size=(int(size[1]), int(size[2])) if size else None,
            play=fields.get("play") != "0",
        )


def page_url(
    host: str,
    port: int,
    run: int,
    trial: int,
    tab: str | None = None,
    *,
    embed: bool = False,
    size: tuple[int, int] | None = None,
    play: bool = True,
) -> str:
    """The viewer page URL that shows trial `trial` of run `run` (what web/viewer.js builds, with embed and
    the view's CSS size); play=False: the view starts paused."""
    if tab is not None and not TOKEN.fullmatch(tab):
        raise ValueError(f"tab must be 1-32 letters, digits, '-' or '_'; got {tab!r}")
    socket = (
        f"ws://{host}:{port}/run/{run}/trial/{trial}"
        + (f"/tab/{tab}" if tab else "")
        + ("/embed/1" if embed else "")
        + (f"/size/{size[0]}x{size[1]}" if size else "")
        + ("" if play else "/play/0")
    )
    return f"http://{host}:{port}/?websocket={urllib.parse.quote(socket, safe='')}"


def requested_view(server: viser.ViserServer, client: viser.ClientHandle) -> ViewRequest:
    """What the client's websocket URL asked for (empty if the handshake cannot be read)."""
    connections = getattr(getattr(server, "_websock_server", None), "_live_connections", {})
    connection = connections.get(client.client_id)
    request = getattr(connection, "request", None)
    return ViewRequest.parse(request.path) if request is not None else ViewRequest()
