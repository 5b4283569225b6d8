"""Sweeps as jobs: each point under each condition is a normal run, created and submitted through the
`JobManager` (so it runs on whichever executor the service has) as slots free.

A sweep keeps at most `in_flight` of its runs queued or running, and never takes the service past its
limit of active runs (`max_active`): a 500-point sweep is never refused by that limit, it waits for
room. The feeder tops sweeps up whenever a run ends (`JobManager.on_finish`) or a sweep is created,
and marks a sweep done once every run of it exists and has ended. Everything it knows is in the store
(`Sweep.fed`, `sweep_runs`), so a restarted service goes on feeding where the last one stopped.

A point whose spec the engine refuses (values that are fine one by one but not together) is stored as a
failed run with the engine's message, never dropped; a design that fails fails its run in the worker.
"""

from __future__ import annotations

import functools
from typing import Any

from pydantic import ValidationError
from sqlalchemy.orm import Session

from ilcrc.engine import EngineError, check_spec

from ...version import __version__
from .. import repository as repo
from ..models import Run, RunStatus, Sweep, SweepStatus
from ..runner import JobManager
from . import store
from .driver import StudyDriver
from .space import apply, apply_condition

__all__ = ["IN_FLIGHT", "SweepFeeder", "add_study_run", "run_name", "sweep_tag"]

IN_FLIGHT = 16
"""Runs of one sweep queued or running at a time: enough to keep a pool's workers busy between two
top-ups, few enough to leave the service's active-run limit to other users."""


def sweep_tag(sweep_id: int) -> str:
    """The tag every run of sweep `sweep_id` carries (the runs table filters by it)."""
    return f"sweep-{sweep_id}"


class SweepFeeder(StudyDriver):
    """Feeds the running sweeps' points to the job manager; see the module docstring."""

    thread_name = "ilcrc-sweeps"
    failure = "feeding the sweeps failed"

    def __init__(self, *, jobs: JobManager, max_active: int, in_flight: int = IN_FLIGHT) -> None:
        super().__init__(jobs=jobs, max_active=max_active)
        self.in_flight = in_flight

    def delete(self, sweep_id: int, *, keep_runs: bool) -> None:
        """Cancel the sweep if it is running, then delete it, and its runs unless `keep_runs`."""
        with self._lock:

            def delete(session: Session) -> None:
                self._cancel(session, sweep_id)
                store.delete_sweep(session, sweep=store.get_sweep(session, sweep_id=sweep_id), keep_runs=keep_runs)

            self.jobs.write(delete)

    def _cancel(self, session: Session, sweep_id: int) -> bool:
        if not store.finish_sweep(session, sweep_id=sweep_id, status=SweepStatus.cancelled):
            return False
        for run_id in store.active_runs(session, sweep_id=sweep_id):
            self.jobs.cancel(session=session, run_id=run_id)
        return True

    def _round(self) -> None:
        with self._lock:
            for sweep_id in self.jobs.write(store.running_sweeps):
                runs = self.jobs.write(functools.partial(self._feed, sweep_id=sweep_id))
                for run in runs:
                    self.jobs.submit(run)

    def _feed(self, session: Session, *, sweep_id: int) -> list[Run]:
        """Create the sweep's next runs as room allows (one transaction); the ones to submit. Marks the
        sweep done once all of its runs exist and none is active."""
        sweep = store.get_sweep(session, sweep_id=sweep_id)
        active = store.count_active(session, sweep_id=sweep_id)
        room = min(self.in_flight - active, self.max_active - repo.count_active(session), sweep.total - sweep.fed)
        created = [self._add(session, sweep) for _ in range(max(room, 0))]
        session.commit()
        if sweep.fed == sweep.total and active == 0 and not any(run.status == RunStatus.queued for run in created):
            store.finish_sweep(session, sweep_id=sweep_id, status=SweepStatus.done)
        return [run for run in created if run.status == RunStatus.queued]

    def _add(self, session: Session, sweep: Sweep) -> Run:
        """The run at the sweep's next position, linked to it; failed at once if the engine refuses its spec."""
        request = sweep.request
        conditions = request["conditions"] or [{}]
        point, condition = divmod(sweep.fed, len(conditions))
        params = sweep.points[point]
        run = add_study_run(
            session,
            spec=apply_condition(apply(request["spec"], params), conditions[condition]),
            scheme=request["scheme"],
            name=run_name(sweep.name, params, condition if len(conditions) > 1 else None),
            tags=[*request["tags"], sweep_tag(sweep.id)],
        )
        store.link_run(session, sweep=sweep, run=run)
        return run


def add_study_run(session: Session, *, spec: dict[str, Any], scheme: dict[str, Any], name: str, tags: list[str]) -> Run:
    """A study's run of `spec` (not committed): queued, or failed at once with the engine's message if it
    refuses the spec (`scheme`, the study's, stands in for the one it could not read)."""
    error = None
    try:
        parsed = check_spec(spec)
        scheme = parsed.scheme.model_dump()
        trials = parsed.trials
    except (EngineError, ValidationError) as exc:
        error = _reason(exc)
        trials = 1
    run = repo.add_run(
        session, spec=spec, scheme=scheme, trials=trials, engine_version=__version__, name=name, tags=tags, notes=""
    )
    if error is not None:
        run.status, run.error, run.finished_at = RunStatus.failed, error, run.created_at
    return run


def run_name(study: str, params: dict[str, Any], condition: int | None) -> str:
    """A study run's name: the study's, the point's values, and its condition if there are several."""
    values = " ".join(f"{path.rsplit('.', 1)[-1]}={_short(value)}" for path, value in params.items())
    where = "" if condition is None else f" [condition {condition}]"
    return f"{study} {values}{where}"[:200]


def _short(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _reason(exc: Exception) -> str:
    if isinstance(exc, ValidationError):
        err = exc.errors(include_url=False)[0]
        return f"{'.'.join(map(str, err['loc']))}: {err['msg']}"
    return str(exc)
