"""A study as the API shows it, scored from what the store holds: a sweep with its points, their worst case
over the conditions and the best point under the budget (`scores`); a tuning with its points (evaluations),
what each was told and the best feasible value so far (docs/api.md).

A study's progress counts the points that are finished: every run of the point created and ended (a point
whose runs were never created, in a cancelled study, is not finished)."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from .. import repository as repo
from ..models import Study, StudyPoint, StudyStatus
from ..schemas import (
    SweepPoint,
    SweepPublic,
    SweepRunScore,
    TuningEvaluationView,
    TuningPublic,
    TuningRunScore,
)
from .scores import FINAL, Score, best, worst_case

__all__ = ["metrics", "sweep_view", "tuning_view"]

_Runs = list[tuple[int | None, Score]]
"""A point's runs, one per condition: (run id, or None if it does not exist, and its score)."""


def sweep_view(session: Session, study: Study, *, with_points: bool) -> SweepPublic:
    """The sweep with its progress in points, and (`with_points`) every point and the best one."""
    request = study.request
    points, scores, finished = [], [], 0
    for number, params, runs, fed in _points(session, study, repo.study_points(session, study_id=study.id)):
        score = worst_case([s for _, s in runs])
        points.append(_sweep_point(number, params, score, runs))
        scores.append(score)
        if fed and score.status in FINAL:
            finished += 1
    view = SweepPublic(
        **_study_fields(study, fields=list(request["grid"])),
        progress={"done": finished, "total": study.total, "runs": study.total * _conditions(study)},
    )
    if with_points:
        chosen = best(scores, objective=request["objective"], budget=request["budget"])
        view.points = points
        view.best = None if chosen is None else points[chosen]
    return view


def tuning_view(session: Session, study: Study, *, parallel: int, with_evaluations: bool) -> TuningPublic:
    """The tuning with its progress in evaluations told, and (`with_evaluations`) every evaluation, the best
    one and the best value so far after each."""
    request = study.request
    rows = repo.study_points(session, study_id=study.id)
    view = TuningPublic(
        **_study_fields(study, fields=list(request["space"])),
        progress={"done": sum(p.state is not None for p in rows), "total": study.total},
        parallel=parallel,
        study=study.optuna_study or "",
    )
    if not with_evaluations:
        return view
    evaluations = []
    for (number, params, runs, _fed), point in zip(_points(session, study, rows), rows, strict=True):
        score = worst_case([s for _, s in runs])
        evaluations.append(
            TuningEvaluationView(
                number=number,
                params=params,
                run_ids=[run_id for run_id, _ in runs],
                status=score.status,
                state=point.state,
                value=point.value,
                feasible=point.feasible,
                error=point.error,
                stable=score.stable,
                diverged=score.diverged,
                runs=[TuningRunScore(condition=c, run_id=run_id, **metrics(s)) for c, (run_id, s) in enumerate(runs)],
                **{k: v for k, v in metrics(score).items() if k not in ("status", "first_mse", "error")},
            )
        )
    view.evaluations = evaluations
    chosen: TuningEvaluationView | None = None
    view.best_so_far = []
    for evaluation in evaluations:
        if evaluation.feasible and (chosen is None or evaluation.value < chosen.value):  # type: ignore[operator]
            chosen = evaluation
        view.best_so_far.append(None if chosen is None else chosen.value)
    view.best = chosen
    return view


def metrics(score: Score) -> dict[str, Any]:
    """A score as a run's or a point's view shows it."""
    return {
        "status": score.status,
        "first_mse": score.first_mse,
        "final_mse": score.final_mse,
        "trials_to_target": score.trials_to_target,
        "mean_effort": score.mean_effort,
        "slowest_mode": score.slowest_mode,
        "error": score.error,
    }


def _conditions(study: Study) -> int:
    return len(study.request["conditions"]) or 1


def _points(session: Session, study: Study, rows: list[StudyPoint]) -> list[tuple[int, dict[str, Any], _Runs, bool]]:
    """Each of the study's points `rows`: its number, params, runs (one per condition), and whether all of
    those were created. A run not created yet is `pending` while the study runs (`cancelled` once it has
    stopped); one created and since deleted, `deleted`."""
    conditions = _conditions(study)
    scored = repo.study_run_scores(session, study_id=study.id, target=study.request["target"])
    unfed = Score("pending" if study.status == StudyStatus.running else "cancelled")
    out = []
    for point in rows:
        runs: _Runs = []
        for condition in range(conditions):
            fed = point.number * conditions + condition < study.fed
            runs.append(scored.get((point.number, condition), (None, Score("deleted") if fed else unfed)))
        out.append((point.number, point.params, runs, (point.number + 1) * conditions <= study.fed))
    return out


def _sweep_point(number: int, params: dict[str, Any], score: Score, runs: _Runs) -> SweepPoint:
    return SweepPoint(
        index=number,
        params=params,
        run_id=runs[0][0],
        stable=score.stable,
        diverged=score.diverged,
        runs=[SweepRunScore(condition=c, run_id=run_id, **metrics(s)) for c, (run_id, s) in enumerate(runs)],
        **metrics(score),
    )


def _study_fields(study: Study, *, fields: list[str]) -> dict[str, Any]:
    """The fields of `schemas.StudyPublic` but `progress`: who, when, the fields studied and the request."""
    return {
        "id": study.number,
        "name": study.name,
        "tags": study.request["tags"],
        "status": study.status,
        "created_at": study.created_at,
        "finished_at": study.finished_at,
        "fields": fields,
        "request": study.request,
    }
