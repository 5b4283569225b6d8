"""A tuning in this process, without the service or its store (`ilcrc reproduce --rig --tuned`): the sampler
of a service tuning (`tpe`, seeded TPE, asked from the points told so far), the same objective and constraints
(`objective.verdict`) of each evaluation's `Score`, one engine run per evaluation, one after the other.
The best evaluation is the feasible one of lowest value, as `GET /api/tunings/{id}` reports it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ilcrc.engine import EngineError, RunResult, parse_spec, run

from . import tpe
from .objective import Objective, verdict
from .scores import TARGET, Score, trials_to_target
from .space import SPACE, apply

__all__ = ["WEIGHTS", "Tuned", "score_of", "tune", "tune_weights"]

WEIGHTS = {"weights.q1": {"log": [1e-2, 1e4]}, "weights.q2": {"log": [1e-3, 10.0]}}
"""The space of `tune_weights`: q1 and q2 log-uniform (r = 1: only q1 / r and q2 / r matter), a decade beyond
the grid that chose the defaults (docs/weights.md: q1 0.1..1000, q2 0.01..1) on each side."""


@dataclass(frozen=True)
class Tuned:
    """The best feasible evaluation's params, value and run (None each when no evaluation was feasible),
    and every evaluation as {params, value, feasible, error}."""

    params: dict[str, Any] | None
    value: float | None
    result: RunResult | None
    evaluations: list[dict[str, Any]]


def score_of(result: RunResult, target: float = TARGET) -> Score:
    """The score of a finished run, as the store scores it (`repository.study_run_scores`)."""
    summary = result.summary()
    modes = [a.design["slowest_mode"] for a in result.axes.values() if "slowest_mode" in a.design]
    return Score(
        status="done",
        final_mse=summary["final_mse"],
        first_mse=summary["first_mse"],
        mean_effort=summary["mean_effort"],
        trials_to_target=trials_to_target(result.mse.tolist(), target),
        slowest_mode=max(modes) if modes else None,
    )


def tune(
    spec: Mapping[str, Any],
    space: Mapping[str, Any],
    *,
    evaluations: int,
    seed: int = 0,
    startup: int = 10,
    objective: Objective = "final_mse",
    target: float = TARGET,
) -> Tuned:
    """Minimise `objective` of `spec` over `space` (a tuning's space, `space.TuningSpace`) in `evaluations`
    engine runs; a run the engine refuses or that diverges is told failed with its reason."""
    dists = tpe.distributions(SPACE.validate_python(dict(space)))
    trials = parse_spec(dict(spec)).trials
    sampler = tpe.sampler(seed=seed, startup=startup, constant_liar=False)
    points: list[tpe.Told] = []
    best: tuple[float, dict[str, Any], RunResult] | None = None
    log: list[dict[str, Any]] = []
    for _ in range(evaluations):
        params = tpe.ask(sampler, dists, points)
        result = None
        try:
            result = run(apply(spec, params))
            score = score_of(result, target)
        except EngineError as exc:
            score = Score("failed", error=exc.message)
        told_k = verdict([score], objective=objective, scored_on=None, budget={}, trials=trials)
        points.append(tpe.Told(params, told_k))
        log.append({"params": params, "value": told_k.value, "feasible": told_k.feasible, "error": told_k.error})
        better = best is None or (told_k.value is not None and told_k.value < best[0])
        if told_k.feasible and told_k.value is not None and result is not None and better:
            best = (told_k.value, params, result)
    if best is None:
        return Tuned(None, None, None, log)
    return Tuned(best[1], best[0], best[2], log)


def tune_weights(
    spec: Mapping[str, Any], *, evaluations: int, seed: int = 0
) -> tuple[dict[str, float] | None, RunResult | None]:
    """q1 and q2 of `spec` tuned over WEIGHTS for the least final MSE (`tune`): the spec's tuned `weights`
    and the best run, or (None, None) when no evaluation was feasible (`reproduce.reproduce_rig`'s `tune`)."""
    tuned = tune(spec, WEIGHTS, evaluations=evaluations, seed=seed)
    if tuned.params is None:
        return None, None
    return apply(spec, tuned.params)["weights"], tuned.result
