"""/api/viewer/tabs/{tab} against a real service with no view open (the browser tests drive an open one,
tests/browser/test_view3d.py): what a page that has no view yet is told."""

from __future__ import annotations

import httpx

from tests.support.live_server import LiveService


def test_a_page_without_an_open_view_is_told_so(service: LiveService, api: httpx.Client):
    assert api.get("/viewer/tabs/nopage").json() == {
        "open": False,
        "view": None,
        "run": None,
        "trial": None,
        "moves": 0,
        "playing": None,
        "camera": None,
    }
    moved = api.put("/viewer/tabs/nopage", json={"run": 1, "trial": 1})
    assert moved.status_code == 404 and "no 3D view is open" in moved.json()["detail"]


def test_a_bad_token_or_move_is_refused_with_its_field(api: httpx.Client):
    assert api.get("/viewer/tabs/not a token!").status_code == 422
    refused = api.put("/viewer/tabs/page1", json={"run": 1, "trial": 0})
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == ["body", "trial"]
