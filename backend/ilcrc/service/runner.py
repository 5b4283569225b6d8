"""The bridge between the executor and the store: job events become status changes, rows and SSE events.

One writer thread owns every write a job causes, one at a time. A write that meets a database error is repeated
with backoff (0.05 s, doubling to 2 s) while the store is busy, unreachable or out of disk (`store_errors`);
nothing is dropped. A run's start, result and cancel each get `store_patience_s` from the moment its worker
reported them, whatever the error, so that no write holds up the ones queued behind it for longer. A start not
stored by then is stored with the run's end (the run reads `queued` until then); a result not stored by then
ends the run `failed` with the reason, a smaller write that is repeated until the store takes it; a cancel event
only confirms the cancel its request stored. So every run ends `done`, `failed` or `cancelled` once the store
answers, its subscribers get that closing event, and a study that owns it gets its slot back. Progress is kept
in memory for the runs in flight only: it is cleared when a run ends, and a late progress report of a run that
has ended is ignored.

A run that was running when the service stopped (cleanly, or killed) is queued again, as if it had never
started: at a clean stop once the workers are gone, after a kill (or a clean stop whose store did not
answer) at the next start; either way it runs from its first trial at the next start (runs are
deterministic, and nothing of a run is stored before it ends), with its priority (a study's or a user's).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable
from datetime import UTC, datetime, timedelta
from typing import Any, TypeVar

from pydantic import ValidationError
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from ilcrc.engine import EngineError, RunProblem, prepare, stored_spec

from . import repository as repo
from .db import Sessions
from .events import EventHub, RunEvent
from .jobs import Executor, JobCancelled, JobDone, JobEvent, JobFailed, JobProgress, JobStarted, Priority
from .models import Run, RunStatus
from .store_errors import reason_of, store_error

__all__ = ["JobManager"]

log = logging.getLogger(__name__)

_T = TypeVar("_T")
_STOP = object()
_FIRST_PAUSE_S, _LONGEST_PAUSE_S = 0.05, 2.0
_REPORT_EVERY_S = 30.0
"""A write that keeps failing is logged when it first fails, then once per this many seconds."""
CHECKPOINT_BYTES = 1 << 20
"""Results stored between two checkpoints of SQLite's log (`Sessions.checkpoint`): a quarter of the 1000 pages
at which SQLite checkpoints in a commit itself, so that a default run's 2.9 MB is checkpointed after it, as every
run was before, while the 16 kB of a three-trial sweep point no longer pays a checkpoint each (about 1.3 ms of
the service's CPU per run, median of 4 pairs)."""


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
        self._stop_by: float | None = None  # set by `stopping`: no write waits for the store past it
        self._writer = threading.Thread(target=self._write_loop, name="ilcrc-store", daemon=True)
        self._listeners: list[Callable[[int], None]] = []
        self._unstored_starts: dict[int, datetime] = {}  # the writer's own: runs whose start missed the patience
        self._unchecked_bytes = 0  # the writer's own: result bytes stored since the last checkpoint

    def start(self) -> None:
        """Queue again the runs a killed service left running, start, then submit every queued run."""
        queued = self._retrying(self._settle, what="the runs left by the last service", deadline=None)
        self._writer.start()
        self.executor.start(self._on_event)
        for run, in_study in queued:
            self.submit(run, priority=Priority.study if in_study else Priority.interactive)

    def _settle(self, session: Session) -> list[tuple[Run, bool]]:
        _requeued(repo.requeue_running(session), "were running when the service was last killed: queued again")
        return repo.queued_runs(session)

    def submit(self, run: Run, problem: RunProblem | None = None, *, priority: Priority = Priority.interactive) -> None:
        """Queue a stored (queued) run: its `problem` as the API checked it, or (None: a run queued again at a
        start, or by a study) its stored spec parsed and checked here once (`engine.stored_spec`); a stored spec
        the engine refuses fails the run with the reason. A user's run (`interactive`) goes before every study's
        still queued."""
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
        self.executor.submit(run.id, problem, priority=priority)

    def cancel(self, *, session: Session, run_id: int) -> bool:
        """Mark the run cancelled now (in the caller's write session) and stop its job; False if it had
        already finished."""
        cancelled = repo.mark_cancelled(session, run_id=run_id)
        if cancelled:
            self._finish(run_id, RunEvent("cancelled", {"status": RunStatus.cancelled.value}))
        self.executor.cancel(run_id)
        return cancelled

    def stopping(self, *, drain_s: float = 5.0) -> None:
        """The service has begun to stop: from now on a write waits for an away or busy store for at most
        `drain_s` more (a study's or a measured run's last change included), so that a database outage cannot
        hold the shutdown; what is not stored then is settled at the next start."""
        if self._stop_by is None:
            self._stop_by = time.monotonic() + drain_s

    def shutdown(self, *, drain_s: float = 5.0) -> None:
        """Stop the executor, store what it already reported (for at most `drain_s`), then queue again the
        runs that were still running (they and the queued ones run at the next start)."""
        self.stopping(drain_s=drain_s)
        self.executor.shutdown()
        self._writes.put(_STOP)
        if self._writer.is_alive():
            self._writer.join(timeout=drain_s)
        self._closing.set()
        self._writer.join(timeout=2 * drain_s)
        try:
            requeued = self._retrying(
                repo.requeue_running, what="the interrupted runs", deadline=time.monotonic() + drain_s
            )
        except SQLAlchemyError as exc:  # the next start queues them again instead (`_settle`)
            log.error("the runs still running could not be queued again: %s", reason_of(exc))
        else:
            _requeued(requeued, "interrupted by the shutdown: queued again for the next start")

    def problem(self) -> str | None:
        """Why runs cannot be computed now (the store's writer or the executor has stopped), or None."""
        if self._closing.is_set():
            return "the service is stopping"
        if not self._writer.is_alive():
            return "the run store's writer has stopped"
        return self.executor.problem()

    def write(self, write: Callable[[Session], _T]) -> _T:
        """`write` in a write session, repeated while the store is busy, away or full (until the service
        closes); another database error is raised."""
        return self._retrying(write, what="a study's change", deadline=None)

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
        self._writes.put((event, time.monotonic()))

    def _finish(self, run_id: int, event: RunEvent) -> None:
        """The run has ended: its live progress goes, and its subscribers get `event`."""
        with self._lock:
            self._in_flight.discard(run_id)
            self.hub.publish(run_id, event)
        for listener in self._listeners:
            listener(run_id)

    def _write_loop(self) -> None:
        while True:
            item = self._writes.get()
            if item is _STOP:
                return
            event, reported = item
            try:
                self._record(event, reported)
            except Exception:  # a bug in recording one event must not stop the writer
                log.exception("run %s: recording %s failed", event.run_id, type(event).__name__)

    def _record(self, event: JobEvent, reported: float) -> None:
        """Store the event (with the patience and retries of the module docstring) and publish what the store
        accepted; `reported` is when the executor reported it (time.monotonic())."""
        run_id = event.run_id
        started_at = None if isinstance(event, JobStarted) else self._unstored_starts.pop(run_id, None)
        deadline = reported + self.store_patience_s
        match event:
            case JobStarted():
                try:
                    self._retrying(
                        lambda s: repo.mark_started(s, run_id=run_id),
                        what=f"run {run_id}: its start",
                        deadline=deadline,
                    )
                except SQLAlchemyError as exc:
                    log.warning(
                        "run %d: its start could not be stored (%s); it goes with the run's end", run_id, reason_of(exc)
                    )
                    self._unstored_starts[run_id] = datetime.now(UTC) - timedelta(seconds=time.monotonic() - reported)
            case JobDone(outcome=outcome):
                try:
                    stored = self._retrying(
                        lambda s: repo.store_outcome(s, run_id=run_id, outcome=outcome, started_at=started_at),
                        what=f"run {run_id}: its result",
                        deadline=deadline,
                    )
                except Exception as exc:  # whatever kept the result out of the store fails the run, saying so
                    reason = reason_of(exc)
                    log.error("run %d: its result could not be stored: %s", run_id, reason)
                    self._fail(run_id, f"the result could not be stored in the database: {reason}")
                    return
                if stored:
                    self._finish(run_id, RunEvent("done", {"status": "done"}))
                    self._checkpoint(outcome.blob_bytes)
            case JobFailed(error=error):
                self._fail(run_id, error)
            case JobCancelled():
                try:
                    cancelled = self._retrying(
                        lambda s: repo.mark_cancelled(s, run_id=run_id),
                        what=f"run {run_id}: its cancel",
                        deadline=deadline,
                    )
                except SQLAlchemyError as exc:
                    log.warning("run %d: its cancel could not be confirmed (%s)", run_id, reason_of(exc))
                else:
                    if cancelled:
                        self._finish(run_id, RunEvent("cancelled", {"status": "cancelled"}))

    def _checkpoint(self, written: int) -> None:
        """The store's log checkpointed off the next run's path (`Sessions.checkpoint`) once the results stored
        since the last checkpoint hold CHECKPOINT_BYTES (`written`: this one's); a failure is logged only: the
        commit that next passes SQLite's threshold checkpoints instead."""
        self._unchecked_bytes += written
        if self._unchecked_bytes < CHECKPOINT_BYTES:
            return
        self._unchecked_bytes = 0
        try:
            self.sessions.checkpoint()
        except Exception as exc:  # the driver's own error (sqlite3.Error), not wrapped by SQLAlchemy
            log.warning("the store's checkpoint after a run failed (%s)", exc)

    def _fail(self, run_id: int, error: str) -> None:
        if self._retrying(
            lambda s: repo.mark_failed(s, run_id=run_id, error=error), what=f"run {run_id}: its failure", deadline=None
        ):
            self._finish(run_id, RunEvent("failed", {"status": "failed", "error": error}))

    def _retrying(self, write: Callable[[Session], _T], *, what: str, deadline: float | None) -> _T:
        """`write` (of `what`, for the log) in a write session, again after a database error, with backoff:
        until `deadline` (time.monotonic()) whatever the error, or (None) for as long as the store is busy,
        away or full. The error is raised when time is up, when it is a refusal (deadline None), once the
        service closes, or past the shutdown's drain time (`stopping`). The log says when it first fails, when
        the reason changes, and every `_REPORT_EVERY_S` seconds."""
        pause = _FIRST_PAUSE_S
        first_failure = last_report = 0.0
        last_reason = ""
        while True:
            try:
                with self.sessions.write() as session:
                    done = write(session)
            except SQLAlchemyError as exc:
                problem = store_error(exc)
                now = time.monotonic()
                gives_up = (now >= deadline) if deadline is not None else not (problem and problem.passes)
                stopped = self._stop_by is not None and now >= self._stop_by
                if gives_up or stopped or self._closing.is_set():
                    raise
                reason = reason_of(exc)
                if reason != last_reason or now - last_report >= _REPORT_EVERY_S:
                    waited = f" for {now - first_failure:.0f} s" if first_failure else ""
                    log.warning("%s could not be stored yet%s (%s); repeating the write", what, waited, reason)
                    last_report, last_reason = now, reason
                first_failure = first_failure or now
            else:
                if first_failure:
                    log.info("%s stored after %.1f s of database errors", what, time.monotonic() - first_failure)
                return done
            self._closing.wait(pause)
            pause = min(2 * pause, _LONGEST_PAUSE_S)


def _requeued(run_ids: list[int], what: str) -> None:
    if run_ids:
        log.info("runs %s %s", ", ".join(map(str, run_ids)), what)
