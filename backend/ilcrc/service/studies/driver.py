"""The studies as jobs: one service thread drives every running study, sweep or tuning, whatever its sampler.

Each point of a study is run under each of its conditions as a normal run, created and submitted through the
`JobManager` (so it runs on whichever executor the service has). A grid or random study has its points from
the start and feeds them run by run; a TPE study asks its sampler (`tpe`) for a point when it may open one
(at most `parallel` open at a time: the workers over its conditions, at least 1), creates that point's runs
together, and once they have all ended stores the verdict on it (`objective.verdict`), which the next ask
reads. A study is done once all of its runs exist and have ended (and a TPE study's points are all told).
The thread wakes when a run ends (`JobManager.on_finish`) or a study is created, and every few seconds;
everything it knows is in the store (`Study.fed`, `study_points`, `study_runs`), so a restarted service, or
one started on a database restored from a backup, goes on where the store says.

Fair sharing between studies and single runs:
- a study's runs go to the executor behind single runs (`Priority.study`): a run a user posts starts as soon
  as a worker is free, however many study runs are queued;
- the studies together keep at most `slots` runs queued or running (`SLOTS_PER_WORKER` per worker), so the
  executor's queue stays short;
- the slots are dealt round-robin, one run at a time (a TPE point: its runs under every condition, created
  together, which may take a slot or two beyond the free ones), starting after the study served last, none
  beyond its share (the slots over the studies that can use more, rounded up);
- the studies never take the service past `max_active - reserve` runs queued or running: the reserve (a
  tenth of `max_active`, at least 1) is kept for single runs, so no number of studies makes a POST /api/runs
  a 429 (their runs count in `max_active` like any).

A point the engine refuses (values fine one by one but not together) is stored as a failed run with the
engine's message, never dropped; a design that fails fails its run in the worker.
"""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass
from typing import Any

import optuna
from pydantic import ValidationError
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from ilcrc.engine import SPEC_VERSION, EngineError, RunProblem, prepare

from ...version import __version__
from .. import repository as repo
from ..jobs import Priority
from ..models import Run, RunStatus, Sampler, Study, StudyPoint, StudyStatus
from ..runner import JobManager
from ..store_errors import reason_of
from . import tpe
from .objective import Verdict, verdict
from .scores import FINAL, Score
from .space import SPACE, apply, apply_condition

__all__ = ["SLOTS_PER_WORKER", "StudyDriver", "reserve_for", "run_name", "study_tag"]

log = logging.getLogger(__name__)

SLOTS_PER_WORKER = 2
"""Runs of all studies together queued or running, per worker: each worker busy and one run ready behind it."""


def study_tag(kind: str, number: int) -> str:
    """The tag every run of study `number` of `kind` carries (`sweep-3`, `tuning-2`: the runs table filters by it)."""
    return f"{kind}-{number}"


def reserve_for(max_active: int) -> int:
    """Active runs the studies leave to single runs: a tenth of `max_active`, at least 1 (none when the limit
    is a single run, which a study may then hold)."""
    return min(max(1, max_active // 10), max_active - 1)


_Created = tuple[Run, RunProblem | None]
"""A study run just created, and its checked problem (None: the engine refused its spec; the run failed)."""


@dataclass
class _Room:
    """A running study in one round of feeding: its runs queued or running and its open points."""

    study: Study
    conditions: list[dict[str, Any]]
    active: int
    open_points: int


class StudyDriver:
    """Drives the running studies from one daemon thread; see the module docstring."""

    join_timeout = 10.0
    """Seconds `shutdown` waits for a round in progress."""

    def __init__(self, *, jobs: JobManager, max_active: int, workers: int) -> None:
        self.jobs = jobs
        self.max_active = max_active
        self.workers = workers
        self.slots = SLOTS_PER_WORKER * workers
        self.reserve = reserve_for(max_active)
        self._lock = threading.RLock()  # one round, cancel or delete at a time: a cancel never misses a new run
        self._wake = threading.Event()
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="ilcrc-studies", daemon=True)
        self._samplers: dict[int, optuna.samplers.TPESampler] = {}  # study id -> its TPE sampler in this process
        self._served = 0  # the id of the study that got the last run (round-robin)

    def parallel(self, conditions: int) -> int:
        """Points of a TPE study open at a time: the workers over the runs per point, at least 1."""
        return max(1, self.workers // max(conditions, 1))

    def start(self) -> None:
        """Listen for ended runs and go on with the studies a previous service left running."""
        self.jobs.on_finish(lambda _run_id: self._wake.set())
        self._thread.start()
        self._wake.set()

    def shutdown(self) -> None:
        self._closing.set()
        self._wake.set()
        self._thread.join(timeout=self.join_timeout)

    def created(self) -> None:
        """A study was stored: start it."""
        self._wake.set()

    def cancel(self, study_id: int) -> bool:
        """Stop the study, cancel its queued and running runs and fail its open points; False if it had
        already finished. (It opens its own write session inside the driver's lock: a caller holding the
        database's write lock while waiting for the driver's would deadlock with a driver waiting for the
        database.)"""
        with self._lock:
            return self.jobs.write(lambda session: self._cancel(session, study_id))

    def delete(self, study_id: int, *, keep_runs: bool) -> None:
        """Cancel the study if it is running, then delete it with its points, and its runs unless `keep_runs`."""
        with self._lock:

            def delete(session: Session) -> None:
                self._cancel(session, study_id)
                repo.delete_study(session, study=repo.study_by_id(session, study_id=study_id), keep_runs=keep_runs)

            self.jobs.write(delete)

    def _cancel(self, session: Session, study_id: int) -> bool:
        if not repo.finish_study(session, study_id=study_id, status=StudyStatus.cancelled):
            return False
        for run_id in repo.active_study_runs(session, study_id=study_id):
            self.jobs.cancel(session=session, run_id=run_id)
        if repo.study_by_id(session, study_id=study_id).sampler == Sampler.tpe:
            for point in repo.study_points(session, study_id=study_id, told=False):
                _record(point, Verdict(None, (), "cancelled with the tuning"))
        session.commit()
        self._samplers.pop(study_id, None)
        return True

    def _loop(self) -> None:
        while not self._closing.is_set():
            self._wake.wait(timeout=5.0)
            self._wake.clear()
            if self._closing.is_set():
                return
            try:
                self._round()
            except Exception as exc:  # a bug in one round must not stop the studies: the next wake retries
                if self._closing.is_set() and isinstance(exc, SQLAlchemyError):
                    # the store is away as the service stops: the next start goes on from what is stored
                    log.warning("the studies' last round was not stored: %s", reason_of(exc))
                    return
                log.exception("a round of the studies failed")

    def _round(self) -> None:
        """Tell the TPE points whose runs have ended, feed every study its share, submit the new runs."""
        with self._lock:
            self.jobs.write(self._tell)
            created = self.jobs.write(self._feed)
            for run, problem in created:
                if problem is not None:
                    self.jobs.submit(run, problem, priority=Priority.study)
            if any(problem is None for _run, problem in created):
                self._wake.set()  # refused at once: its point is told (or its study finished) in the next round

    def _tell(self, session: Session) -> None:
        """Store the verdict on every open point of a running TPE study whose runs have all ended."""
        for study in repo.running_studies(session):
            if study.sampler != Sampler.tpe:
                continue
            points = repo.study_points(session, study_id=study.id, told=False)
            if not points:
                continue
            request = study.request
            scored = repo.study_run_scores(session, study_id=study.id, target=request["target"])
            for point in points:
                scores = [
                    scored.get((point.number, c), (None, Score("deleted")))[1]
                    for c in range(len(request["conditions"]) or 1)
                ]
                if all(s.status in FINAL for s in scores):
                    told = verdict(
                        scores,
                        objective=request["objective"],
                        scored_on=request["scored_on"],
                        budget=request["budget"],
                        trials=request["trials"],
                    )
                    _record(point, told)
        session.commit()

    def _feed(self, session: Session) -> list[_Created]:
        """Create the studies' next runs as their shares allow (one transaction); every run created, with its
        checked problem. Marks a study done once all of its runs exist and none is active."""
        free = repo.room_for_runs(session, limit=self.max_active - self.reserve)  # takes the run-creation lock
        active = repo.active_runs_by_study(session)
        rooms = [self._room(session, study, active.get(study.id, 0)) for study in repo.running_studies(session)]
        free = min(free, self.slots - sum(room.active for room in rooms))
        wanting = [room for room in rooms if self._can_open(room)]
        share = math.ceil(self.slots / len(wanting)) if wanting else 0
        turns = [room for room in _after(wanting, self._served) if room.active < share]
        created: list[_Created] = []
        while free > 0 and turns:
            room = turns.pop(0)
            runs = self._open(session, room)
            queued = sum(problem is not None for _run, problem in runs)
            room.active += queued
            free -= queued
            created += runs
            self._served = room.study.id
            if self._can_open(room) and room.active < share:
                turns.append(room)
        session.commit()
        for room in rooms:
            study = room.study
            if study.fed == study.total * len(room.conditions) and room.active == 0 and room.open_points == 0:
                repo.finish_study(session, study_id=study.id, status=StudyStatus.done)
                self._samplers.pop(study.id, None)
        return created

    def _room(self, session: Session, study: Study, active: int) -> _Room:
        open_ = len(repo.study_points(session, study_id=study.id, told=False)) if study.sampler == Sampler.tpe else 0
        return _Room(study, study.request["conditions"] or [{}], active, open_)

    def _can_open(self, room: _Room) -> bool:
        """Whether the study has a run to create now: a grid or random study until every run is fed, a TPE
        study while it may open another point."""
        study, conditions = room.study, len(room.conditions)
        if study.sampler != Sampler.tpe:
            return study.fed < study.total * conditions
        return study.fed < study.total * conditions and room.open_points < self.parallel(conditions)

    def _open(self, session: Session, room: _Room) -> list[_Created]:
        """The study's next run (grid, random), or its next point's runs under every condition (TPE)."""
        study, conditions = room.study, room.conditions
        number, condition = divmod(study.fed, len(conditions))
        if study.sampler != Sampler.tpe:
            params = repo.study_point(session, study_id=study.id, number=number).params
            return [self._add_run(session, study, number, params, condition, conditions)]
        params = self._ask(session, study, number)
        repo.add_point(session, study_id=study.id, number=number, params=params)
        room.open_points += 1
        return [self._add_run(session, study, number, params, c, conditions) for c in range(len(conditions))]

    def _ask(self, session: Session, study: Study, asked: int) -> dict[str, Any]:
        """The TPE sampler's next point, from the study's points so far (its sampler made on first use)."""
        request = study.request
        conditions = len(request["conditions"]) or 1
        sampler = self._samplers.get(study.id)
        if sampler is None:
            seed = tpe.seed_of(request["seed"], asked)
            parallel = self.parallel(conditions) > 1
            sampler = self._samplers[study.id] = tpe.sampler(
                seed=seed, startup=request["startup"], constant_liar=parallel
            )
        told = [tpe.Told(point.params, _verdict_of(point)) for point in repo.study_points(session, study_id=study.id)]
        return tpe.ask(sampler, tpe.distributions(SPACE.validate_python(request["space"])), told)

    def _add_run(
        self,
        session: Session,
        study: Study,
        number: int,
        params: dict[str, Any],
        condition: int,
        conditions: list[dict[str, Any]],
    ) -> _Created:
        """The run of point `number` under `condition`, linked to the study, with its checked problem (None:
        the engine refused its spec and the run failed at once)."""
        request = study.request
        run, problem = add_study_run(
            session,
            spec=apply_condition(apply(request["spec"], params), conditions[condition]),
            scheme=request["scheme"],
            # numbered from 1, as the dashboard's tables number a study's points and evaluations
            name=run_name(f"{study.name} #{number + 1}", params, condition if len(conditions) > 1 else None),
            tags=[*request["tags"], study_tag(study.kind, study.number)],
        )
        repo.link_study_run(session, study=study, point=number, condition=condition, run=run)
        return run, problem


def _after(rooms: list[_Room], served: int) -> list[_Room]:
    """`rooms` (oldest study first) in turn from the first study after the one `served` last."""
    later = [room for room in rooms if room.study.id > served]
    return later + [room for room in rooms if room.study.id <= served]


def _record(point: StudyPoint, told: Verdict) -> None:
    """Store `told` on the point (not committed)."""
    point.state = "fail" if told.error is not None else "complete"
    point.value, point.feasible, point.error = told.value, told.feasible, told.error
    point.constraints = list(told.constraints) if told.error is None else None


def _verdict_of(point: StudyPoint) -> Verdict | None:
    """The verdict a point was told (None while open). A point told before revision 0009 has no stored
    constraints: it counts as just within them, or just beyond, as it was feasible or not."""
    if point.state is None:
        return None
    if point.state == "fail":
        return Verdict(None, (), point.error or "failed")
    constraints = point.constraints if point.constraints is not None else [0.0 if point.feasible else 1.0]
    return Verdict(point.value, tuple(constraints), None)


def add_study_run(
    session: Session, *, spec: dict[str, Any], scheme: dict[str, Any], name: str, tags: list[str]
) -> _Created:
    """A study's run of `spec` (not committed) and its problem, checked once (`engine.prepare`): queued with the
    spec as validated (`RunSpec.given`, as a run posted to the API is), or failed at once with the engine's
    message if it refuses the spec (stored as it was; `scheme`, the study's, stands in for the one it could not
    read; no problem)."""
    try:
        problem = prepare(spec)
    except (EngineError, ValidationError) as exc:
        run = repo.add_run(
            session, spec=spec, scheme=scheme, trials=1, engine_version=__version__, name=name, tags=tags, notes=""
        )
        run.status, run.error, run.finished_at = RunStatus.failed, _reason(exc), run.created_at
        return run, None
    parsed = problem.spec
    run = repo.add_run(
        session,
        spec=parsed.given(),
        spec_version=SPEC_VERSION,
        scheme=parsed.scheme.model_dump(),
        trials=parsed.trials,
        engine_version=__version__,
        name=name,
        tags=tags,
        notes="",
    )
    return run, problem


def run_name(study: str, params: dict[str, Any], condition: int | None) -> str:
    """A study run's name: the study's and the point's number, the point's values, and its condition if
    there are several."""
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
