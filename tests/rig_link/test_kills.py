"""Killing either side ends the trial under way cleanly, and the measured run keeps every trial that finished: the
rig killed (the bridge's idle timeout ends the run), the bridge stopped with SIGTERM (it tells the rig), the bridge
killed with SIGKILL (the rig's timeout ends it, the service's lease closes the run)."""

from __future__ import annotations

import signal
import socket
import threading
from pathlib import Path

import httpx
import pytest

from ilcrc.client import parse_sse
from ilcrc.rig_link.simulator import RigReport, RigSimulator
from tests.support.api import events, wait_status
from tests.support.live_server import LiveService

from .conftest import LEASE_S, bridge, design_run, measured_id, simulate, spec_file

pytestmark = pytest.mark.slow  # left out of --quick: a live service, a bridge and a rig, killed

SPEC = {
    "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
    "trials": 400,
    "axes": {"y": {}},
    "rig": {"friction": {}},
}
"""Long enough (400 periods) that the kill always comes while trials are still being run."""


def _after_two_trials(service: LiveService, measured: int) -> None:
    """Return once the measured run has stored its second trial (its event stream says so)."""
    seen = []
    with httpx.stream("GET", f"{service.url}/api/runs/{measured}/events", timeout=120) as response:
        for kind, data in parse_sse(response.iter_lines()):
            seen.append((kind, data))
            if kind == "progress" and data["trial"] >= 2:
                return
    raise AssertionError(f"run {measured}'s stream ended before its second trial: {seen[-3:]}")


def _rig(port: int) -> RigReport:
    """The engine's rig (what `ilcrc rig simulate` runs) in this process, against the bridge on `port`."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        return RigSimulator(SPEC, sock, ("127.0.0.1", port), timeout_s=60).run()


def _kept(service: LiveService, measured: int) -> dict:
    """The closed measured run: done, and exactly its stored trials counted."""
    run = wait_status(service.url, measured, {"done"}, timeout=60)
    metrics = httpx.get(f"{service.url}/api/runs/{measured}/metrics", timeout=30).json()
    assert run["progress"]["trials"] == run["progress"]["trial"] == len(metrics["mse"]) >= 2
    assert [r["trial"] for r in run["measurement"]["trials"]] == list(range(1, len(metrics["mse"]) + 1))
    return run


def test_a_killed_rig_ends_the_run_at_the_bridges_idle_timeout(service: LiveService, tmp_path: Path) -> None:
    run_id = design_run(service, {**SPEC, "trials": 2})
    with bridge(service, run_id, "--idle-timeout", "2", "--trials", "400") as (process, port):
        rig = simulate(spec_file(tmp_path, SPEC), port)
        measured = measured_id(process)
        _after_two_trials(service, measured)
        rig.proc.kill()
        rig.proc.wait(timeout=30)
        status, stderr = process.finish()
        assert status == 0, stderr
    run = _kept(service, measured)
    assert run["measurement"]["ended"] == "the rig was silent for 2 s"


def test_a_bridge_stopped_by_sigterm_tells_the_rig_and_closes_its_run(service: LiveService, tmp_path: Path) -> None:
    run_id = design_run(service, {**SPEC, "trials": 2})
    with bridge(service, run_id, "--trials", "400") as (process, port):
        reports: list[RigReport] = []
        rig = threading.Thread(target=lambda: reports.append(_rig(port)), daemon=True)
        rig.start()
        measured = measured_id(process)
        _after_two_trials(service, measured)
        process.proc.send_signal(signal.SIGTERM)
        status, stderr = process.finish()
        assert status == 0, stderr
        rig.join(timeout=60)
    assert reports[0].ended.startswith("the bridge ended the run (SHUTDOWN)")
    run = _kept(service, measured)
    assert run["measurement"]["ended"] == "the bridge was stopped (SIGTERM)"
    assert events(service.url, measured)[-1] == ("done", {"status": "done"})


def test_a_killed_bridge_ends_the_rig_at_its_timeout_and_the_lease_closes_the_run(
    service: LiveService, tmp_path: Path
) -> None:
    run_id = design_run(service, {**SPEC, "trials": 2})
    with bridge(service, run_id, "--trials", "400") as (process, port):
        rig = simulate(spec_file(tmp_path, SPEC), port, "--timeout", "2")
        measured = measured_id(process)
        _after_two_trials(service, measured)
        process.proc.kill()
        rig_status, _ = rig.finish()
    assert rig_status == 1 and "the bridge did not answer trial" in rig.lines[-1]
    run = _kept(service, measured)
    assert run["measurement"]["ended"].startswith(f"the stream went silent for {LEASE_S:g} s after trial")
