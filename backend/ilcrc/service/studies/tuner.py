"""Tunings as jobs: Optuna's TPE sampler (seeded) asked for params and told the outcome of each evaluation
(`objective.outcome`), ask-and-tell, from one service thread, as `feeder.SweepFeeder` feeds sweeps.

An evaluation is one normal run per condition (tagged `tuning-<id>`), created and submitted through the
`JobManager`. At most `parallel` evaluations of a tuning are open at a time (the service's workers over
the number of conditions, at least 1), never taking the service past its active-run limit; with more
than one open, TPE's `constant_liar` keeps them apart. A run that fails (a design error, a spec the
engine refuses, an interrupted or deleted run) is told as FAIL with its reason; a budget is a constraint
(TPE's `constraints_func`). Everything needed to go on is stored (the evaluations and their runs here,
the trials in Optuna's storage), so a restarted service goes on: open evaluations are told when their runs
end, a trial Optuna handed out but never stored as an evaluation is evaluated, and the sampler is seeded
with `seed` mixed with the count of evaluations so far (a tuning that was never interrupted gets exactly
`seed`'s sequence; one that was does not redraw the points it already has).
"""

from __future__ import annotations

import contextlib
import functools
import uuid
import warnings
from collections.abc import Callable
from typing import Annotated

import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution
from optuna.trial import FrozenTrial, TrialState
from pydantic import Field, StrictBool, StrictFloat, StrictInt, StrictStr, TypeAdapter, model_validator
from sqlalchemy.orm import Session

from .. import repository as repo
from ..models import Run, RunStatus, Tuning, TuningEvaluation, TuningStatus
from ..runner import JobManager
from . import tuning_store as store
from .driver import StudyDriver
from .feeder import add_study_run, run_name
from .objective import Outcome, outcome
from .scores import FINAL, Score
from .space import MAX_FIELDS, MAX_RUNS, Range, apply, apply_condition
from .space import Path as FieldPath

__all__ = [
    "SPACE",
    "Tuner",
    "TuningRange",
    "TuningSpace",
    "distributions",
    "study_name",
    "tpe_sampler",
    "tuning_tag",
]

optuna.logging.set_verbosity(optuna.logging.WARNING)


class TuningRange(Range):
    """A sweep's range (`space.Range`); without `points` the whole interval, log-uniform or uniform."""

    points: Annotated[int, Field(ge=1, le=MAX_RUNS)] | None = None  # type: ignore[assignment]

    @model_validator(mode="after")
    def _ordered(self) -> TuningRange:
        lo, hi = self.ends()
        if lo > hi:
            raise ValueError(f"give [lo, hi] with lo <= hi, not [{lo:g}, {hi:g}]")
        return self


Choice = StrictBool | StrictInt | StrictFloat | StrictStr | None
"""A value of a listed field (Optuna's categorical choices are scalars)."""
TuningValues = Annotated[list[Choice], Field(min_length=1, max_length=MAX_RUNS)] | TuningRange
TuningSpace = Annotated[dict[FieldPath, TuningValues], Field(min_length=1, max_length=MAX_FIELDS)]
SPACE: TypeAdapter[dict[str, TuningValues]] = TypeAdapter(TuningSpace)


def tuning_tag(tuning_id: int) -> str:
    """The tag every run of tuning `tuning_id` carries (the runs table filters by it)."""
    return f"tuning-{tuning_id}"


def study_name() -> str:
    """A new Optuna study name (unique even if the service's database is replaced and the Optuna storage
    beside it kept)."""
    return f"ilcrc-tuning-{uuid.uuid4().hex}"


def distributions(space: dict[str, TuningValues]) -> dict[str, BaseDistribution]:
    """Optuna's distribution of each field: a log range log-uniform (FloatDistribution(log=True)), a
    linear range uniform; with `points`, or a list, one of those values (categorical)."""
    out: dict[str, BaseDistribution] = {}
    for path, values in space.items():
        if isinstance(values, Range) and values.points is None:
            lo, hi = values.ends()
            out[path] = FloatDistribution(lo, hi, log=values.log is not None)
        else:
            choices = values.values() if isinstance(values, Range) else values
            out[path] = CategoricalDistribution(list(dict.fromkeys(choices)))
    return out


def tpe_sampler(
    *, seed: int, startup: int, constant_liar: bool, constraints: Callable[[FrozenTrial], tuple[float, ...]]
) -> optuna.samplers.TPESampler:
    """A tuning's sampler: TPE seeded with `seed`, `startup` random trials first, `constraints(trial)` the
    constraints told with the trial's value (feasible when all <= 0)."""
    with warnings.catch_warnings():  # deprecated in 5.0 for Trial.set_constraint, which needs a live Trial
        warnings.simplefilter("ignore", FutureWarning)
        return optuna.samplers.TPESampler(
            seed=seed, n_startup_trials=startup, constant_liar=constant_liar, constraints_func=constraints
        )


class Tuner(StudyDriver):
    """Drives the running tunings; see the module docstring. A cancel also tells the tuning's open
    evaluations FAIL."""

    thread_name = "ilcrc-tunings"
    failure = "driving the tunings failed"
    join_timeout = 10.0

    def __init__(
        self,
        *,
        jobs: JobManager,
        max_active: int,
        workers: int,
        storage: Callable[[], optuna.storages.BaseStorage],
    ) -> None:
        super().__init__(jobs=jobs, max_active=max_active)
        self.workers = workers
        self._make_storage = storage
        self._storage: optuna.storages.BaseStorage | None = None
        self._studies: dict[int, optuna.Study] = {}
        self._constraints: dict[tuple[int, int], tuple[float, ...]] = {}  # (tuning, trial) -> told constraints

    def parallel(self, conditions: int) -> int:
        """Evaluations of one tuning open at a time: the workers over the runs per evaluation, at least 1."""
        return max(1, self.workers // max(conditions, 1))

    def delete(self, tuning_id: int, *, keep_runs: bool) -> None:
        """Cancel the tuning if it is running, then delete it and its Optuna study, and its runs unless
        `keep_runs`."""
        with self._lock:

            def delete(session: Session) -> str:
                self._cancel(session, tuning_id)
                tuning = store.get_tuning(session, tuning_id=tuning_id)
                study = tuning.study
                store.delete_tuning(session, tuning=tuning, keep_runs=keep_runs)
                return study

            name = self.jobs.write(delete)
            self._studies.pop(tuning_id, None)
            with contextlib.suppress(KeyError):  # never started: no study was created
                optuna.delete_study(study_name=name, storage=self.storage())

    def storage(self) -> optuna.storages.BaseStorage:
        """Optuna's storage, made on first use (its tables are created then)."""
        with self._lock:
            if self._storage is None:
                self._storage = self._make_storage()
            return self._storage

    def _cancel(self, session: Session, tuning_id: int) -> bool:
        if not store.finish_tuning(session, tuning_id=tuning_id, status=TuningStatus.cancelled):
            return False
        for run_id in store.active_runs(session, tuning_id=tuning_id):
            self.jobs.cancel(session=session, run_id=run_id)
        tuning = store.get_tuning(session, tuning_id=tuning_id)
        for evaluation in store.evaluations(session, tuning_id=tuning_id, told=False):
            self._tell(tuning, evaluation, Outcome(None, (), "cancelled with the tuning"))
        session.commit()
        self._studies.pop(tuning_id, None)
        return True

    def _round(self) -> None:
        with self._lock:
            for tuning_id in self.jobs.write(store.running_tunings):
                self.jobs.write(functools.partial(self._tell_finished, tuning_id=tuning_id))
                runs = self.jobs.write(functools.partial(self._ask, tuning_id=tuning_id))
                for run in runs:
                    if run.status == RunStatus.queued:
                        self.jobs.submit(run)
                    else:
                        self._wake.set()  # failed at once: tell it in the next round

    def _study(self, tuning: Tuning) -> optuna.Study:
        """The tuning's Optuna study (created on first use) with its seeded TPE sampler."""
        study = self._studies.get(tuning.id)
        if study is None:
            request = tuning.request
            conditions = len(request["conditions"]) or 1
            sampler = tpe_sampler(
                seed=(request["seed"] + 1_000_003 * tuning.asked) % 2**32,
                startup=request["startup"],
                constant_liar=self.parallel(conditions) > 1,
                constraints=functools.partial(self._told_constraints, tuning.id),
            )
            study = optuna.create_study(
                study_name=tuning.study, storage=self.storage(), sampler=sampler, load_if_exists=True
            )
            self._studies[tuning.id] = study
        return study

    def _told_constraints(self, tuning_id: int, trial: FrozenTrial) -> tuple[float, ...]:
        return self._constraints.pop((tuning_id, trial.number))

    def _tell(self, tuning: Tuning, evaluation: TuningEvaluation, told: Outcome) -> None:
        """Tell Optuna (a trial already finished is left alone: a restart between telling and storing) and
        record it on the evaluation (not committed)."""
        study = self._study(tuning)
        if told.error is not None:
            study.tell(evaluation.trial, state=TrialState.FAIL, skip_if_finished=True)
        else:
            self._constraints[tuning.id, evaluation.trial] = told.constraints
            study.tell(evaluation.trial, told.value, skip_if_finished=True)
            self._constraints.pop((tuning.id, evaluation.trial), None)
        evaluation.state = "fail" if told.error is not None else "complete"
        evaluation.value, evaluation.feasible, evaluation.error = told.value, told.feasible, told.error

    def _tell_finished(self, session: Session, *, tuning_id: int) -> None:
        """Tell every open evaluation whose runs have all ended (committed)."""
        tuning = store.get_tuning(session, tuning_id=tuning_id)
        request = tuning.request
        conditions = len(request["conditions"]) or 1
        scored = store.run_scores(session, tuning_id=tuning_id, target=request["target"])
        for evaluation in store.evaluations(session, tuning_id=tuning_id, told=False):
            scores = [scored.get((evaluation.number, c), (None, Score("deleted")))[1] for c in range(conditions)]
            if any(s.status not in FINAL for s in scores):
                continue
            told = outcome(
                scores,
                objective=request["objective"],
                scored_on=request["scored_on"],
                budget=request["budget"],
                trials=request["trials"],
            )
            self._tell(tuning, evaluation, told)
        session.commit()

    def _ask(self, session: Session, *, tuning_id: int) -> list[Run]:
        """Open the tuning's next evaluations as room allows (one transaction) and return their runs; marks
        the tuning done once every evaluation has been asked and told."""
        tuning = store.get_tuning(session, tuning_id=tuning_id)
        request = tuning.request
        conditions = request["conditions"] or [{}]
        evaluations = store.evaluations(session, tuning_id=tuning_id)
        open_ = sum(e.state is None for e in evaluations)
        if tuning.asked >= tuning.total and open_ == 0:
            store.finish_tuning(session, tuning_id=tuning_id, status=TuningStatus.done)
            self._studies.pop(tuning_id, None)
            return []
        room = min(
            self.parallel(len(conditions)) - open_,
            (self.max_active - repo.count_active(session)) // len(conditions),
            tuning.total - tuning.asked,
        )
        if room <= 0:
            return []
        study = self._study(tuning)
        space = distributions(SPACE.validate_python(request["space"]))
        pending = self._unstored_trials(study, {e.trial for e in evaluations}, space)
        runs = []
        for _ in range(room):
            trial = pending.pop(0) if pending else study.ask(space)
            params = {path: trial.params[path] for path in space}
            evaluation = store.add_evaluation(session, tuning=tuning, trial=trial.number, params=params)
            for index, condition in enumerate(conditions):
                run = add_study_run(
                    session,
                    spec=apply_condition(apply(request["spec"], params), condition),
                    scheme=request["scheme"],
                    name=run_name(
                        f"{tuning.name} #{evaluation.number}", params, index if len(conditions) > 1 else None
                    ),
                    tags=[*request["tags"], tuning_tag(tuning.id)],
                )
                store.link_run(session, evaluation=evaluation, condition=index, run=run)
                runs.append(run)
        session.commit()
        return runs

    @staticmethod
    def _unstored_trials(
        study: optuna.Study, stored: set[int], space: dict[str, BaseDistribution]
    ) -> list[FrozenTrial]:
        """Trials Optuna handed out that no evaluation holds (the service stopped, or its write was retried,
        between asking and storing): those with all their params, oldest first; the others told FAIL."""
        out = []
        for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            if trial.number in stored:
                continue
            if set(trial.params) == set(space):
                out.append(trial)
            else:
                study.tell(trial.number, state=TrialState.FAIL, skip_if_finished=True)
        return out
