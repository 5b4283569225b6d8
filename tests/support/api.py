"""Helpers for tests that talk to a live service over HTTP: follow a run's SSE stream, poll its status."""

from __future__ import annotations

import time
from typing import Any

import httpx

from ilcrc.client import parse_sse

__all__ = ["CLIENT_HEADERS", "DEFAULT_SPEC", "events", "wait_status"]

DEFAULT_SPEC: dict[str, Any] = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}
"""The gantry's default run: three axes, 200 trials."""

CLIENT_HEADERS: dict[str, str] = {"X-Requested-With": "ilcrc"}
"""What a real client sends so that a body-less POST or DELETE is not taken for a cross-site form."""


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
    while True:
        run = httpx.get(f"{base_url}/api/runs/{run_id}", timeout=10).json()
        if run["status"] in statuses:
            return run
        if time.monotonic() > deadline:
            raise AssertionError(f"run {run_id} still {run['status']} after {timeout} s")
        time.sleep(0.05)
