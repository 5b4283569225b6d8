"""Measured runs (issue 29): trials from a rig, against the design of a stored run, as runs of kind `measured`.

Streamed by `ilcrc rig bridge`: `open` creates the run (running, no trial yet), `append` stores each finished trial
as it comes (metrics by the engine's own code: `engine.measured_result`, then `outcome_of` as for a simulated run)
and publishes its progress, so the dashboard follows it like a simulated run; `close` ends it done with the trials
it has. A stream that goes silent for `lease_s` (a bridge killed without closing it) is closed by the lease with
every finished trial kept, and so is every stream open when the service stops (or was killed: at its next start).
A file of measured trials becomes a finished measured run in one transaction
(`create`). Every check (axes, N, channels, finite values, e = r - y) is made before anything is stored.
"""

from __future__ import annotations

import functools
import logging
import threading
import time
from collections.abc import Sequence
from typing import Any

from sqlalchemy.orm import Session

from ilcrc.engine import measured_result, stored_spec
from ilcrc.engine.measured import Trial

from . import repository as repo
from .errors import Conflict
from .events import RunEvent
from .models import Run, RunKind, RunStatus
from .outcome import outcome_of
from .runner import JobManager
from .store_errors import reason_of, store_error

__all__ = ["MeasuredRuns"]

log = logging.getLogger(__name__)


class MeasuredRuns:
    """The measured runs being streamed now, their last sign of life, and the lease that closes silent ones."""

    def __init__(self, *, jobs: JobManager, lease_s: float) -> None:
        self.jobs, self.lease_s = jobs, lease_s
        self._seen: dict[int, float] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._watch = threading.Thread(target=self._watch_loop, name="ilcrc-measured-lease", daemon=True)

    def start(self) -> None:
        """Close the streams a killed service left running (their bridge lost them), then watch the lease."""
        self.jobs.write(functools.partial(self._close_left, ended="the service was stopped during the stream"))
        self._watch.start()

    def shutdown(self) -> None:
        """Stop the lease and close every stream still open, done with the trials it has."""
        self._stop.set()
        if self._watch.is_alive():
            self._watch.join(timeout=5)
        try:
            self.jobs.write(functools.partial(self._close_left, ended="the service stopped during the stream"))
        except Exception as exc:  # the next start closes them instead (`start`); a traceback only for a bug
            log.error(
                "the measured runs still streaming could not be closed: %s",
                reason_of(exc),
                exc_info=store_error(exc) is None,
            )

    def open(
        self, session: Session, *, design: Run, trials: int, labels: dict[str, Any], source: dict[str, Any]
    ) -> Run:
        """A running measured run of `design` expecting `trials` trials."""
        _check_design(design)
        measurement = {"source": source, "planned_trials": trials, "trials": [], "ended": None}
        run = repo.add_measured_run(session, design=design, trials=trials, measurement=measurement, **labels)
        session.commit()
        self.jobs.track(run.id)
        with self._lock:
            self._seen[run.id] = time.monotonic()
        return run

    def append(self, session: Session, *, run: Run, k: int, trial: Trial, counts: dict[str, Any]) -> bool:
        """Store trial k (1-based) of a streamed run; False if it is stored already (a retried request). Conflict
        unless the run is a running measured run and k is its next trial or a stored one."""
        _check_streamed(run)
        if k <= run.trials_done:
            return False
        if k != run.trials_done + 1:
            raise Conflict(f"run {run.id} has {run.trials_done} trials: the next one is {run.trials_done + 1}, not {k}")
        result = measured_result(stored_spec(run.spec, run.spec_version), [trial], first=k)
        measurement = dict(run.measurement or {})
        measurement["trials"] = [*measurement.get("trials", []), {"trial": k, **counts}]
        repo.store_measured_trials(session, run=run, outcome=outcome_of(result), measurement=measurement)
        with self._lock:
            self._seen[run.id] = time.monotonic()
        self.jobs.publish_progress(run.id, k, max(run.trials, k), float(result.mse[0]))
        return True

    def close(self, session: Session, *, run: Run, ended: str) -> Run:
        """End a streamed run: done with the trials it has (failed if none), `ended` saying why."""
        _check_streamed(run)
        measurement = dict(run.measurement or {}) | {"ended": ended}
        repo.finish_measured(session, run=run, measurement=measurement)
        self._forget(run.id)
        if run.status == RunStatus.done:
            self.jobs.end(run.id, RunEvent("done", {"status": RunStatus.done.value}))
        else:
            self.jobs.end(run.id, RunEvent("failed", {"status": RunStatus.failed.value, "error": run.error}))
        return run

    def create(
        self, session: Session, *, design: Run, trials: Sequence[Trial], labels: dict[str, Any], source: dict[str, Any]
    ) -> Run:
        """A finished measured run of `design` holding `trials`, or nothing at all (MeasurementError, raised
        before any write)."""
        _check_design(design)
        outcome = outcome_of(measured_result(stored_spec(design.spec, design.spec_version), trials))
        measurement = {"source": source, "planned_trials": len(trials), "trials": [], "ended": "imported"}
        return repo.create_measured_run(session, design=design, outcome=outcome, measurement=measurement, **labels)

    def forget(self, run_id: int) -> None:
        """The run has ended some other way (cancelled, deleted): no lease for it any more."""
        self._forget(run_id)

    def _forget(self, run_id: int) -> None:
        with self._lock:
            self._seen.pop(run_id, None)

    def _watch_loop(self) -> None:
        while not self._stop.wait(min(1.0, self.lease_s / 4)):
            now = time.monotonic()
            with self._lock:
                silent = [run_id for run_id, seen in self._seen.items() if now - seen > self.lease_s]
            for run_id in silent:
                try:
                    self.jobs.write(functools.partial(self._expire, run_id=run_id))
                except Exception:  # the next round tries again; a lease must never stop the service
                    log.exception("run %d: closing it after its stream went silent failed", run_id)

    def _close_left(self, session: Session, *, ended: str) -> None:
        for run in repo.running_measured(session):
            log.warning("run %d: %s; closed with its %d trials", run.id, ended, run.trials_done)
            self.close(session, run=run, ended=ended)

    def _expire(self, session: Session, *, run_id: int) -> None:
        run = session.get(Run, run_id, populate_existing=True)
        if run is None or run.status != RunStatus.running:
            self._forget(run_id)
            return
        log.warning("run %d: no trial for %.0f s; closed with its %d trials", run_id, self.lease_s, run.trials_done)
        self.close(
            session, run=run, ended=f"the stream went silent for {self.lease_s:g} s after trial {run.trials_done}"
        )


def _check_design(design: Run) -> None:
    if design.kind != RunKind.simulated:
        raise Conflict(f"run {design.id} is itself measured: measure against its design run {design.design_run_id}")
    if design.family != "internal-model":
        raise Conflict(f"run {design.id} is a classical baseline family: it has no designed controller to measure")


def _check_streamed(run: Run) -> None:
    if run.kind != RunKind.measured:
        raise Conflict(f"run {run.id} is not a measured run")
    if run.status != RunStatus.running:
        raise Conflict(f"run {run.id} is {run.status}: its stream has ended")
