"""/api/tunings: submit, list, read, cancel and delete tunings (each evaluation is one normal run per
condition; `studies.tuner` drives Optuna)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Path, Response, status
from fastapi.exceptions import RequestValidationError
from sqlalchemy.orm import Session

from ..deps import MAX_ID, SessionDep, SettingsDep, WriteSessionDep
from ..models import Tuning
from ..schemas import TuningCreate, TuningEvaluationView, TuningPublic, TuningRunScore, TuningsPublic
from ..studies import tuning_store as store
from ..studies.scores import Score, worst_case
from ..studies.space import MAX_RUNS, SpaceError, check_space
from ..studies.tuner import Tuner, study_name
from ..validation import validated_spec
from .studies import Limit, Offset, app_state, cancel_study, delete_study, metrics, study_fields

__all__ = ["router"]

router = APIRouter(prefix="/tunings", tags=["tunings"])

TuningId = Annotated[int, Path(ge=0, le=MAX_ID, description="a tuning's id")]


TunerDep = Annotated[Tuner, Depends(app_state("tunings"))]


def _invalid(loc: tuple[str | int, ...], message: str) -> RequestValidationError:
    return RequestValidationError([{"loc": ["body", *loc], "msg": message, "type": "value_error"}])


def _view(session: Session, tuning: Tuning, tuner: Tuner, *, with_evaluations: bool) -> TuningPublic:
    """The tuning with its progress in evaluations, and (`with_evaluations`) every evaluation, the best
    one and the best value so far after each."""
    request = tuning.request
    conditions = len(request["conditions"]) or 1
    rows = store.evaluations(session, tuning_id=tuning.id)
    view = TuningPublic(
        **study_fields(tuning, fields=list(request["space"])),
        progress={"done": sum(e.state is not None for e in rows), "total": tuning.total},
        parallel=tuner.parallel(conditions),
        study=tuning.study,
    )
    if not with_evaluations:
        return view
    scored = store.run_scores(session, tuning_id=tuning.id, target=request["target"])
    views = []
    for evaluation in rows:
        runs = [scored.get((evaluation.number, c), (None, Score("deleted"))) for c in range(conditions)]
        score = worst_case([s for _, s in runs])
        views.append(
            TuningEvaluationView(
                number=evaluation.number,
                params=evaluation.params,
                run_ids=[run_id for run_id, _ in runs],
                status=score.status,
                state=evaluation.state,
                value=evaluation.value,
                feasible=evaluation.feasible,
                error=evaluation.error,
                stable=score.stable,
                diverged=score.diverged,
                runs=[TuningRunScore(condition=c, run_id=run_id, **metrics(s)) for c, (run_id, s) in enumerate(runs)],
                **{k: v for k, v in metrics(score).items() if k not in ("status", "first_mse", "error")},
            )
        )
    view.evaluations = views
    best: TuningEvaluationView | None = None
    view.best_so_far = []
    for evaluation_view in views:
        if evaluation_view.feasible and (best is None or evaluation_view.value < best.value):  # type: ignore[operator]
            best = evaluation_view
        view.best_so_far.append(None if best is None else best.value)
    view.best = best
    return view


@router.post("", status_code=status.HTTP_202_ACCEPTED)
def submit_tuning(body: TuningCreate, session: WriteSessionDep, tuner: TunerDep) -> TuningPublic:
    """Check the space's ranges and values and every condition (422 naming the field), store the tuning
    and start it."""
    parsed = validated_spec(body.spec)
    conditions = body.conditions or [{}]
    if body.evaluations * len(conditions) > MAX_RUNS:
        message = f"{body.evaluations} evaluations x {len(conditions)} conditions is more than {MAX_RUNS} runs"
        raise _invalid(("evaluations",), message)
    if body.scored_on is not None and body.scored_on >= len(conditions):
        raise _invalid(("scored_on",), f"there are {len(conditions)} conditions: give 0 to {len(conditions) - 1}")
    try:
        check_space(body.spec, body.space, conditions)  # type: ignore[arg-type]  # a tuning range is a range
    except SpaceError as exc:
        loc = ("space", *exc.loc[1:]) if exc.loc[0] == "grid" else exc.loc
        raise _invalid(loc, exc.message) from None
    request = body.model_dump(mode="json", exclude={"name"}, exclude_none=False) | {
        "scheme": parsed.scheme.model_dump(),
        "trials": parsed.trials,
    }
    name = body.name or f"tuning {parsed.scheme.key} {' x '.join(body.space)}"
    tuning = store.create_tuning(session, name=name, request=request, study=study_name(), total=body.evaluations)
    tuner.created()
    return _view(session, tuning, tuner, with_evaluations=False)


@router.get("")
def list_tunings(
    session: SessionDep,
    settings: SettingsDep,
    tuner: TunerDep,
    limit: Limit = 50,
    offset: Offset = 0,
) -> TuningsPublic:
    """Tunings, newest first, with their progress (no evaluations)."""
    rows, count = store.list_tunings(session, limit=min(limit, settings.max_page_size), offset=offset)
    return TuningsPublic(data=[_view(session, t, tuner, with_evaluations=False) for t in rows], count=count)


@router.get("/{tuning_id}")
def read_tuning(tuning_id: TuningId, session: SessionDep, tuner: TunerDep) -> TuningPublic:
    """The tuning with every evaluation's params, runs, metrics and value, the best so far and the best."""
    return _view(session, store.get_tuning(session, tuning_id=tuning_id), tuner, with_evaluations=True)


@router.post("/{tuning_id}/cancel")
def cancel_tuning(tuning_id: TuningId, session: SessionDep, tuner: TunerDep) -> TuningPublic:
    """Stop asking, cancel the queued and running runs and tell their evaluations FAIL; 409 if finished."""
    return _view(session, cancel_study(session, tuner, Tuning, tuning_id), tuner, with_evaluations=False)


@router.delete("/{tuning_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_tuning(tuning_id: TuningId, session: SessionDep, tuner: TunerDep, keep_runs: bool = False) -> Response:
    """Cancel the tuning if it is running, then delete it, its Optuna study and its runs (`keep_runs=true`:
    the runs stay, as ordinary runs with the tuning's tag)."""
    return delete_study(session, tuner, Tuning, tuning_id, keep_runs=keep_runs)
