"""The page URL an embedding page opens, and what the server reads back from the handshake."""

from __future__ import annotations

import urllib.parse

import pytest

from ilcrc.viewer import page_url
from ilcrc.viewer.link import ViewRequest


def test_the_page_url_carries_run_and_trial_in_the_websocket_path() -> None:
    url = page_url("127.0.0.1", 8080, 3, 17)
    socket = urllib.parse.parse_qs(urllib.parse.urlsplit(url).query)["websocket"][0]
    assert socket == "ws://127.0.0.1:8080/run/3/trial/17"
    assert ViewRequest.parse(urllib.parse.urlsplit(socket).path) == ViewRequest(run=3, trial=17)


def test_a_path_without_a_request_asks_for_nothing() -> None:
    assert ViewRequest.parse("/") == ViewRequest()
    assert ViewRequest.parse("/run/x/trial/0") == ViewRequest()
    assert ViewRequest.parse("/run/5") == ViewRequest(run=5)


def test_a_page_token_rides_along_and_is_checked() -> None:
    socket = urllib.parse.unquote(page_url("127.0.0.1", 8080, 3, 17, tab="a1-b2"))
    assert socket.endswith("ws://127.0.0.1:8080/run/3/trial/17/tab/a1-b2")
    assert ViewRequest.parse("/run/3/trial/17/tab/a1-b2").tab == "a1-b2"
    assert ViewRequest.parse("/run/3/trial/17/tab/<script>").tab is None
    with pytest.raises(ValueError, match="tab"):
        page_url("127.0.0.1", 8080, 3, 17, tab="no spaces")


def test_play_0_asks_for_a_view_that_starts_paused() -> None:
    socket = urllib.parse.unquote(page_url("127.0.0.1", 8080, 3, 17, tab="a1", embed=True, play=False))
    assert socket.endswith("ws://127.0.0.1:8080/run/3/trial/17/tab/a1/embed/1/play/0")
    assert ViewRequest.parse("/run/3/trial/17/tab/a1/embed/1/play/0").play is False
    assert ViewRequest.parse("/run/3/trial/17/play/1").play is True
    assert ViewRequest.parse("/run/3/trial/17").play is True  # playing unless asked
