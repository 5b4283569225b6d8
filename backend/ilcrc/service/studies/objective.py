"""What a tuning minimises, and the constraints a point must meet, from the scores of its runs: the `Verdict`
its TPE sampler is told (`tpe`).

The objective is one of
- `"final_mse"`: log10 of the final MSE;
- `"trials_to_target"`: the first trial at or below target x trial 1;
- a weighted sum `{"final_mse": a, "mean_effort": b, "trials_to_target": c}` (any of the three) of
  a log10(final MSE) + b mean(u^2) + c trials_to_target,
read from the worst case over the conditions (`scores.worst_case`), or from one condition's run when
`scored_on` names it. A point is feasible when every constraint is <= 0 (Optuna's convention):
every run stable (slowest mode - 1 - ON_CIRCLE), none diverged (log10(final / first MSE)), and each
budget metric at most its bound on the worst case (metric - bound). A target never reached counts as
`trials + 1` trials and breaks its constraint; a non-finite term counts as `CEILING` and breaks one too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

from .scores import ON_CIRCLE, Metric, Score, worst_case

__all__ = ["CEILING", "Objective", "Verdict", "verdict"]

CEILING = 1e12
"""What a non-finite term of the objective or a constraint counts as (Optuna needs finite numbers)."""

Objective = Literal["final_mse", "trials_to_target"] | dict[Metric, float]


@dataclass(frozen=True)
class Verdict:
    """What a point's runs tell the sampler: `value` and `constraints` when they are done, else `error`
    (the point failed)."""

    value: float | None
    constraints: tuple[float, ...]
    error: str | None

    @property
    def feasible(self) -> bool | None:
        return None if self.error is not None else all(c <= 0 for c in self.constraints)


def verdict(
    scores: Sequence[Score],
    *,
    objective: Objective,
    scored_on: int | None,
    budget: Mapping[Metric, float],
    trials: int,
) -> Verdict:
    """The verdict on one point from the scores of its runs (one per condition, all finished): failed
    with the first error if a run is not done, else the objective's value and the constraints."""
    worst = worst_case(scores)
    if worst.status != "done":
        return Verdict(None, (), worst.error or f"a run of this evaluation was {worst.status}")
    weights = {objective: 1.0} if isinstance(objective, str) else objective
    scored = worst if scored_on is None else scores[scored_on]
    value = sum(weight * _term(scored, metric, trials) for metric, weight in weights.items())
    constraints = [
        *(_finite((s.slowest_mode or 0.0) - 1.0 - ON_CIRCLE) for s in scores),
        *(_growth(s) for s in scores),
        *(_finite(_term(worst, metric, trials, log=False) - bound) for metric, bound in budget.items()),
    ]
    if "trials_to_target" in weights and scored.trials_to_target is None:
        constraints.append(1.0)
    return Verdict(_finite(value), tuple(constraints), None)


def _term(score: Score, metric: Metric, trials: int, *, log: bool = True) -> float:
    if metric == "trials_to_target":
        return float(trials + 1 if score.trials_to_target is None else score.trials_to_target)
    value = getattr(score, metric)
    if value is None or not math.isfinite(value):
        return CEILING
    if metric == "final_mse" and log:
        return math.log10(value) if value > 0 else -CEILING
    return float(value)


def _growth(score: Score) -> float:
    """log10(final / first MSE): > 0 when the run diverged (a final MSE of 0 counts as -CEILING)."""
    final, first = score.final_mse or 0.0, score.first_mse or 0.0
    if not math.isfinite(final) or (final > 0 and first <= 0):
        return CEILING
    return -CEILING if final <= 0 else _finite(math.log10(final / first))


def _finite(value: float) -> float:
    return value if math.isfinite(value) else CEILING
