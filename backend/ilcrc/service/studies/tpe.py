"""A tuning's sampler: Optuna's TPE, seeded, asked for one point at a time from the points told so far.

No Optuna storage is kept. The service's database holds every point of a study (its params and, once its
runs have ended, the verdict it was told: state, value, constraints), and each `ask` builds an Optuna study
in memory from those points (`optuna.trial.create_trial`, `Study.add_trial`: a told point is a COMPLETE
trial with its value and constraints, a failed one a FAIL trial, an open one a RUNNING trial, which TPE's
`constant_liar` keeps new points away from) and asks it. The sampler object lives as long as the study is
driven in one process, so its random state goes on from one ask to the next: with the same verdicts in the
same order, the asks are exactly those of one Optuna study asked and told as it goes (tests/service/
test_tuning_objective.py and test_api_tunings.py check it). A service that starts again (after a stop, a
crash or a restore from a backup) builds a new sampler, seeded with `seed_of(seed, asked)`: the points it
already has are not drawn again, and a study that was never interrupted draws exactly `seed`'s sequence.
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution
from optuna.trial import TrialState, create_trial

from .objective import Verdict
from .space import TuningRange, TuningValues

__all__ = ["Told", "ask", "distributions", "sampler", "seed_of", "study_name"]

optuna.logging.set_verbosity(optuna.logging.WARNING)


@dataclass(frozen=True)
class Told:
    """A point as the sampler sees it: its params, and its verdict (None while its runs are open)."""

    params: dict[str, Any]
    verdict: Verdict | None


def study_name() -> str:
    """A new name for a tuning's Optuna study (`GET /api/tunings/{id}`'s `study`)."""
    return f"ilcrc-tuning-{uuid.uuid4().hex}"


def seed_of(seed: int, asked: int) -> int:
    """The sampler's seed once `asked` points exist: `seed` itself for none."""
    return (seed + 1_000_003 * asked) % 2**32


def sampler(*, seed: int, startup: int, constant_liar: bool) -> optuna.samplers.TPESampler:
    """TPE seeded with `seed`, `startup` random points first; `constant_liar` with several points open."""
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup, constant_liar=constant_liar)


def distributions(space: Mapping[str, TuningValues]) -> dict[str, BaseDistribution]:
    """Optuna's distribution of each field: a log range log-uniform (FloatDistribution(log=True)), a
    linear range uniform; with `points`, or a list, one of those values (categorical)."""
    out: dict[str, BaseDistribution] = {}
    for path, values in space.items():
        if isinstance(values, TuningRange) and values.points is None:
            lo, hi = values.ends()
            out[path] = FloatDistribution(lo, hi, log=values.log is not None)
        else:
            choices = values.values() if isinstance(values, TuningRange) else values
            out[path] = CategoricalDistribution(list(dict.fromkeys(choices)))
    return out


def ask(
    tpe: optuna.samplers.TPESampler, space: Mapping[str, BaseDistribution], points: Sequence[Told]
) -> dict[str, Any]:
    """The next point's params, `tpe` having seen `points` (in order) as trials of one study."""
    study = optuna.create_study(sampler=tpe)
    for point in points:
        study.add_trial(_trial(point, space))
    trial = study.ask(dict(space))
    return {path: trial.params[path] for path in space}


def _trial(point: Told, space: Mapping[str, BaseDistribution]) -> optuna.trial.FrozenTrial:
    params = {path: point.params[path] for path in space}
    told = point.verdict
    if told is None:
        return create_trial(state=TrialState.RUNNING, params=params, distributions=dict(space))
    if told.error is not None or told.value is None:
        return create_trial(state=TrialState.FAIL, params=params, distributions=dict(space))
    constraints = {str(i): value for i, value in enumerate(told.constraints)}
    return create_trial(value=told.value, params=params, distributions=dict(space), constraints=constraints)
