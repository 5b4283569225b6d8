"""The bridge between the executor and the store: job events become status changes, rows and SSE events."""

from __future__ import annotations

import logging
from typing import Any

from sqlalchemy.orm import Session, sessionmaker

from . import repository as repo
from .events import EventHub, RunEvent
from .jobs import Executor, JobCancelled, JobDone, JobEvent, JobFailed, JobProgress, JobStarted
from .models import Run, RunStatus

__all__ = ["JobManager"]

log = logging.getLogger(__name__)

INTERRUPTED = "interrupted: the service stopped during this run"


class JobManager:
    """Submits runs to the executor and records what it reports (the only writer of run results)."""

    def __init__(self, *, executor: Executor, sessions: sessionmaker[Session], hub: EventHub) -> None:
        self.executor = executor
        self.sessions = sessions
        self.hub = hub

    def start(self) -> None:
        """Settle runs a previous service left behind (running: failed; queued: queued again), then start."""
        with self.sessions() as session:
            repo.fail_running(session, error=INTERRUPTED)
            queued = repo.queued_runs(session)
        self.executor.start(self._on_event)
        for run in queued:
            self.submit(run)

    def submit(self, run: Run) -> None:
        """Queue a stored (queued) run."""
        self.executor.submit(run.id, run.spec)

    def cancel(self, *, session: Session, run_id: int) -> bool:
        """Mark the run cancelled now (in the caller's session: one session per thread, as SQLite's
        write lock is taken at BEGIN) and stop its job; False if it had already finished."""
        cancelled = repo.mark_cancelled(session, run_id=run_id)
        if cancelled:
            self.hub.publish(run_id, RunEvent("cancelled", {"status": RunStatus.cancelled.value}))
        self.executor.cancel(run_id)
        return cancelled

    def shutdown(self) -> None:
        """Stop the executor; runs it was running are failed (queued ones run at the next start)."""
        self.executor.shutdown()
        with self.sessions() as session:
            repo.fail_running(session, error=INTERRUPTED)

    def _on_event(self, event: JobEvent) -> None:
        if isinstance(event, JobProgress):  # kept in memory: a database write per trial would cost more than the trial
            data = {"trial": event.trial, "trials": event.trials, "mse": event.mse}
            self.hub.publish(event.run_id, RunEvent("progress", data))
            return
        with self.sessions() as session:
            accepted = self._record(session, event)
        if accepted is not None:
            self.hub.publish(event.run_id, accepted)

    def _record(self, session: Session, event: JobEvent) -> RunEvent | None:
        """Store the event; the SSE event to publish if the store accepted it."""
        match event:
            case JobStarted(run_id=run_id):
                repo.mark_started(session, run_id=run_id)
                return None
            case JobDone(run_id=run_id, outcome=outcome):
                ok = repo.store_outcome(session, run_id=run_id, outcome=outcome)
                return RunEvent("done", {"status": "done"}) if ok else None
            case JobFailed(run_id=run_id, error=error):
                ok = repo.mark_failed(session, run_id=run_id, error=error)
                return RunEvent("failed", {"status": "failed", "error": error}) if ok else None
            case JobCancelled(run_id=run_id):
                ok = repo.mark_cancelled(session, run_id=run_id)
                return RunEvent("cancelled", {"status": "cancelled"}) if ok else None
        log.warning("unknown job event %r", event)
        return None

    def progress_of(self, run: Run) -> dict[str, Any]:
        """{trial, trials}: live for a running run, else what the store holds."""
        live = self.hub.progress(run.id) if run.status == RunStatus.running else None
        trial = live[0] if live else run.trials_done
        return {"trial": trial, "trials": run.trials}
