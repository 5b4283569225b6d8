"""A live service for the rig link's tests (its measured-run lease short, so that a killed bridge's run closes within
the test), the subprocesses `ilcrc rig bridge` and `ilcrc rig simulate`, and waits on what they print."""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

from tests.support.api import wait_status
from tests.support.live_server import LiveService, live_service, service_env

LEASE_S = 4.0


@pytest.fixture(scope="session")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    env = {"ILCRC_MEASURED_LEASE_S": str(LEASE_S)}
    with live_service(tmp_path_factory.mktemp("rig-service"), workers=1, env=env) as svc:
        yield svc


def design_run(service: LiveService, spec: dict[str, Any]) -> int:
    """A simulated run of `spec`, done."""
    created = httpx.post(f"{service.url}/api/runs", json={"spec": spec}, timeout=30)
    assert created.status_code == 202, created.text
    run = wait_status(service.url, created.json()["id"], {"done", "failed"})
    assert run["status"] == "done", run
    return run["id"]


@dataclass
class Process:
    """A subprocess whose stdout lines are collected as they come (`wait_for`)."""

    proc: subprocess.Popen[str]
    lines: list[str] = field(default_factory=list)
    _queue: queue.Queue[str | None] = field(default_factory=queue.Queue)

    def __post_init__(self) -> None:
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self._queue.put(line.rstrip("\n"))
        self._queue.put(None)

    def wait_for(self, text: str, timeout: float = 90.0) -> str:
        """The first line (from now on, or already read) containing `text`."""
        for line in self.lines:
            if text in line:
                return line
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=max(0.01, deadline - time.monotonic()))
            except queue.Empty:
                break
            if line is None:
                break
            self.lines.append(line)
            if text in line:
                return line
        stderr = self.proc.stderr.read() if self.proc.poll() is not None and self.proc.stderr else ""
        raise AssertionError(
            f"no line with {text!r} within {timeout} s; saw {self.lines[-5:]}; stderr {stderr[-2000:]}"
        )

    def finish(self, timeout: float = 90.0) -> tuple[int, str]:
        """Exit status and stderr, waiting for the process to end."""
        status = self.proc.wait(timeout=timeout)
        while (line := self._queue.get(timeout=10)) is not None:
            self.lines.append(line)
        return status, self.proc.stderr.read() if self.proc.stderr else ""


def _start(*args: str) -> Process:
    cmd = [sys.executable, "-m", "ilcrc.cli", "rig", *args]
    popen = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=service_env())
    return Process(popen)


@contextmanager
def bridge(service: LiveService, run_id: int, *extra: str) -> Iterator[tuple[Process, int]]:
    """`ilcrc rig bridge` for run `run_id` on a free loopback port: the process and its port."""
    process = _start("bridge", "--run", str(run_id), "--listen", "127.0.0.1:0", "--url", service.url, *extra)
    try:
        line = process.wait_for("listening on 127.0.0.1:")
        yield process, int(line.split("127.0.0.1:")[1].split()[0])
    finally:
        if process.proc.poll() is None:
            process.proc.kill()
        process.proc.wait(timeout=30)


def simulate(spec_file: Path, port: int, *extra: str) -> Process:
    """`ilcrc rig simulate` of `spec_file` against the bridge on `port`."""
    return _start("simulate", "--spec", str(spec_file), "--connect", f"127.0.0.1:{port}", *extra)


def spec_file(tmp_path: Path, spec: dict[str, Any]) -> Path:
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def measured_id(process: Process) -> int:
    return int(process.wait_for("measured run ").split("measured run ")[1].split()[0])


def trial_signals(service: LiveService, run_id: int, k: int) -> dict[str, dict[str, np.ndarray]]:
    """Trial k's r, y, u, e per axis, arrays (N, channels)."""
    body = httpx.get(f"{service.url}/api/runs/{run_id}/trials/{k}", timeout=30).json()
    return {axis: {name: np.array(x).T for name, x in sig.items()} for axis, sig in body["axes"].items()}
