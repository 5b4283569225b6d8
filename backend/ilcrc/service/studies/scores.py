"""The scores of a study's runs: per run from what the store holds, per point the worst case over its
conditions, and the best point under a budget.

- `final_mse`: the MSE of the last trial; `mean_effort`: the mean over trials of mean(u^2).
- `trials_to_target`: the first trial k with MSE_k <= target x MSE_1 (target 1e-3 unless the study says
  otherwise); None if no trial reached it.
- `slowest_mode`: |z| of the design's slowest closed-loop mode (the spectrum of the design model,
  feedback and estimator together, as `analyse` reports it), computed by the worker with the result from
  the poles the design already holds, and stored with the run; the largest over the axes.
- `stable`: that mode is not outside the unit circle, to rounding (`ON_CIRCLE`). ILC with one model has a
  mode at exactly 1 (the reset internal model's, which the error cannot see: `lifted.trial_to_trial`); it
  does not grow, so it counts as stable.
- `diverged`: the run ended with a final MSE that is not finite or above its first trial's.

A budget bounds metrics from above; one below the least a metric can be (`FLOORS`) can never be met and is
refused when the study is submitted (`check_budget`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal

from .space import StudyError

__all__ = [
    "FINAL",
    "FLOORS",
    "METRICS",
    "ON_CIRCLE",
    "TARGET",
    "Metric",
    "Objective",
    "Score",
    "best",
    "check_budget",
    "trials_to_target",
    "worst_case",
]

TARGET = 1e-3
"""Default target of `trials_to_target`: three decades below trial 1."""
ON_CIRCLE = 1e-9
"""A mode with |z| < 1 + ON_CIRCLE is not outside the unit circle (1.0000000000000007 is 1 to rounding)."""
FINAL = frozenset({"done", "failed", "cancelled", "deleted"})
"""Statuses of a run (or point) that will not change; `deleted`: the run was deleted from the store."""

Metric = Literal["final_mse", "trials_to_target", "mean_effort"]
METRICS: tuple[Metric, ...] = ("final_mse", "trials_to_target", "mean_effort")
Objective = Literal["final_mse", "trials_to_target"]
FLOORS: dict[Metric, tuple[float, str]] = {
    "final_mse": (0.0, "a mean of e^2"),
    "mean_effort": (0.0, "a mean of u^2"),
    "trials_to_target": (1.0, "trials count from 1"),
}
"""The least each metric of a budget can be, and why."""
_ORDER = {"failed": 0, "deleted": 1, "cancelled": 2, "running": 3, "queued": 4, "pending": 5, "done": 6}
"""How a point's status follows from its runs': the first of these that any run has."""


@dataclass(frozen=True)
class Score:
    """A run's (or a point's) status and metrics; metrics are None until it is done."""

    status: str
    final_mse: float | None = None
    first_mse: float | None = None
    mean_effort: float | None = None
    trials_to_target: int | None = None
    slowest_mode: float | None = None
    error: str | None = None

    @property
    def stable(self) -> bool | None:
        return None if self.slowest_mode is None else self.slowest_mode < 1.0 + ON_CIRCLE

    @property
    def diverged(self) -> bool | None:
        if self.status != "done" or self.final_mse is None or self.first_mse is None:
            return None
        return not math.isfinite(self.final_mse) or self.final_mse > self.first_mse

    @property
    def reached(self) -> bool:
        """Whether it is done and reached the target."""
        return self.status == "done" and self.trials_to_target is not None


def trials_to_target(mse: Sequence[float], target: float = TARGET) -> int | None:
    """The first trial k (1-based) with mse[k-1] <= target x mse[0]; None if none."""
    if not mse:
        return None
    bound = target * mse[0]
    return next((k for k, value in enumerate(mse, start=1) if value <= bound), None)


def worst_case(scores: Sequence[Score]) -> Score:
    """A point's score over its conditions: the least advanced status, and each metric's worst
    (largest; trials_to_target None if any condition never reached the target)."""
    status = min((s.status for s in scores), key=lambda s: _ORDER[s])
    error = next((s.error for s in scores if s.error), None)
    if status != "done":
        return Score(status=status, error=error, slowest_mode=_max([s.slowest_mode for s in scores]))
    reached = [s.trials_to_target for s in scores]
    worst = scores[max(range(len(scores)), key=lambda i: _key(scores[i].final_mse))]
    return replace(
        worst,
        mean_effort=_max([s.mean_effort for s in scores]),
        trials_to_target=None if None in reached else max(r for r in reached if r is not None),
        slowest_mode=_max([s.slowest_mode for s in scores]),
    )


def _max(values: Sequence[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return max(known, key=_key) if known else None


def _key(value: float | None) -> float:
    """NaN and None sort as the worst value."""
    return math.inf if value is None or math.isnan(value) else value


def best(
    scores: Sequence[Score], *, objective: Objective = "final_mse", budget: Mapping[str, float] | None = None
) -> int | None:
    """The index of the best point: done, stable, not diverged, within `budget` (each metric at most its
    bound), lowest `objective` (ties: lowest final MSE, then the first). None if no point qualifies."""
    budget = budget or {}
    eligible = [
        i
        for i, s in enumerate(scores)
        if s.status == "done"
        and s.stable is not False
        and not s.diverged
        and (objective != "trials_to_target" or s.trials_to_target is not None)
        and all(_key(getattr(s, metric)) <= bound for metric, bound in budget.items())
    ]
    if not eligible:
        return None
    return min(eligible, key=lambda i: (_key(getattr(scores[i], objective)), _key(scores[i].final_mse), i))


def check_budget(budget: Mapping[Metric, float]) -> None:
    """StudyError naming `budget.<metric>` for a bound below the least the metric can be: no run could meet it."""
    for metric, bound in budget.items():
        floor, why = FLOORS[metric]
        if bound < floor:
            message = f"{metric} is never below {floor:g} ({why}): a budget of {bound:g} leaves no point within it"
            raise StudyError(("budget", metric), message)
