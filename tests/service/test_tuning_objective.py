"""What a tuning tells Optuna for an evaluation (`studies.objective.outcome`): the value minimised and the
constraints, from the scores of its runs."""

from __future__ import annotations

import math

import pytest

from ilcrc.service.studies.objective import CEILING, outcome
from ilcrc.service.studies.scores import Score

NOMINAL = Score("done", final_mse=1e-9, first_mse=1e-3, mean_effort=2.0, trials_to_target=40, slowest_mode=0.99)
LAB = Score("done", final_mse=1e-8, first_mse=2e-3, mean_effort=3.0, trials_to_target=60, slowest_mode=0.995)


def _outcome(scores, objective="final_mse", scored_on=None, budget=None):
    return outcome(scores, objective=objective, scored_on=scored_on, budget=budget or {}, trials=200)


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
