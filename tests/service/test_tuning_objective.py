"""What a tuning's sampler is told of an evaluation (`studies.objective.verdict`): the value minimised and the
constraints, from the scores of its runs; and the sampler asked from the stored points (`studies.tpe`) asks
what one Optuna study asked and told as it goes would."""

from __future__ import annotations

import math

import optuna
import pytest
from optuna.distributions import CategoricalDistribution, FloatDistribution
from optuna.trial import TrialState

from ilcrc.service.studies import tpe
from ilcrc.service.studies.objective import CEILING, Verdict, verdict
from ilcrc.service.studies.scores import Score

NOMINAL = Score("done", final_mse=1e-9, first_mse=1e-3, mean_effort=2.0, trials_to_target=40, slowest_mode=0.99)
LAB = Score("done", final_mse=1e-8, first_mse=2e-3, mean_effort=3.0, trials_to_target=60, slowest_mode=0.995)


def _outcome(scores, objective="final_mse", scored_on=None, budget=None):
    return verdict(scores, objective=objective, scored_on=scored_on, budget=budget or {}, trials=200)


def test_the_value_is_log10_of_the_worst_final_mse_or_of_the_condition_scored_on():
    assert _outcome([NOMINAL, LAB]).value == pytest.approx(-8.0)
    assert _outcome([NOMINAL, LAB], scored_on=0).value == pytest.approx(-9.0)
    assert _outcome([NOMINAL, LAB]).feasible is True


def test_a_weighted_sum_adds_effort_and_trials_to_log10_of_the_final_mse():
    told = _outcome([NOMINAL, LAB], {"final_mse": 1.0, "mean_effort": 0.5, "trials_to_target": 0.01})
    assert told.value == pytest.approx(-8.0 + 0.5 * 3.0 + 0.01 * 60)
    assert _outcome([NOMINAL], "trials_to_target").value == 40


def test_a_budget_beyond_its_bound_an_unstable_design_or_a_divergent_run_is_infeasible():
    assert _outcome([NOMINAL, LAB], budget={"mean_effort": 2.5}).feasible is False
    assert _outcome([NOMINAL, LAB], budget={"mean_effort": 3.0}).feasible is True
    unstable = Score("done", final_mse=1e-9, first_mse=1e-3, mean_effort=1.0, slowest_mode=1.01)
    assert _outcome([unstable]).feasible is False
    grown = Score("done", final_mse=1e-2, first_mse=1e-3, mean_effort=1.0, slowest_mode=0.9)
    told = _outcome([grown])
    assert told.feasible is False and told.value == pytest.approx(-2.0) and told.constraints[1] == pytest.approx(1.0)


def test_a_target_never_reached_counts_as_one_more_trial_than_the_run_has_and_breaks_a_constraint():
    never = Score("done", final_mse=1e-4, first_mse=1e-3, mean_effort=1.0, slowest_mode=0.9)
    told = _outcome([never], "trials_to_target")
    assert told.value == 201 and told.feasible is False


def test_a_non_finite_mse_is_a_finite_penalty_and_infeasible():
    blown = Score("done", final_mse=math.inf, first_mse=1e-3, mean_effort=math.nan, slowest_mode=0.9)
    told = _outcome([blown])
    assert told.value == CEILING and told.feasible is False and all(math.isfinite(c) for c in told.constraints)


def test_a_run_not_done_fails_the_evaluation_with_its_reason():
    failed = Score("failed", error="weights.q1: cannot be designed (no stabilising Riccati solution)")
    told = _outcome([NOMINAL, failed])
    assert told.value is None and told.feasible is None and told.error == failed.error
    assert _outcome([NOMINAL, Score("cancelled")]).error == "a run of this evaluation was cancelled"


SPACE = {"weights.q1": FloatDistribution(0.1, 1000, log=True), "weights.q2": CategoricalDistribution([0.01, 1.0, 3.0])}


def _judge(params: dict) -> Verdict:
    """A made-up verdict: q1 above 900 fails, above 300 is infeasible (by how much: TPE ranks those)."""
    q1 = params["weights.q1"]
    if q1 > 900:
        return Verdict(None, (), "failed")
    return Verdict(math.log10(q1) * (1 + params["weights.q2"]), (q1 - 300.0, -1.0), None)


def _one_study(evaluations: int, parallel: int, seed: int) -> list[dict]:
    """The reference: one Optuna study asked `parallel` points ahead and told each verdict as it comes."""
    study = optuna.create_study(
        sampler=optuna.samplers.TPESampler(seed=seed, n_startup_trials=4, constant_liar=parallel > 1)
    )
    open_, asked = [], []
    while len(asked) < evaluations:
        while len(open_) < parallel and len(asked) + len(open_) < evaluations:
            open_.append(study.ask(SPACE))
        trial = open_.pop(0)
        told = _judge(trial.params)
        if told.error is not None:
            study.tell(trial, state=TrialState.FAIL)
        else:
            for i, value in enumerate(told.constraints):
                trial.set_constraint(str(i), value)
            study.tell(trial, told.value)
        asked.append(trial.params)
    return asked


def _from_points(evaluations: int, parallel: int, seed: int) -> list[dict]:
    """The service's way: every ask builds a new in-memory study from the points (open ones RUNNING)."""
    sampler = tpe.sampler(seed=seed, startup=4, constant_liar=parallel > 1)
    points: list[tpe.Told] = []
    while len(points) < evaluations or any(p.verdict is None for p in points):
        while sum(p.verdict is None for p in points) < parallel and len(points) < evaluations:
            points.append(tpe.Told(tpe.ask(sampler, SPACE, points), None))
        first_open = next(i for i, p in enumerate(points) if p.verdict is None)
        points[first_open] = tpe.Told(points[first_open].params, _judge(points[first_open].params))
    return [p.params for p in points]


@pytest.mark.parametrize("parallel", [1, 3])
def test_asking_from_the_stored_points_asks_what_one_optuna_study_told_as_it_goes_would(parallel):
    """Failed and infeasible points included, one open point or three (TPE's constant liar)."""
    assert _from_points(24, parallel, seed=5) == _one_study(24, parallel, seed=5)
