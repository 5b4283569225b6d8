"""Helpers for tests that talk to a service over HTTP: follow a run's SSE stream, poll its status, and the
settings of an app served in process (FastAPI's TestClient)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import httpx
import pytest

from ilcrc.client import parse_sse
from ilcrc.service.settings import Settings

__all__ = [
    "CLIENT_HEADERS",
    "DEFAULT_SPEC",
    "LONG_SPEC",
    "assert_reported_live",
    "events",
    "in_process_settings",
    "wait_status",
]

DEFAULT_SPEC: dict[str, Any] = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}
"""The gantry's default run: three axes, 200 trials."""

LONG_SPEC: dict[str, Any] = {**DEFAULT_SPEC, "trials": 1000, "rig": {"friction": {}}}
"""A run long enough for a stream opened after its POST to see it live, and to be cancelled while it runs: 1000
trials, each slowed by friction (the rig's per-sample loop) and each a point where the run polls for a stop;
1.7 s in process (the default run, 0.06 s, can end before that stream opens on a loaded machine)."""

CLIENT_HEADERS: dict[str, str] = {"X-Requested-With": "ilcrc"}
"""What a real client sends so that a body-less POST or DELETE is not taken for a cross-site form."""


def in_process_settings(folder: Path, **values: Any) -> Settings:
    """An app for a TestClient (host `testserver`): its SQLite file and solutions in `folder`, no 3D view, one
    worker, and `values`."""
    return Settings(
        database_url=f"sqlite:///{folder / 'ilcrc.db'}",
        solutions_dir=folder / "solutions",
        viewer_port=None,
        workers=1,
        allowed_hosts=["testserver"],
        **values,
    )


def events(base_url: str, run_id: int, *, timeout: float = 120.0) -> list[tuple[str, dict[str, Any]]]:
    """Every (event, data) of `GET /api/runs/{run_id}/events`, up to and including the closing event."""
    with httpx.stream("GET", f"{base_url}/api/runs/{run_id}/events", timeout=timeout) as response:
        response.raise_for_status()
        out = list(parse_sse(response.iter_lines()))
    if out and out[-1][0] != "progress":
        return out
    raise AssertionError(f"the event stream of run {run_id} ended without a closing event: {out[-3:]}")


def wait_status(base_url: str, run_id: int, statuses: set[str], *, timeout: float = 120.0) -> dict[str, Any]:
    """Poll `GET /api/runs/{run_id}` until its status is one of `statuses`; the Run."""
    deadline = time.monotonic() + timeout
    with httpx.Client(timeout=30) as client:  # one client: `httpx.get` builds a TLS context (~20 ms) each call
        while True:
            run = client.get(f"{base_url}/api/runs/{run_id}").json()
            if run["status"] in statuses:
                return run
            if time.monotonic() > deadline:
                raise AssertionError(f"run {run_id} still {run['status']} after {timeout} s")
            time.sleep(0.05)


def assert_reported_live(base_url: str) -> None:
    """A LONG_SPEC run's stream reports every trial from the one current when it opened, each out of the run's
    trials and (after that first one) with the MSE stored for it, then done."""
    created = httpx.post(f"{base_url}/api/runs", json={"spec": LONG_SPEC}, timeout=30)
    assert created.status_code == 202, created.text
    run_id = created.json()["id"]
    stream = events(base_url, run_id)
    assert stream[-1] == ("done", {"status": "done"})
    progress = [data for kind, data in stream if kind == "progress"]
    live = {data["trial"]: data["mse"] for data in progress if data["mse"] is not None}
    assert live, f"the stream saw no trial of the run live: {stream[:3]}"
    trials = LONG_SPEC["trials"]
    assert [data["trial"] for data in progress] == list(range(progress[0]["trial"], trials + 1)), "every trial"
    assert all(data["trials"] == trials for data in progress)
    assert list(live) == list(range(min(live), trials + 1))
    stored = httpx.get(f"{base_url}/api/runs/{run_id}/metrics", timeout=30).json()["mse"]
    # summed in another order than the stored MSE: equal to the last digits
    assert [live[k] for k in live] == pytest.approx([stored[k - 1] for k in live], rel=1e-12)
