"""Datagrams that do not come in order, each with its documented outcome, counted: the test plays the rig against a
real `ilcrc rig bridge` (a lost measurement: held or stopped; a repeated one), and the bridge against a real
`ilcrc rig simulate --realtime` (a reply after its deadline: the input held, or the trial stopped)."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
from pathlib import Path

import httpx
import numpy as np
import pytest

from ilcrc.engine import design_axes
from ilcrc.engine.stepper import Stepper
from ilcrc.rig_link.protocol import RESET, Code, Datagram, Kind
from tests.support.api import wait_status
from tests.support.live_server import LiveService, service_env

from .conftest import bridge, design_run, measured_id, simulate, spec_file, trial_signals

pytestmark = pytest.mark.slow  # left out of --quick: a live service, a bridge and a rig per test

SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "samples": 20, "trials": 3, "axes": {"x": {}}}
N = 20
Y = 1e-3 * np.sin(np.arange(3 * N) / 3).reshape(3, N)
"""The measured y the test's rig reports, trial by trial."""


class Rig:
    """The test as the rig: MEASURE and wait for the answer."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(("127.0.0.1", port))
        self.sock.settimeout(30)

    def ask(self, gram: Datagram) -> Datagram:
        self.sock.send(gram.encode())
        return Datagram.decode(self.sock.recv(65536))

    def measure(self, k: int, i: int) -> Datagram:
        return self.ask(Datagram(Kind.MEASURE, k, i, np.array([Y[k - 1, i]]), flags=RESET if i == 0 else 0))


def _expected(ys: list[np.ndarray]) -> list[np.ndarray]:
    """u of a fresh Stepper fed e = r - y, trial by trial (reset between)."""
    ((problem, des),) = design_axes(SPEC)
    stepper, out = Stepper(des), []
    for k, y in enumerate(ys):
        if k:
            stepper.end_trial()
        out.append(np.array([stepper.step(problem.reference[i] - y[i : i + 1])[0] for i in range(N)]))
    return out


def test_a_lost_measurement_is_held_counted_and_a_repeated_one_answered_again(service: LiveService) -> None:
    run_id = design_run(service, SPEC)
    with bridge(service, run_id) as (process, port):
        rig = Rig(port)
        welcome = rig.ask(Datagram(Kind.HELLO))
        assert welcome.kind == Kind.WELCOME and welcome.values.tolist() == [0.01, N, 1, 1, 1, 3]
        got = np.zeros((2, N))
        for i in range(N):
            if i != 5:  # sample 5's MEASURE is lost on its way
                reply = rig.measure(1, i)
                assert (reply.kind, reply.trial, reply.sample) == (Kind.INPUT, 1, i)
                got[0, i] = reply.values[0]
        for i in range(N):
            reply = rig.measure(2, i)
            got[1, i] = reply.values[0]
            if i == 3:
                assert rig.measure(2, 3).encode() == reply.encode()  # its INPUT was lost: answered again, the same
        assert rig.ask(Datagram(Kind.END)).kind == Kind.END
        measured = measured_id(process)
        status, stderr = process.finish()
        assert status == 0, stderr
    held = Y[:2].copy()
    held[0, 5] = Y[0, 4]  # the bridge stepped sample 5 with the last y it had
    expected = _expected(list(held))
    answered = np.r_[0:5, 6:N]
    np.testing.assert_allclose(got[0, answered], expected[0][answered], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got[1], expected[1], rtol=1e-12, atol=1e-15)
    run = wait_status(service.url, measured, {"done"})
    records = run["measurement"]["trials"]
    assert records[0] == {"trial": 1, "rig_trial": 1, "lost": 1, "held": 1, "repeated": 0}
    assert records[1] == {"trial": 2, "rig_trial": 2, "lost": 0, "held": 0, "repeated": 1}
    stored = trial_signals(service, measured, 1)["x"]
    assert stored["y"][5, 0] == Y[0, 4] and stored["y"][4, 0] == Y[0, 4]
    np.testing.assert_allclose(stored["u"][:, 0], expected[0], rtol=1e-12, atol=1e-15)


def test_with_on_miss_stop_a_lost_measurement_stops_the_trial_and_leaves_no_trace(service: LiveService) -> None:
    run_id = design_run(service, SPEC)
    with bridge(service, run_id, "--on-miss", "stop") as (process, port):
        rig = Rig(port)
        rig.ask(Datagram(Kind.HELLO))
        for i in range(5):
            assert rig.measure(1, i).kind == Kind.INPUT
        stop = rig.measure(1, 6)
        assert (stop.kind, stop.trial, stop.code) == (Kind.STOP, 1, Code.LOST)
        assert rig.measure(1, 7).kind == Kind.STOP  # the trial stays stopped
        got = np.array([rig.measure(2, i).values[0] for i in range(N)])
        assert rig.ask(Datagram(Kind.END)).kind == Kind.END
        measured = measured_id(process)
        assert process.finish()[0] == 0
    # trial 2 is the controller's first kept trial: it starts from where trial 1 started
    np.testing.assert_allclose(got, _expected([Y[1]])[0], rtol=1e-12, atol=1e-15)
    run = wait_status(service.url, measured, {"done"})
    assert run["progress"] == {"trial": 1, "trials": 1}
    assert run["measurement"]["trials"] == [{"trial": 1, "rig_trial": 2, "lost": 0, "held": 0, "repeated": 0}]


def test_a_trial_starting_without_reset_is_refused_for_ilc(service: LiveService) -> None:
    run_id = design_run(service, SPEC)
    with bridge(service, run_id) as (_, port):
        rig = Rig(port)
        rig.ask(Datagram(Kind.HELLO))
        stop = rig.ask(Datagram(Kind.MEASURE, 1, 0, np.array([0.0])))  # no RESET flag
        assert (stop.kind, stop.code) == (Kind.STOP, Code.PROTOCOL)
        assert rig.ask(Datagram(Kind.END)).kind == Kind.END


@pytest.mark.parametrize("rule", ["hold", "stop"])
def test_a_reply_after_its_deadline_is_counted_and_gets_the_rigs_rule(tmp_path: Path, rule: str) -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(60)
    report = tmp_path / "rig.json"
    rig = simulate(
        spec_file(tmp_path, SPEC),
        sock.getsockname()[1],
        "--realtime",
        "--deadline-ms",
        "200",
        "--on-late",
        rule,
        "--json",
        str(report),
    )
    seen: list[tuple[Kind, int, int, int]] = []
    while True:
        gram, peer = sock.recvfrom(65536)
        got = Datagram.decode(gram)
        seen.append((got.kind, got.trial, got.sample, got.code))
        if got.kind == Kind.HELLO:
            sock.sendto(Datagram(Kind.WELCOME, values=np.array([0.01, N, 1, 1, 1, 3.0])).encode(), peer)
        elif got.kind == Kind.MEASURE:
            answer = Datagram(Kind.INPUT, got.trial, got.sample, np.zeros(1)).encode()
            if (got.trial, got.sample) == (1, 7):  # answered 0.3 s later, after its 0.2 s deadline
                threading.Timer(0.3, sock.sendto, (answer, peer)).start()
            else:
                sock.sendto(answer, peer)
        elif got.kind == Kind.END:
            sock.sendto(Datagram(Kind.END).encode(), peer)
            break
    status, stderr = rig.finish()
    assert status == 0, stderr
    counts = json.loads(report.read_text())
    assert (counts["missed_deadlines"], counts["late_replies"]) == (1, 1)
    measures = [(k, i) for kind, k, i, _ in seen if kind == Kind.MEASURE]
    if rule == "hold":  # the drive kept u(6) and the trial went on
        assert (counts["trials"], counts["stopped"]) == (3, 0) and len(measures) == 3 * N
    else:
        assert (counts["trials"], counts["stopped"]) == (2, 1)
        assert (Kind.ABORT, 1, 7, Code.DEADLINE) in seen
        assert measures[7:9] == [(1, 7), (2, 0)]  # the next trial started at once


def test_a_service_that_refuses_nothing_still_gets_only_whole_trials(service: LiveService) -> None:
    """A trial the rig abandons (ABORT) is not stored: the measured run holds whole trials only."""
    run_id = design_run(service, SPEC)
    with bridge(service, run_id) as (process, port):
        rig = Rig(port)
        rig.ask(Datagram(Kind.HELLO))
        for i in range(N):
            rig.measure(1, i)
        for i in range(4):
            rig.measure(2, i)
        rig.sock.send(Datagram(Kind.ABORT, 2, 4, code=Code.DEADLINE).encode())
        assert rig.ask(Datagram(Kind.END)).kind == Kind.END
        measured = measured_id(process)
        assert process.finish()[0] == 0
    run = wait_status(service.url, measured, {"done"})
    assert run["progress"] == {"trial": 1, "trials": 1}
    metrics = httpx.get(f"{service.url}/api/runs/{measured}/metrics", timeout=30).json()
    assert len(metrics["mse"]) == 1


def test_a_trial_beyond_the_runs_trials_gets_stop_limit_and_ends_the_run(service: LiveService) -> None:
    run_id = design_run(service, SPEC)
    with bridge(service, run_id, "--trials", "2") as (process, port):
        rig = Rig(port)
        rig.ask(Datagram(Kind.HELLO))
        for k in (1, 2):
            for i in range(N):
                assert rig.measure(k, i).kind == Kind.INPUT
        stop = rig.measure(3, 0)
        assert (stop.kind, stop.trial, stop.code) == (Kind.STOP, 3, Code.LIMIT)
        measured = measured_id(process)
        status, stderr = process.finish()  # the bridge ends the run itself: the rig need not say END
        assert status == 0, stderr
    run = wait_status(service.url, measured, {"done"})
    assert run["progress"] == {"trial": 2, "trials": 2}
    assert run["measurement"]["ended"] == "the measured run has its 2 trial(s)"


def test_a_measured_run_is_not_bridged_the_message_names_its_design_run(service: LiveService) -> None:
    run_id = design_run(service, SPEC)
    opened = httpx.post(f"{service.url}/api/runs/{run_id}/measured", json={"trials": 1, "source": {}}, timeout=30)
    assert opened.status_code == 201, opened.text
    measured = opened.json()["id"]
    args = ["rig", "bridge", "--run", str(measured), "--listen", "127.0.0.1:0", "--url", service.url]
    done = subprocess.run(
        [sys.executable, "-m", "ilcrc.cli", *args], capture_output=True, text=True, timeout=60, env=service_env()
    )
    assert done.returncode == 2, done
    assert f"run {measured} is measured: bridge its design run {run_id}" in done.stderr
