"""`ilcrc rig bridge`: the designed controller of a stored run, per sample, against a rig over UDP (`protocol`), every
finished trial streamed to the service as a measured run (`recorder`).

Per MEASURE of trial k, sample i: e = r(i) - y for every axis, u = the controller's step, INPUT back at once. What
the bridge does with a datagram that does not come in order is its rule, counted in the trial's record:

- a MEASURE of the sample answered last (the rig lost the INPUT): the same INPUT again (`repeated`);
- samples skipped (their MEASURE lost): with `on_miss="hold"` the controller steps through each missing sample with
  the last measured y held (its rings stay aligned with the period; the u computed there reaches nobody) and the
  trial goes on (`lost`, `held`); with `on_miss="stop"` the trial ends with STOP (code LOST);
- a MEASURE older than the current sample, or of an earlier trial: ignored (`stale`);
- a trial that ends early (STOP, an ABORT from the rig, or the rig starting the next trial before finishing this
  one) is not kept, and the controller is put back to its state at that trial's start.

ILC: a trial's first MEASURE must carry RESET (the rig reset its plant), and the controller's reset is applied
there; RC must not set it. A trial is kept when its N samples are answered; the run ends at END (answered with END
once the measured run is closed), after `trials` trials (the next trial's MEASURE gets STOP, code LIMIT), when the
rig has been silent for `idle_timeout` s, or on SIGTERM/SIGINT (STOP, code SHUTDOWN, to the rig). Every finished
trial is kept in every case.
"""

from __future__ import annotations

import signal
import socket
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ilcrc.engine.problem import AxisProblem

from .controllers import AxisController
from .protocol import RESET, Code, Datagram, Kind, ProtocolError
from .recorder import Recorder

__all__ = ["Bridge", "BridgeReport"]

RULES = ("hold", "stop")
STEP_SAMPLES = 500_000
"""The controller's step time is kept for this many samples (its percentiles in the report)."""


@dataclass
class BridgeReport:
    """What the bridge did: trials kept, counts over the run, and why it ended."""

    kept: int = 0
    stopped: int = 0
    lost: int = 0
    held: int = 0
    repeated: int = 0
    stale: int = 0
    malformed: int = 0
    ended: str = ""
    step_us: list[float] = field(default_factory=list)

    def text(self) -> str:
        step = np.percentile(self.step_us, [50, 99]) if self.step_us else (0.0, 0.0)
        return (
            f"{self.kept} trial(s) kept, {self.stopped} stopped; lost {self.lost}, held {self.held}, repeated "
            f"{self.repeated}, stale {self.stale}, malformed {self.malformed}; controller step p50 {step[0]:.1f} us, "
            f"p99 {step[1]:.1f} us; ended: {self.ended}"
        )


class Bridge:
    """One bridge session on a bound UDP socket; `serve()` runs it to its end."""

    def __init__(
        self,
        controllers: list[tuple[AxisProblem, AxisController]],
        sock: socket.socket,
        recorder: Recorder | None,
        *,
        ilc: bool,
        trials: int,
        on_miss: str = "hold",
        idle_timeout: float = 10.0,
    ) -> None:
        if on_miss not in RULES:
            raise ValueError(f"on_miss must be one of {RULES}, got {on_miss!r}")
        self.problems = [p for p, _ in controllers]
        self.axes = [c for _, c in controllers]
        self.sock, self.recorder, self.ilc, self.trials = sock, recorder, ilc, trials
        self.on_miss, self.idle_timeout = on_miss, idle_timeout
        self.n = self.problems[0].n_samples
        self.outputs = [p.plant.m for p in self.problems]
        self.inputs = [p.plant.p for p in self.problems]
        self.report = BridgeReport()
        self._stop_signal: str | None = None
        self._current: int | None = None  # the rig's trial number being answered
        self._next = 0  # its next sample
        self._dead = False  # the current trial was stopped: its later MEASUREs get STOP again
        self._dead_code = Code.NONE
        self._last: tuple[int, int, bytes] | None = None
        self._peer: Any = None
        self._y_held = [np.zeros(m) for m in self.outputs]
        self._snapshot: list[Any] = []
        self._signals: dict[str, np.ndarray] = {}
        self._trial_counts = {"lost": 0, "held": 0, "repeated": 0}

    def welcome(self) -> Datagram:
        dt = self.problems[0].plant.dt
        values = [dt, self.n, sum(self.outputs), sum(self.inputs), float(self.ilc), self.trials]
        return Datagram(Kind.WELCOME, values=np.array(values, dtype=float))

    def serve(self) -> BridgeReport:
        """Answer the rig until the run ends (END, trials, silence, a signal, the service refusing a trial)."""
        previous = {sig: signal.signal(sig, self._on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}
        self.sock.settimeout(0.2)
        silent_since = time.monotonic()
        try:
            while True:
                if self._stop_signal is not None:
                    self._send(Datagram(Kind.STOP, self._current or 0, self._next, code=Code.SHUTDOWN))
                    return self._end(f"the bridge was stopped ({self._stop_signal})")
                if self.recorder is not None and self.recorder.failure is not None:
                    self._send(Datagram(Kind.STOP, self._current or 0, self._next, code=Code.SHUTDOWN))
                    return self._end(self.recorder.failure)
                try:
                    data, peer = self.sock.recvfrom(65536)
                except TimeoutError:
                    if time.monotonic() - silent_since > self.idle_timeout and self._peer is not None:
                        return self._end(f"the rig was silent for {self.idle_timeout:g} s")
                    continue
                silent_since = time.monotonic()
                if self._handle(data, peer):
                    return self.report
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def _on_signal(self, signum: int, _frame: Any) -> None:
        self._stop_signal = signal.Signals(signum).name

    def _handle(self, data: bytes, peer: Any) -> bool:
        """One datagram; True when the run is over."""
        try:
            gram = Datagram.decode(data)
        except ProtocolError:
            self.report.malformed += 1
            return False
        self._peer = peer
        if gram.kind in (Kind.HELLO, Kind.MEASURE) and self.recorder is not None and self.recorder.run_id is None:
            print(f"measured run {self.recorder.open()} opened for the rig at {peer[0]}:{peer[1]}", flush=True)
        if gram.kind == Kind.HELLO:
            self._send(self.welcome())
        elif gram.kind == Kind.MEASURE:
            if self._current != gram.trial and self.report.kept >= self.trials:  # a trial beyond the run's
                self._send(Datagram(Kind.STOP, gram.trial, gram.sample, code=Code.LIMIT))
                self._end(f"the measured run has its {self.trials} trial(s)")
                return True
            self._measure(gram)
        elif gram.kind == Kind.ABORT:
            if gram.trial == self._current and not self._dead:
                self._drop_trial()
        elif gram.kind == Kind.END:
            self._end(f"the rig ended the run after {self.report.kept} trial(s)")
            self._send(Datagram(Kind.END))
            return True
        else:
            self.report.malformed += 1
        return False

    def _measure(self, gram: Datagram) -> None:
        k, i = gram.trial, gram.sample
        if self._last is not None and self._last[:2] == (k, i):
            self.report.repeated += 1
            self._trial_counts["repeated"] += 1
            self.sock.sendto(self._last[2], self._peer)
            return
        if self._current is None or k > self._current:
            if not self._start_trial(gram):
                return
        elif k < self._current or i < self._next:
            self.report.stale += 1
            return
        if self._dead:
            self._send(Datagram(Kind.STOP, k, i, code=self._dead_code))
            return
        if gram.values.size != sum(self.outputs) or i >= self.n:
            self.report.malformed += 1
            self._stop_trial(k, i, Code.PROTOCOL)
            return
        if i > self._next and not self._hold_through(k, i):
            return
        ys = np.split(gram.values, np.cumsum(self.outputs)[:-1])
        t0 = time.perf_counter()
        us = [ctrl.step(p.reference[i], y) for p, ctrl, y in zip(self.problems, self.axes, ys, strict=True)]
        if len(self.report.step_us) < STEP_SAMPLES:
            self.report.step_us.append((time.perf_counter() - t0) * 1e6)
        reply = Datagram(Kind.INPUT, k, i, values=np.concatenate(us)).encode()
        self.sock.sendto(reply, self._peer)
        self._last = (k, i, reply)
        self._record(i, ys, us, held=False)
        self._next = i + 1
        if self._next == self.n:
            self._keep_trial()

    def _start_trial(self, gram: Datagram) -> bool:
        """A new trial number: drop an unfinished one, check RESET, reset (ILC) and remember the state."""
        if self._current is not None and not self._dead and self._next < self.n and self._next > 0:
            self._drop_trial()
        self._current, self._next, self._dead = gram.trial, 0, False
        if gram.sample == 0 and bool(gram.flags & RESET) != self.ilc:  # ILC starts from a reset plant, RC never
            self.report.malformed += 1
            self._snapshot = [ctrl.snapshot() for ctrl in self.axes]
            self._stop_trial(gram.trial, 0, Code.PROTOCOL)
            return False
        if self.ilc:
            for ctrl in self.axes:
                ctrl.end_trial()
        self._snapshot = [ctrl.snapshot() for ctrl in self.axes]
        self._signals = {"y": np.zeros((self.n, sum(self.outputs))), "u": np.zeros((self.n, sum(self.inputs)))}
        self._trial_counts = {"lost": 0, "held": 0, "repeated": 0}
        return True

    def _hold_through(self, k: int, i: int) -> bool:
        """Samples _next .. i - 1 were lost: step through them with y held (hold), or stop the trial."""
        missing = i - self._next
        self.report.lost += missing
        self._trial_counts["lost"] += missing
        if self.on_miss == "stop":
            self._stop_trial(k, i, Code.LOST)
            return False
        for j in range(self._next, i):
            us = [
                ctrl.step(p.reference[j], y) for p, ctrl, y in zip(self.problems, self.axes, self._y_held, strict=True)
            ]
            self._record(j, self._y_held, us, held=True)
        self.report.held += missing
        self._trial_counts["held"] += missing
        return True

    def _record(self, i: int, ys: list[np.ndarray], us: list[np.ndarray], *, held: bool) -> None:
        self._signals["y"][i] = np.concatenate(ys)
        self._signals["u"][i] = np.concatenate(us)
        if not held:
            self._y_held = [y.copy() for y in ys]

    def _keep_trial(self) -> None:
        self.report.kept += 1
        if self.recorder is not None:
            axes, y_at, u_at = {}, 0, 0
            for p, m, pp in zip(self.problems, self.outputs, self.inputs, strict=True):
                axes[p.name] = {
                    "y": self._signals["y"][:, y_at : y_at + m],
                    "u": self._signals["u"][:, u_at : u_at + pp],
                }
                y_at, u_at = y_at + m, u_at + pp
            self.recorder.add(self.report.kept, axes, {"rig_trial": self._current or 0, **self._trial_counts})
        self._dead, self._dead_code = True, Code.PROTOCOL  # the trial is complete: a further sample is malformed

    def _stop_trial(self, k: int, i: int, code: Code) -> None:
        self._send(Datagram(Kind.STOP, k, i, code=code))
        self._drop_trial()
        self._dead_code = code

    def _drop_trial(self) -> None:
        """The current trial is not kept: the controller goes back to its state at the trial's start."""
        for ctrl, state in zip(self.axes, self._snapshot, strict=True):
            ctrl.restore(state)
        self.report.stopped += 1
        self._dead, self._dead_code = True, Code.NONE

    def _send(self, gram: Datagram) -> None:
        if self._peer is not None:
            self.sock.sendto(gram.encode(), self._peer)

    def _end(self, why: str) -> BridgeReport:
        if self._current is not None and not self._dead and 0 < self._next < self.n:
            self._drop_trial()
        self.report.ended = why
        if self.recorder is not None:
            self.recorder.close(why)
        return self.report
