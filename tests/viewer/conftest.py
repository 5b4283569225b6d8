"""Fixtures: one small real engine run (shared), and a real viser server on an ephemeral port."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from ilcrc.engine import RunResult, run
from ilcrc.viewer import ResultSource, ViewerHandle, start_viewer

from .fake_client import FakeClient

TRIALS = 4
SAMPLES = 100
"""A 1 s cycle instead of the rig's 2 s: the design's Riccati solve is then a second, not ten."""


SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": TRIALS, "samples": SAMPLES}


@pytest.fixture(scope="session")
def result() -> RunResult:
    """ILC, two internal models, current error: a few trials are enough to see learning."""
    return run(SPEC)


@pytest.fixture
def viewer(result: RunResult) -> Iterator[ViewerHandle]:
    """Two stored runs (the same signals under two ids: a second engine run would cost seconds)."""
    source = ResultSource({1: ("ilc-2-current", result), 2: ("ilc-2-current-again", result)})
    handle = start_viewer(source, host="127.0.0.1", port=0)
    yield handle
    handle.stop()


@pytest.fixture
def connect(viewer: ViewerHandle) -> Iterator[Callable[[str], FakeClient]]:
    """connect(path) opens a tab on the viewer; every tab is closed at the end."""
    clients: list[FakeClient] = []

    def open_tab(path: str = "/") -> FakeClient:
        clients.append(FakeClient(viewer, path))
        return clients[-1]

    yield open_tab
    for client in clients:
        client.close()
