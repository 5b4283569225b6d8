"""`ilcrc rig simulate`: the engine's own plant and rig effects (`engine.rig.plant.RigPlant`: friction, saturation,
rate limit, quantisation, delay, resonance, noise, disturbances, reset error) behind the rig protocol, for tests
and demos of `ilcrc rig bridge`.

Per sample: measure every axis, send MEASURE, wait for the INPUT, apply it. Two paces:

- lockstep (default): as fast as the bridge answers. A MEASURE without an answer is sent again every
  `retry_s` (`retransmitted`); a bridge silent for `timeout_s` ends the run (the trial under way is not finished).
  With the same spec, the trials are the engine's in-process rig simulation to rounding.
- real time: sample i of the run is sent at t0 + i dt (sleeping, not spinning; `jitter` is how late it went
  out), and its INPUT must be back before its deadline, `deadline_s` after it was sent (default dt: before the next
  sample). A rig that fell behind its ticks (its own stall: the jitter) sends at once until it has caught up, each
  sample still given its deadline, so one stall of the rig is not counted against the bridge. An INPUT that misses
  its deadline is a `missed` deadline, and the rig's rule decides: `hold` applies the last input applied (the drive
  keeps its command) and goes on; `stop` sends ABORT and starts the next trial. An INPUT that arrives after its
  deadline is counted `late` and ignored.

A STOP from the bridge ends the trial it names (the next trial follows), or the run (codes LIMIT, SHUTDOWN).
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ilcrc.engine import prepare
from ilcrc.engine.rig.plant import RigPlant

from .protocol import RESET, Code, Datagram, Kind, ProtocolError

__all__ = ["BridgeGone", "RigReport", "RigSimulator"]

RULES = ("hold", "stop")


class BridgeGone(RuntimeError):
    """The bridge did not answer within the timeout."""


@dataclass
class RigReport:
    """What the rig saw: trials finished and stopped, per-sample round trips and tick jitter (us), counts."""

    mode: str
    dt: float
    trials: int = 0
    stopped: int = 0
    samples: int = 0
    missed: int = 0
    late: int = 0
    retransmitted: int = 0
    ended: str = ""
    round_trip_us: list[float] = field(default_factory=list)
    jitter_us: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """The report as JSON (percentiles, not every sample), with the machine's load."""
        return {
            "mode": self.mode,
            "dt": self.dt,
            "trials": self.trials,
            "stopped": self.stopped,
            "samples": self.samples,
            "missed_deadlines": self.missed,
            "late_replies": self.late,
            "retransmitted": self.retransmitted,
            "round_trip_us": _percentiles(self.round_trip_us),
            "jitter_us": _percentiles(self.jitter_us),
            "load": list(os.getloadavg()),
            "ended": self.ended,
        }

    def text(self) -> str:
        s = self.summary()
        rt, jit = s["round_trip_us"], s["jitter_us"]
        line = (
            f"{self.mode}: {self.trials} trial(s) finished, {self.stopped} stopped, {self.samples} samples; round trip "
            f"p50 {rt['p50']:.0f} us, p99 {rt['p99']:.0f} us, max {rt['max']:.0f} us; missed deadlines {self.missed}, "
            f"late replies {self.late}, retransmitted {self.retransmitted}"
        )
        if self.mode == "real time":
            line += f"; tick jitter p50 {jit['p50']:.0f} us, p99 {jit['p99']:.0f} us, max {jit['max']:.0f} us"
        load = ", ".join(f"{x:.2f}" for x in s["load"])
        return f"{line}; load {load}; ended: {self.ended}"


def _percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"p50": 0.0, "p99": 0.0, "max": 0.0}
    p50, p99 = np.percentile(values, [50, 99])
    return {"p50": float(p50), "p99": float(p99), "max": float(np.max(values))}


class _TrialStopped(Exception):
    """The bridge stopped the trial (STOP with code LOST or PROTOCOL), or the rig's rule did."""


class _RunStopped(Exception):
    """The bridge ended the run (STOP with code LIMIT or SHUTDOWN)."""


def _warm(problem: Any, *, ilc: bool) -> None:
    """One sample of a throwaway plant, so that the kernels are compiled before the first tick (in real time the
    first compile, about 0.8 s, would otherwise be a stall of the rig at trial 1, sample 0)."""
    plant = RigPlant(problem, 1, ilc=ilc)
    plant.start_trial(0)
    plant.measure()
    plant.apply(np.zeros(problem.plant.p))


class RigSimulator:
    """The spec's axes as a rig talking to the bridge at `peer` over `sock` (unconnected; it is connected here)."""

    def __init__(
        self,
        spec: dict[str, Any],
        sock: socket.socket,
        peer: tuple[str, int],
        *,
        realtime: bool = False,
        deadline_s: float | None = None,
        on_late: str = "hold",
        trials: int | None = None,
        timeout_s: float = 5.0,
        retry_s: float = 0.2,
    ) -> None:
        if on_late not in RULES:
            raise ValueError(f"on_late must be one of {RULES}, got {on_late!r}")
        problem = prepare(spec)
        self.ilc = problem.spec.scheme.mode == "ilc"
        self.trials = trials or problem.spec.trials
        self.problems = problem.axes
        self.plants = [RigPlant(p, self.trials, ilc=self.ilc) for p in self.problems]
        _warm(self.problems[0], ilc=self.ilc)
        self.n = self.problems[0].n_samples
        self.dt = self.problems[0].plant.dt
        self.inputs = [p.plant.p for p in self.problems]
        self.sock, self.realtime, self.on_late = sock, realtime, on_late
        self.deadline_s = self.dt if deadline_s is None else deadline_s
        self.timeout_s, self.retry_s = timeout_s, retry_s
        self.report = RigReport(mode="real time" if realtime else "lockstep", dt=self.dt)
        sock.connect(peer)
        self._u_last = [np.zeros(p) for p in self.inputs]

    def run(self) -> RigReport:
        """HELLO, every trial, END; BridgeGone if the bridge stops answering."""
        welcome = self._ask(Datagram(Kind.HELLO), Kind.WELCOME)
        self._check(welcome.values)
        t0 = time.monotonic() + 10 * self.dt
        tick = 0
        try:
            for k in range(1, self.trials + 1):
                for plant in self.plants:
                    plant.start_trial(k - 1)
                self._u_last = [np.zeros(p) for p in self.inputs]
                try:
                    for i in range(self.n):
                        self._sample(k, i, t0 + tick * self.dt)
                        tick += 1
                    self.report.trials += 1
                except _TrialStopped:
                    self.report.stopped += 1
                    tick += self.n - i
        except _RunStopped as stop:
            self.report.ended = str(stop)
            return self.report
        self._ask(Datagram(Kind.END), Kind.END)
        self.report.ended = f"the rig ran its {self.trials} trial(s)"
        return self.report

    def _check(self, values: np.ndarray) -> None:
        dt, n, outputs, inputs, resets, _ = values
        mine = (self.dt, self.n, sum(p.plant.m for p in self.problems), sum(self.inputs), float(self.ilc))
        if (dt, int(n), int(outputs), int(inputs), resets) != mine:
            raise ValueError(
                f"the bridge's controller (dt {dt:g}, N {n:g}, {outputs:g} outputs, {inputs:g} inputs, resets "
                f"{resets:g}) is not this spec's (dt {mine[0]:g}, N {mine[1]}, {mine[2]}, {mine[3]}, {mine[4]:g})"
            )

    def _sample(self, k: int, i: int, tick: float) -> None:
        ys = np.concatenate([plant.measure() for plant in self.plants])
        gram = Datagram(Kind.MEASURE, k, i, ys, flags=RESET if self.ilc and i == 0 else 0).encode()
        if self.realtime:
            pause = tick - time.monotonic()
            if pause > 0:
                time.sleep(pause)
            self.report.jitter_us.append((time.monotonic() - tick) * 1e6)
        sent = time.perf_counter()
        self._send(gram)
        u = self._reply(k, i, gram, time.monotonic() + self.deadline_s)
        self.report.samples += 1
        if u is None:
            self.report.missed += 1
            if self.on_late == "stop":
                self._send(Datagram(Kind.ABORT, k, i, code=Code.DEADLINE).encode())
                raise _TrialStopped
            us = self._u_last
        else:
            self.report.round_trip_us.append((time.perf_counter() - sent) * 1e6)
            us = np.split(u, np.cumsum(self.inputs)[:-1])
        for plant, u_axis in zip(self.plants, us, strict=True):
            plant.apply(u_axis)
        self._u_last = us

    def _reply(self, k: int, i: int, gram: bytes, deadline: float) -> np.ndarray | None:
        """The INPUT for (k, i): lockstep waits (sending again every retry_s, BridgeGone after timeout_s), real
        time waits until `deadline` (monotonic) and gives None when it passes."""
        give_up = time.monotonic() + self.timeout_s
        resend = time.monotonic() + self.retry_s
        while True:
            now = time.monotonic()
            if self.realtime and now >= deadline:
                return None
            if now >= give_up:
                raise BridgeGone(f"the bridge did not answer trial {k}, sample {i} within {self.timeout_s:g} s")
            if not self.realtime and now >= resend:
                self._send(gram)
                self.report.retransmitted += 1
                resend = now + self.retry_s
            wait = (deadline if self.realtime else min(resend, give_up)) - now
            self.sock.settimeout(max(wait, 1e-6))
            try:
                answer = Datagram.decode(self.sock.recv(65536))
            except (TimeoutError, ConnectionRefusedError, ProtocolError):
                continue
            if answer.kind == Kind.INPUT and (answer.trial, answer.sample) == (k, i):
                return answer.values
            if answer.kind == Kind.INPUT:
                self.report.late += 1  # after its deadline (real time), or a repeat after a retransmission
            elif answer.kind == Kind.STOP and answer.code in (Code.LIMIT, Code.SHUTDOWN):
                raise _RunStopped(f"the bridge ended the run ({answer.code.name}) at trial {answer.trial}")
            elif answer.kind == Kind.STOP and answer.trial == k:
                raise _TrialStopped

    def _ask(self, gram: Datagram, kind: Kind) -> Datagram:
        """Send `gram` until an answer of `kind` comes (BridgeGone after timeout_s)."""
        give_up = time.monotonic() + self.timeout_s
        data = gram.encode()
        while time.monotonic() < give_up:
            self._send(data)
            self.sock.settimeout(self.retry_s)
            try:
                answer = Datagram.decode(self.sock.recv(65536))
            except (TimeoutError, ConnectionRefusedError, ProtocolError):
                continue
            if answer.kind == kind:
                return answer
        raise BridgeGone(f"the bridge did not answer {gram.kind.name} within {self.timeout_s:g} s")

    def _send(self, data: bytes) -> None:
        """Send to the bridge; a refusal (nobody listening yet, or any more) is a datagram lost."""
        with contextlib.suppress(ConnectionRefusedError):
            self.sock.send(data)
