"""Fixtures: one small real engine run (shared), and a real viser server on an ephemeral port."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest

from ilcrc.engine import RunResult, run
from ilcrc.viewer import ResultSource, ViewerHandle, start_viewer
from ilcrc.viewer.session import Session

from .fake_client import FakeClient

TRIALS = 4
SAMPLES = 100
"""A 1 s cycle instead of the rig's 2 s: half the samples, so each test's design and run are quicker."""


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


class Tab(FakeClient):
    """A fake tab together with the viewer session it got."""

    session: Session


def wait_for_session(viewer: ViewerHandle, before: set[int], timeout: float = 30.0) -> Session:
    """The session of a client that was not connected at `before`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        new = [session for key, session in viewer.sessions().items() if key not in before]
        if new:
            return new[0]
        time.sleep(0.02)
    raise TimeoutError(f"no new viewer session within {timeout} s")


@pytest.fixture
def connect(viewer: ViewerHandle) -> Iterator[Callable[[str], Tab]]:
    """connect(path) opens a tab on the viewer and waits for its session; all are closed at the end."""
    clients: list[Tab] = []

    def open_tab(path: str = "/") -> Tab:
        before = set(viewer.sessions())
        clients.append(Tab(viewer.port, path))
        clients[-1].session = wait_for_session(viewer, before)
        return clients[-1]

    yield open_tab
    for client in clients:
        client.close()
