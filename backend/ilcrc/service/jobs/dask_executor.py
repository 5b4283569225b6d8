"""The Dask executor: runs go to the workers of a `dask.distributed` cluster (ILCRC_DASK_SCHEDULER).

Each job is one task (`dask_worker.run_task`) under a key unique to that submission; its start and trials
come back as events, its outcome as the task's result, which this executor turns into the job's one
JobDone, JobFailed or JobCancelled; the service stores it (workers never touch the database). Results
are fetched straight from the workers (`direct_to_workers`: a run's megabytes of signals need not pass
through the scheduler), so the service must reach the workers' addresses, as on the compose network. One
thread handles everything the cluster reports, in order, so `on_event` sees each job's events in order.

A worker that dies during a run makes the scheduler run the task again on another worker (up to
`distributed.scheduler.allowed-failures` times, 3 by default; then the run fails with Dask's reason,
KilledWorker). That is allowed because a run is deterministic and only its single result is stored:
the run is recorded exactly once whichever attempt finishes; its progress starts again from trial 1.

Cancel: a queued task is cancelled on the scheduler; a running one is asked to stop at its next trial
(`request_stop` on its worker) and reports cancelled; one that has not stopped within `cancel_grace_s`
(a long design does not poll) is reported cancelled, its future dropped, and its worker process
restarted by its nanny if the run is still computing there, as the local pool terminates its process
(another run on that worker is then run again elsewhere, as after a crash).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from distributed import Client, Future

from ilcrc.engine import RunProblem

from .dask_worker import TOPIC, WarmEngine, request_stop, run_task
from .executor import JobCancelled, JobEvent, JobFailed, JobProgress, JobStarted, Priority, deliver
from .worker import event_of

__all__ = ["DaskExecutor"]

log = logging.getLogger(__name__)


@dataclass
class _Job:
    run_id: int
    future: Future
    worker: str | None = None  # the address that reported the start: where a cancel is sent
    cancel_deadline: float | None = None


class DaskExecutor:
    """`Executor` on a Dask cluster; see the module docstring."""

    def __init__(self, scheduler: str, *, cancel_grace_s: float = 2.0) -> None:
        self.scheduler = scheduler
        self.cancel_grace_s = cancel_grace_s
        self._client: Client | None = None
        self._jobs: dict[str, _Job] = {}  # by task key; only the handler thread changes an entry
        self._keys: dict[int, str] = {}  # run id -> its task's key
        self._lock = threading.Lock()
        self._inbox: queue.Queue[tuple[str, Any]] = queue.Queue()
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self._on_event: Callable[[JobEvent], None] = lambda _event: None

    def start(self, on_event: Callable[[JobEvent], None]) -> None:
        """Connect to the scheduler, then listen; an unreachable one raises after Dask's connect timeout
        (`distributed.comm.timeouts.connect`, 30 s; DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT)."""
        self._on_event = on_event
        try:
            client = Client(self.scheduler, set_as_default=False, direct_to_workers=True)
        except OSError as exc:
            raise RuntimeError(
                f"cannot reach the Dask scheduler {self.scheduler} (ILCRC_DASK_SCHEDULER): {exc}"
            ) from exc
        client.subscribe_topic(TOPIC, lambda event: self._inbox.put(("event", event[1])))
        self._client = client
        # not waited for: the service answers while the workers import the engine (seconds on a busy machine)
        threading.Thread(target=self._warm, name="ilcrc-dask-warm", daemon=True).start()
        self._thread = threading.Thread(target=self._loop, name="ilcrc-dask-jobs", daemon=True)
        self._thread.start()

    def _warm(self) -> None:
        assert self._client is not None
        try:
            self._client.register_plugin(WarmEngine())
        except Exception as exc:  # the first run on each worker imports the engine instead
            log.warning("the Dask workers could not import the engine ahead of the first runs: %s", _reason(exc))

    def submit(self, run_id: int, problem: RunProblem, *, priority: Priority) -> None:
        assert self._client is not None, "start() first"
        key = f"ilcrc-run-{run_id}-{uuid.uuid4().hex}"
        with self._lock:  # the scheduler starts a task of higher `priority` first (Dask's own rule)
            future = self._client.submit(run_task, key, problem, key=key, pure=False, priority=int(priority))
            self._jobs[key] = _Job(run_id, future)
            self._keys[run_id] = key
        future.add_done_callback(lambda done: self._inbox.put(("end", done.key)))

    def cancel(self, run_id: int) -> None:
        self._inbox.put(("cancel", run_id))

    def shutdown(self) -> None:
        """Stop listening, ask the running tasks to stop, and release every task of this service."""
        self._closing.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
        with self._lock:
            jobs = list(self._jobs.values())
            self._jobs.clear()
            self._keys.clear()
        if self._client is None:
            return
        for job in jobs:
            self._stop_task(job)
        self._client.cancel([job.future for job in jobs])
        self._client.close(timeout=10)

    def problem(self) -> str | None:
        if self._client is None or self._thread is None or not self._thread.is_alive():
            return "the Dask executor's thread is not running"
        if self._client.status != "running":
            return f"the connection to the Dask scheduler {self.scheduler} is {self._client.status}"
        return None

    def _emit(self, event: JobEvent) -> None:
        deliver(self._on_event, event)

    def _loop(self) -> None:
        while not self._closing.is_set():
            try:
                kind, payload = self._inbox.get(timeout=0.1)
            except queue.Empty:
                kind, payload = "tick", None
            try:
                if kind == "event":
                    self._on_task_event(payload)
                elif kind == "end":
                    self._on_end(payload)
                elif kind == "cancel":
                    self._on_cancel(payload)
                self._expire_cancels()
            except Exception:  # one job's bad report must not stop the others'
                log.exception("dask executor: handling %s failed", kind)

    def _job(self, key: str) -> _Job | None:
        with self._lock:
            return self._jobs.get(key)

    def _forget(self, key: str) -> _Job | None:
        with self._lock:
            job = self._jobs.pop(key, None)
            if job is not None and self._keys.get(job.run_id) == key:
                del self._keys[job.run_id]
            return job

    def _started(self, job: _Job, worker: str | None) -> None:
        """JobStarted once per job, however often the task starts (a rerun after a worker died)."""
        first = job.worker is None
        job.worker = worker or job.worker or "?"
        if first:
            self._emit(JobStarted(job.run_id))

    def _on_task_event(self, message: dict[str, Any]) -> None:
        job = self._job(message.get("key", ""))
        if job is None:  # another service's task, or one that has ended
            return
        if message["kind"] == "started":
            self._started(job, message["worker"])
        elif message["kind"] == "progress":
            self._started(job, None)
            for trial, trials, mse in message["trials"]:
                self._emit(JobProgress(job.run_id, trial, trials, mse))

    def _on_end(self, key: str) -> None:
        job = self._forget(key)
        if job is None:  # already reported (a cancel past its grace time)
            return
        future = job.future
        if future.status == "finished":
            try:
                message = future.result()
            except Exception as exc:  # the result was lost with its worker and could not be had again
                self._emit(JobFailed(job.run_id, f"the run's result was lost on the Dask cluster: {_reason(exc)}"))
                return
            if message[0] != "cancelled":
                self._started(job, None)  # the store records a result only for a running run
            self._emit(event_of(job.run_id, message))
        elif future.status == "error":
            self._emit(JobFailed(job.run_id, f"the Dask cluster could not run it: {_reason(future.exception())}"))
        elif job.cancel_deadline is not None:
            self._emit(JobCancelled(job.run_id))
        else:  # cancelled by the cluster: the scheduler's connection was lost, or it closed
            self._emit(JobFailed(job.run_id, f"the Dask cluster dropped the run: {_reason(future.exception())}"))

    def _on_cancel(self, run_id: int) -> None:
        with self._lock:
            job = self._jobs.get(self._keys.get(run_id, ""))
        if job is None or job.cancel_deadline is not None:
            return
        job.cancel_deadline = time.monotonic() + self.cancel_grace_s
        if job.worker is None:  # queued (or just starting): the scheduler drops it
            job.future.cancel(reason="cancelled by the service")
        else:
            self._stop_task(job)

    def _stop_task(self, job: _Job) -> None:
        if job.worker is None or self._client is None:
            return
        try:
            self._client.run(request_stop, job.future.key, workers=[job.worker], on_error="ignore")
        except Exception as exc:  # its worker is gone: the task is rerun or fails, the deadline ends it
            log.warning("run %d: the stop did not reach %s: %s", job.run_id, job.worker, _reason(exc))

    def _expire_cancels(self) -> None:
        now = time.monotonic()
        with self._lock:
            overdue = [key for key, job in self._jobs.items() if job.cancel_deadline and job.cancel_deadline < now]
        for key in overdue:
            job = self._forget(key)
            if job is not None:
                job.future.cancel(reason="cancelled by the service: it did not stop in time")
                self._emit(JobCancelled(job.run_id))
                threading.Thread(target=self._terminate, args=(job,), name="ilcrc-dask-restart", daemon=True).start()

    def _terminate(self, job: _Job) -> None:
        """Restart the worker process that still computes the cancelled run `job` (off the handler thread)."""
        if job.worker is None or self._client is None:
            return
        try:
            still = self._client.run(request_stop, job.future.key, workers=[job.worker], on_error="ignore")
            if still.get(job.worker):
                log.warning(
                    "run %d did not stop within %.1f s: restarting %s", job.run_id, self.cancel_grace_s, job.worker
                )
                self._client.restart_workers([job.worker], timeout=60, raise_for_error=False)
        except Exception as exc:  # no nanny, or the worker is gone already
            log.warning("run %d: its worker %s could not be restarted: %s", job.run_id, job.worker, _reason(exc))


def _reason(exc: BaseException | None) -> str:
    return "unknown" if exc is None else f"{type(exc).__name__}: {exc}"
