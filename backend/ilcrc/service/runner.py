"""The bridge between the executor and the store: job events become status changes, rows and SSE events.

One writer thread owns every write a job causes. A write that meets a locked database is retried (the
run stays `running` meanwhile and nothing is dropped); a result that still cannot be stored after
`store_patience_s` ends the run `failed` with the reason, and that smaller write is retried until it
lands. Progress is kept in memory for the runs in flight only: it is cleared when a run ends, and a
late progress report of a run that has ended is ignored.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from pydantic import ValidationError
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from ilcrc.engine import EngineError, RunProblem, prepare, stored_spec

from . import repository as repo
from .db import Sessions, is_busy
from .events import EventHub, RunEvent
from .jobs import Executor, JobCancelled, JobDone, JobEvent, JobFailed, JobProgress, JobStarted
from .models import Run, RunStatus

__all__ = ["INTERRUPTED", "JobManager"]

log = logging.getLogger(__name__)

INTERRUPTED = "interrupted: the service stopped during this run"
_T = TypeVar("_T")
_STOP = object()


class JobManager:
    """Submits runs to the executor and records what it reports (the only writer of run results)."""

    def __init__(
        self, *, executor: Executor, sessions: Sessions, hub: EventHub, store_patience_s: float = 120.0
    ) -> None:
        self.executor = executor
        self.sessions = sessions
        self.hub = hub
        self.store_patience_s = store_patience_s
        self._in_flight: set[int] = set()
        self._lock = threading.Lock()
        self._writes: queue.Queue[Any] = queue.Queue()
        self._closing = threading.Event()
        self._writer = threading.Thread(target=self._write_loop, name="ilcrc-store", daemon=True)
        self._listeners: list[Callable[[int], None]] = []

    def start(self) -> None:
        """Settle runs a previous service left behind (running: failed; queued: queued again), then start."""
        queued = self._retrying(self._settle, patience_s=None)
        self._writer.start()
        self.executor.start(self._on_event)
        for run in queued:
            self.submit(run)

    def _settle(self, session: Session) -> list[Run]:
        repo.fail_running(session, error=INTERRUPTED)
        return repo.queued_runs(session)

    def submit(self, run: Run, problem: RunProblem | None = None) -> None:
        """Queue a stored (queued) run: its `problem` as the API checked it, or (None: a run queued again at a
        start, or by a study) its stored spec parsed and checked here once (`engine.stored_spec`); a stored spec
        the engine refuses fails the run with the reason."""
        if problem is None:
            try:
                problem = prepare(stored_spec(run.spec, run.spec_version))
            except (EngineError, ValidationError) as exc:
                with self._lock:
                    self._in_flight.add(run.id)
                self._writes.put(JobFailed(run.id, str(exc)))
                return
        with self._lock:
            self._in_flight.add(run.id)
        self.executor.submit(run.id, problem)

    def cancel(self, *, session: Session, run_id: int) -> bool:
        """Mark the run cancelled now (in the caller's write session) and stop its job; False if it had
        already finished."""
        cancelled = repo.mark_cancelled(session, run_id=run_id)
        if cancelled:
            self._finish(run_id, RunEvent("cancelled", {"status": RunStatus.cancelled.value}))
        self.executor.cancel(run_id)
        return cancelled

    def shutdown(self, *, drain_s: float = 5.0) -> None:
        """Stop the executor, store what it already reported (for at most `drain_s`), then fail the runs
        that were still running (queued ones run at the next start)."""
        self.executor.shutdown()
        self._writes.put(_STOP)
        if self._writer.is_alive():
            self._writer.join(timeout=drain_s)
        self._closing.set()
        self._writer.join(timeout=2 * drain_s)
        self._retrying(lambda session: repo.fail_running(session, error=INTERRUPTED), patience_s=drain_s)

    def write(self, write: Callable[[Session], _T]) -> _T:
        """`write` in a write session, retried while the database is busy (until the service closes)."""
        return self._retrying(write, patience_s=None)

    def track(self, run_id: int) -> None:
        """Follow a run that no executor runs (a measured run streamed by a bridge): its progress goes out like a
        job's until `end`."""
        with self._lock:
            self._in_flight.add(run_id)

    def publish_progress(self, run_id: int, trial: int, trials: int, mse: float) -> None:
        """Trial `trial` of a tracked run has finished (its SSE progress event)."""
        self._on_event(JobProgress(run_id, trial, trials, mse))

    def end(self, run_id: int, event: RunEvent) -> None:
        """A tracked run has ended (already stored as such): its subscribers get `event`."""
        self._finish(run_id, event)

    def on_finish(self, listener: Callable[[int], None]) -> None:
        """Call `listener(run_id)` whenever a run ends (from the thread that recorded it: keep it short)."""
        self._listeners.append(listener)

    def progress_of(self, run: Run) -> dict[str, Any]:
        """{trial, trials}: live for a running run, else what the store holds."""
        live = self.hub.progress(run.id) if run.status == RunStatus.running else None
        trial = live[0] if live else run.trials_done
        return {"trial": trial, "trials": run.trials}

    def _on_event(self, event: JobEvent) -> None:
        """Called from the executor's thread: progress goes out at once, everything else to the writer."""
        if isinstance(event, JobProgress):  # in memory: a database write per trial would cost more than the trial
            with self._lock:
                if event.run_id not in self._in_flight:
                    return
                data = {"trial": event.trial, "trials": event.trials, "mse": event.mse}
                self.hub.publish(event.run_id, RunEvent("progress", data))
            return
        self._writes.put(event)

    def _finish(self, run_id: int, event: RunEvent) -> None:
        """The run has ended: its live progress goes, and its subscribers get `event`."""
        with self._lock:
            self._in_flight.discard(run_id)
            self.hub.publish(run_id, event)
        for listener in self._listeners:
            listener(run_id)

    def _write_loop(self) -> None:
        while True:
            event = self._writes.get()
            if event is _STOP:
                return
            try:
                self._record(event)
            except Exception:  # a bug in recording one event must not stop the writer
                log.exception("run %s: recording %s failed", event.run_id, type(event).__name__)

    def _record(self, event: JobEvent) -> None:
        """Store the event (retrying while the database is busy) and publish what the store accepted."""
        match event:
            case JobStarted(run_id=run_id):
                self._retrying(lambda s: repo.mark_started(s, run_id=run_id), patience_s=None)
            case JobDone(run_id=run_id, outcome=outcome):
                try:
                    stored = self._retrying(
                        lambda s: repo.store_outcome(s, run_id=run_id, outcome=outcome),
                        patience_s=self.store_patience_s,
                    )
                except SQLAlchemyError as exc:
                    log.error("run %d: its result could not be stored: %s", run_id, _reason(exc))
                    self._fail(run_id, f"the result could not be stored in the database: {_reason(exc)}")
                    return
                if stored:
                    self._finish(run_id, RunEvent("done", {"status": "done"}))
            case JobFailed(run_id=run_id, error=error):
                self._fail(run_id, error)
            case JobCancelled(run_id=run_id):
                if self._retrying(lambda s: repo.mark_cancelled(s, run_id=run_id), patience_s=None):
                    self._finish(run_id, RunEvent("cancelled", {"status": "cancelled"}))

    def _fail(self, run_id: int, error: str) -> None:
        if self._retrying(lambda s: repo.mark_failed(s, run_id=run_id, error=error), patience_s=None):
            self._finish(run_id, RunEvent("failed", {"status": "failed", "error": error}))

    def _retrying(self, write: Callable[[Session], _T], *, patience_s: float | None) -> _T:
        """`write` in a write session, again while the database is busy: for `patience_s` seconds, or
        (None) until the service closes. Other errors, and the last busy one, are raised."""
        deadline = None if patience_s is None else time.monotonic() + patience_s
        pause = 0.05
        while True:
            try:
                with self.sessions.write() as session:
                    return write(session)
            except SQLAlchemyError as exc:
                out_of_time = deadline is not None and time.monotonic() >= deadline
                if not is_busy(exc) or out_of_time or self._closing.is_set():
                    raise
                log.warning("database busy, retrying a write in %.2f s: %s", pause, _reason(exc))
            self._closing.wait(pause)
            pause = min(2 * pause, 2.0)


def _reason(exc: SQLAlchemyError) -> str:
    """The driver's message without SQLAlchemy's statement dump."""
    orig = getattr(exc, "orig", None)
    return str(orig if orig is not None else exc).splitlines()[0]
