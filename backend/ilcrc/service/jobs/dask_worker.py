"""The body of a run on a Dask worker: the local pool's `worker.run_job`, with its messages sent back over
the cluster instead of a pipe.

The start and the trial reports go to the service as structured events on `TOPIC` (`Worker.log_event`,
received by `Client.subscribe_topic`), each naming the task's key; the last message (done with the
`Outcome`, failed with the reason, or cancelled) is the task's result, which only the service stores. A
cancel reaches a running task through `request_stop`, which the service calls on the task's worker with
`Client.run`. A worker process runs task after task, so the engine's in-memory Riccati solutions stay
warm between runs, as in the local pool; `WarmEngine` imports the engine when a worker joins.
"""

from __future__ import annotations

import threading
from typing import Any

from distributed import Worker, get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from ilcrc.engine import RunProblem

from .worker import run_job

__all__ = ["TOPIC", "WarmEngine", "request_stop", "run_task"]

TOPIC = "ilcrc-jobs"
"""The event topic of every ilcrc service on the cluster; an event names its task's key (unique per submission)."""

_running: dict[str, threading.Event] = {}  # this worker process's runs in progress, by task key
_lock = threading.Lock()


def run_task(key: str, problem: RunProblem) -> tuple[Any, ...]:
    """Run the checked `problem` as the task `key`: report ("started", worker address), then the trials, as
    events; return `run_job`'s last message."""
    worker = get_worker()
    sink = _EventSink(worker, key)
    stop = threading.Event()
    with _lock:
        _running[key] = stop
    try:
        worker.log_event(TOPIC, {"key": key, "kind": "started", "worker": worker.address})
        run_job(sink, problem, stop)
    finally:
        with _lock:
            _running.pop(key, None)
    return sink.last


def request_stop(key: str) -> bool:
    """Ask the task `key` to stop at its next trial, if it runs in this worker process (through `Client.run`)."""
    with _lock:
        stop = _running.get(key)
    if stop is not None:
        stop.set()
    return stop is not None


class _EventSink:
    """`run_job`'s messages: trial reports become events, the last one is kept as the result."""

    def __init__(self, worker: Worker, key: str) -> None:
        self.worker = worker
        self.key = key
        self.last: tuple[Any, ...] = ("failed", "the run ended without a result")

    def send(self, obj: Any) -> None:
        if obj[0] == "progress":
            trials = [[k, trials, mse] for k, trials, mse in obj[1]]
            self.worker.log_event(TOPIC, {"key": self.key, "kind": "progress", "trials": trials})
        else:
            self.last = obj


class WarmEngine(WorkerPlugin):
    """Imports the engine on each worker as it joins the cluster, so that its first run does not pay for it."""

    name = "ilcrc-warm-engine"

    def setup(self, worker: Worker) -> None:
        import ilcrc.engine
        import ilcrc.service.outcome  # noqa: F401
