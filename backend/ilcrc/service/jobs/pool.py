"""The local executor: at most `workers` jobs at a time, in warm worker processes forked from a forkserver
that has the engine imported already. Queued jobs start by priority (a user's run before a study's), then in
order of submission.

A worker serves one job after another (`worker.serve`): it keeps the engine's in-memory state (Riccati
solutions, caches) between runs, so a run costs what it costs in process. The pool starts its workers
when it starts and waits (at most `ready_timeout_s`) until each has run `worker.warm_up` and said
"ready", so that the first run a user submits pays for its own design, not for a new process's first
engine calls beside the service's start (a cold default run right after the start: 1.0-3.2 s, median
1.6 s, against 2.2-4.8 s, median 3.6 s, without; load 11-13). A worker that dies (a crash, SIGKILL, or
a cancel of a run that does not stop within `cancel_grace_s`, which terminates it) fails or cancels
only its run and is replaced at the next start.
"""

from __future__ import annotations

import contextlib
import ctypes
import heapq
import itertools
import logging
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing import forkserver
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from ilcrc.engine import RunProblem

from .executor import JobCancelled, JobEvent, JobFailed, JobProgress, JobStarted, Priority, deliver
from .worker import event_of

__all__ = ["ProcessPool"]

log = logging.getLogger(__name__)


@dataclass
class _Worker:
    """A worker process, the service's end of its duplex pipe, and its stop flag."""

    proc: Any
    conn: Connection
    stop: Any

    def close(self) -> None:
        if self.proc.is_alive():
            self.proc.terminate()
        self.proc.join(timeout=5)
        self.conn.close()


@dataclass
class _Active:
    run_id: int
    worker: _Worker
    cancel_deadline: float | None = None
    ended: bool = False


_Pending = tuple[int, int, int, RunProblem]
"""A queued job as the heap orders it: (-priority, submission number, run id, problem)."""


@dataclass
class _State:
    pending: list[_Pending] = field(default_factory=list)  # a heap
    active: dict[int, _Active] = field(default_factory=dict)
    idle: list[_Worker] = field(default_factory=list)
    dropped: list[int] = field(default_factory=list)  # cancelled before they started, not yet reported


class ProcessPool:
    """`Executor` over local processes; see the module docstring."""

    def __init__(
        self,
        workers: int,
        *,
        cancel_grace_s: float = 2.0,
        solutions_dir: Path | None = None,
        nice: int = 0,
        ready_timeout_s: float = 60.0,
    ) -> None:
        self.workers = workers
        self.ready_timeout_s = ready_timeout_s
        self.cancel_grace_s = cancel_grace_s
        self.solutions_dir = solutions_dir
        self.nice = nice
        self._ctx = mp.get_context("forkserver")
        self._ctx.set_forkserver_preload(["ilcrc.service.jobs.worker"])
        self._state = _State()
        self._submitted = itertools.count()
        self._lock = threading.Lock()
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self._on_event: Callable[[JobEvent], None] = lambda _event: None

    def start(self, on_event: Callable[[JobEvent], None]) -> None:
        """Start the workers (the forkserver imports the engine first: about a second), then the loop."""
        self._on_event = on_event
        # The forkserver inherits this environment, with one BLAS thread (set by `ilcrc/__init__.py`):
        # the pool is the parallelism.
        forkserver.ensure_running()
        self._spawn_idle()
        self._await_ready()
        self._thread = threading.Thread(target=self._loop, name="ilcrc-jobs", daemon=True)
        self._thread.start()

    def submit(self, run_id: int, problem: RunProblem, *, priority: Priority) -> None:
        with self._lock:
            heapq.heappush(self._state.pending, (-priority, next(self._submitted), run_id, problem))
        self._wake()

    def cancel(self, run_id: int) -> None:
        with self._lock:
            kept = [job for job in self._state.pending if job[2] != run_id]
            if len(kept) < len(self._state.pending):
                self._state.pending = kept
                heapq.heapify(kept)
                self._state.dropped.append(run_id)
            active = self._state.active.get(run_id)
            if active is not None and active.cancel_deadline is None:
                active.worker.stop.set()
                active.cancel_deadline = time.monotonic() + self.cancel_grace_s
        self._wake()

    def shutdown(self) -> None:
        self._closing.set()
        self._wake()
        if self._thread is not None:
            self._thread.join(timeout=10)
        with self._lock:
            workers = [job.worker for job in self._state.active.values()] + self._state.idle
            self._state.active.clear()
            self._state.idle.clear()
        for worker in workers:
            worker.close()

    def problem(self) -> str | None:
        if self._thread is None or not self._thread.is_alive():
            return "the worker pool's thread is not running"
        return None

    def _wake(self) -> None:
        self._wake_w.send_bytes(b"")

    def _emit(self, event: JobEvent) -> None:
        deliver(self._on_event, event)

    def _loop(self) -> None:
        while not self._closing.is_set():
            self._start_pending()
            waitables: list[Any] = [self._wake_r]
            for job in self._state.active.values():
                waitables += [job.worker.conn, job.worker.proc.sentinel]
            waitables += [worker.proc.sentinel for worker in self._state.idle]
            wait(waitables, timeout=0.5)
            while self._wake_r.poll():
                self._wake_r.recv_bytes()
            with self._lock:
                dropped, self._state.dropped = self._state.dropped, []
            for run_id in dropped:
                self._emit(JobCancelled(run_id))
            for job in list(self._state.active.values()):
                self._service(job)
            self._reap_idle()

    def _spawn(self) -> _Worker:
        ours, theirs = self._ctx.Pipe(duplex=True)
        stop = self._ctx.Event()
        proc = self._ctx.Process(
            target=_target, args=(theirs, stop, self.solutions_dir, self.nice), name="ilcrc-worker", daemon=True
        )
        proc.start()
        theirs.close()
        return _Worker(proc, ours, stop)

    def _spawn_idle(self) -> None:
        """Start the workers now, so that the first run does not wait for a process."""
        with self._lock:
            while len(self._state.idle) + len(self._state.active) < self.workers and not self._closing.is_set():
                self._state.idle.append(self._spawn())

    def _await_ready(self) -> None:
        """Read each idle worker's ("ready",), for at most `ready_timeout_s` in all (a worker that is late
        still serves: `_drain` skips its ready message when it comes)."""
        deadline = time.monotonic() + self.ready_timeout_s
        with self._lock:
            workers = list(self._state.idle)
        for worker in workers:
            with contextlib.suppress(EOFError, OSError):  # it died: `_reap_idle` replaces it
                if worker.conn.poll(max(deadline - time.monotonic(), 0.0)):
                    worker.conn.recv()

    def _reap_idle(self) -> None:
        """Forget idle workers that died (they are replaced when a job needs one)."""
        with self._lock:
            dead = [worker for worker in self._state.idle if worker.proc.exitcode is not None]
            self._state.idle = [worker for worker in self._state.idle if worker.proc.exitcode is None]
        for worker in dead:
            log.warning("an idle worker process ended (exit code %s); it will be replaced", worker.proc.exitcode)
            worker.close()

    def _start_pending(self) -> None:
        while True:
            with self._lock:
                if not self._state.pending or len(self._state.active) >= self.workers:
                    return
                _priority, _number, run_id, problem = heapq.heappop(self._state.pending)
                worker = self._state.idle.pop() if self._state.idle else self._spawn()
                worker.stop.clear()
                self._state.active[run_id] = _Active(run_id, worker)
                with contextlib.suppress(OSError):  # it died since it was last seen: `_service` fails the run
                    worker.conn.send(problem)
            self._emit(JobStarted(run_id))

    def _service(self, job: _Active) -> None:
        """Forward the job's messages; notice its end, a crash, or an overdue cancel."""
        worker = job.worker
        exited = worker.proc.exitcode is not None
        self._drain(job)
        if exited:
            worker.proc.join(timeout=5)
            self._drain(job)
            if not job.ended:
                cancelled = job.cancel_deadline is not None
                event = (
                    JobCancelled(job.run_id)
                    if cancelled
                    else JobFailed(
                        job.run_id, f"the worker process ended unexpectedly (exit code {worker.proc.exitcode})"
                    )
                )
                self._emit(event)
            worker.close()
            with self._lock:
                del self._state.active[job.run_id]
        elif job.ended:
            with self._lock:
                del self._state.active[job.run_id]
                if self._closing.is_set():
                    worker.close()
                else:
                    self._state.idle.append(worker)
        elif job.cancel_deadline is not None and time.monotonic() > job.cancel_deadline:
            worker.proc.terminate()

    def _drain(self, job: _Active) -> None:
        while not job.ended and job.worker.conn.poll():
            try:
                message = job.worker.conn.recv()
            except (EOFError, OSError):
                return
            if message[0] == "ready":  # a worker started for this job, or late at the pool's start
                continue
            if message[0] == "progress":
                for trial, trials, mse in message[1]:
                    self._emit(JobProgress(job.run_id, trial, trials, mse))
                continue
            self._emit(event_of(job.run_id, message))
            job.ended = True


def _target(conn: Connection, stop: Any, solutions_dir: Path | None, nice: int) -> None:
    from ilcrc.engine import solutions

    from .worker import serve, warm_up

    _die_with_parent()
    if nice and hasattr(os, "nice"):  # below the service: when runs fill every CPU, requests are answered first
        os.nice(nice)
    warm_up()
    solutions.use_directory(solutions_dir)
    conn.send(("ready",))
    serve(conn, stop)


def _die_with_parent() -> None:
    """On Linux, have the kernel kill this worker when its parent (the forkserver, which ends with the
    service) goes, so that a killed service leaves no run computing behind it."""
    if sys.platform.startswith("linux"):
        pr_set_pdeathsig = 1
        ctypes.CDLL(None).prctl(pr_set_pdeathsig, signal.SIGKILL)
