"""The engine's rig (`RigSimulator`, what `ilcrc rig simulate` runs: its plant with friction and saturation) against
`ilcrc rig bridge` in lockstep on loopback: the measured run the bridge streams into the service equals the service's
own (in-process) rig simulation of the same spec to 1e-9, for ILC and RC on the three axes; and the whole way of
issue 29 on one axis: design, export C (as GET /api/runs/{id}/controller serves it: tests/service/
test_service_controller.py), compile, the bridge stepping the compiled controller, the measured run followed live.
(The rig runs in the test's process, which has the engine loaded already; the CLI's own
`ilcrc rig simulate` is driven by test_deadlines.py and test_kills.py. scripts/rig-loopback.sh runs the three axes
for 50 trials.)"""

from __future__ import annotations

import socket
import subprocess
import threading
from pathlib import Path

import httpx
import numpy as np
import pytest

from ilcrc.export import controller_export, export_files
from ilcrc.rig_link.simulator import RigReport, RigSimulator
from tests.support.api import events, wait_status
from tests.support.live_server import LiveService

from .conftest import bridge, design_run, measured_id, trial_signals

pytestmark = pytest.mark.slow  # left out of --quick: a live service, a bridge and a rig per test

RIG = {"friction": {}, "saturation": {"limit": 4.6}}
"""Friction at its defaults and a drive limit just above the Y reference's 4.49 V."""
SWAY = {"amplitude": 3.0, "harmonic": 5}
"""A repeating input disturbance that the controller must push against: the drive's limit bites."""
TRIALS = 8
"""Trials of the compiled way here (a few seconds of lockstep on a loaded machine): scripts/rig-loopback.sh runs 50 on
the three axes, which takes over a minute there."""


def _rig(spec: dict, port: int) -> RigReport:
    """The engine's rig for `spec` against the bridge on `port`, in lockstep, in this process."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with sock:
        return RigSimulator(spec, sock, ("127.0.0.1", port), timeout_s=60).run()


def _assert_equal_runs(service: LiveService, simulated: int, measured: int, trials: int) -> None:
    run = httpx.get(f"{service.url}/api/runs/{measured}", timeout=30).json()
    assert (run["kind"], run["design_run_id"], run["status"], run["progress"]["trials"]) == (
        "measured",
        simulated,
        "done",
        trials,
    )
    theirs = [trial_signals(service, simulated, k) for k in range(1, trials + 1)]
    mine = [trial_signals(service, measured, k) for k in range(1, trials + 1)]
    for axis in theirs[0]:
        for name in ("y", "u", "e"):  # relative to the signal's size over the run (RC's first u is zero)
            a, b = (np.stack([trial[axis][name] for trial in run]) for run in (theirs, mine))
            assert np.max(np.abs(b - a)) <= 1e-9 * np.max(np.abs(a)), (axis, name)
    ours = httpx.get(f"{service.url}/api/runs/{measured}/metrics", timeout=30).json()
    engine = httpx.get(f"{service.url}/api/runs/{simulated}/metrics", timeout=30).json()
    for name in ("mse", "effort"):  # the same code on the same signals: the same numbers, to rounding
        np.testing.assert_allclose(ours[name], engine[name], rtol=1e-8, atol=1e-12 * max(engine[name]))


@pytest.mark.parametrize(
    "scheme",
    [{"mode": "ilc", "models": 1, "error_path": "current"}, {"mode": "rc", "models": 2, "error_path": "previous"}],
    ids=["ilc-1-current", "rc-2-previous"],
)
def test_a_lockstep_run_is_the_in_process_rig_simulation(service: LiveService, tmp_path: Path, scheme: dict) -> None:
    spec = {"scheme": scheme, "trials": 4, "rig": RIG, "disturbance": SWAY}
    simulated = design_run(service, spec)
    saturated = httpx.get(f"{service.url}/api/runs/{simulated}", timeout=30).json()["summary"]["saturated_fraction"]
    assert saturated and saturated > 0  # the drive's limit bites in the engine's own run
    with bridge(service, simulated) as (process, port):
        report = _rig(spec, port)
        assert (report.trials, report.stopped, report.retransmitted) == (4, 0, 0)
        measured = measured_id(process)
        process.wait_for("ended: the rig ended the run after 4 trial(s)")
    _assert_equal_runs(service, simulated, measured, 4)


def test_the_compiled_export_against_the_rig_live_and_equal(service: LiveService, tmp_path: Path) -> None:
    """design -> export C -> compile -> the rig (friction + saturation) <-> bridge --compiled, TRIALS trials."""
    scheme = {"mode": "ilc", "models": 2, "error_path": "current"}
    spec = {"scheme": scheme, "trials": TRIALS, "axes": {"y": {}}, "rig": RIG, "disturbance": SWAY}
    simulated = design_run(service, spec)
    assert httpx.get(f"{service.url}/api/runs/{simulated}", timeout=30).json()["summary"]["saturated_fraction"] > 0
    for name, data in export_files(controller_export(spec, run_id=simulated), "c").items():  # what the API serves
        (tmp_path / name).write_bytes(data)
    library = tmp_path / "libilcrc.so"
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC"]
    done = subprocess.run(
        ["gcc", *flags, str(tmp_path / "ilcrc_controller.c"), "-o", str(library)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    with bridge(service, simulated, "--compiled", str(library)) as (process, port):
        rig = threading.Thread(target=_rig, args=(spec, port), daemon=True)
        rig.start()
        measured = measured_id(process)
        seen = events(service.url, measured)  # from its first trial or so to its end
        rig.join(timeout=60)
    assert wait_status(service.url, measured, {"done"})["progress"] == {"trial": TRIALS, "trials": TRIALS}
    progress = [data["trial"] for kind, data in seen if kind == "progress"]
    assert seen[-1] == ("done", {"status": "done"}) and progress[-1] == TRIALS and progress == sorted(progress)
    assert len(progress) >= 3, progress  # followed as it went, not only at the end
    _assert_equal_runs(service, simulated, measured, TRIALS)
