"""Helpers for the sweep and tuning tests on the scripted executor: wait for a condition, play the workers
for every run submitted so far, or until a study has finished."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, TypeVar

import httpx
from fastapi.testclient import TestClient

from ilcrc.service.jobs import JobFailed, JobStarted
from tests.support.scripted_executor import ScriptedExecutor

__all__ = ["finish_study", "run_submitted", "settled", "submit", "until"]

T = TypeVar("T")


def until(check: Callable[[], T], timeout_s: float = 30.0) -> T:
    """The first truthy value of `check()`, polled every 20 ms; AssertionError after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"not so after {timeout_s} s")


def run_submitted(executor: ScriptedExecutor, done: set[int], fail: dict[int, str] | None = None) -> None:
    """Start and finish every submitted run not in `done` (failing those whose run id is in `fail` with its
    message), adding each to `done`."""
    for run_id, _spec in list(executor.submitted):
        if run_id in done:
            continue
        done.add(run_id)
        executor.report(JobStarted(run_id))
        if fail and run_id in fail:
            executor.report(JobFailed(run_id, fail[run_id]))
        else:
            executor.finish(run_id)


def finish_study(
    client: TestClient, executor: ScriptedExecutor, path: str, fail: dict[int, str] | None = None
) -> dict[str, Any]:
    """Run every run submitted (failing the n-th submitted ones in `fail` with its message) until the study at
    `path` (/api/sweeps/{id}, /api/tunings/{id}) is no longer running; its view. AssertionError after 60 s."""
    done: set[int] = set()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        submitted = list(executor.submitted)
        by_id = {run_id: fail[index] for index, (run_id, _spec) in enumerate(submitted) if fail and index in fail}
        run_submitted(executor, done, by_id)
        view: dict[str, Any] = client.get(path).json()
        if view["status"] != "running":
            return view
        time.sleep(0.02)
    raise AssertionError(f"{path} did not finish: {view['progress']}")


def submit(client: TestClient, path: str, body: dict[str, Any]) -> dict[str, Any]:
    """POST a study to `path` (/api/sweeps, /api/tunings), checked accepted (202); its view."""
    response = client.post(path, json=body)
    assert response.status_code == 202, response.text
    view: dict[str, Any] = response.json()
    return view


def settled(api: httpx.Client, path: str, timeout_s: float) -> dict[str, Any]:
    """GET `path` (a sweep or a tuning of a live service) every 0.2 s until it is no longer running; its
    view. AssertionError with its progress after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while (view := api.get(path).json())["status"] == "running":
        assert time.monotonic() < deadline, f"{path} still running: {view['progress']}"
        time.sleep(0.2)
    result: dict[str, Any] = view
    return result
