"""The space of a study (`studies.space`) and the scores of its runs (`studies.scores`), in process."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pydantic import TypeAdapter, ValidationError

from ilcrc.engine import VARIANTS, analyse, check_spec, run
from ilcrc.engine.defaults import LAB_CONDITIONS
from ilcrc.service.outcome import outcome_of
from ilcrc.service.schemas import SweepCreate
from ilcrc.service.studies.scores import Score, best, trials_to_target, worst_case
from ilcrc.service.studies.space import Range, Space, StudyError, apply, check_space, points

ILC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}
SPACE = TypeAdapter(Space)


def _space(raw: dict) -> dict:
    return SPACE.validate_python(raw)


def test_a_log_range_spans_its_decades_exactly_and_a_grid_is_every_combination():
    space = _space({"weights.q1": {"log": [0.1, 1000], "points": 5}, "weights.r": [0.1, 1, 10]})
    assert space["weights.q1"].values() == [0.1, 1.0, 10.0, 100.0, 1000.0]
    grid = points(space, sampling="grid", seed=0, max_points=500, field="grid")
    assert len(grid) == 15
    assert grid[:4] == [
        {"weights.q1": 0.1, "weights.r": 0.1},
        {"weights.q1": 0.1, "weights.r": 1},
        {"weights.q1": 0.1, "weights.r": 10},
        {"weights.q1": 1.0, "weights.r": 0.1},
    ]
    assert Range.model_validate({"linear": [1, 2], "points": 3}).values() == [1.0, 1.5, 2.0]


def test_random_sampling_is_seeded_and_stays_inside_each_range():
    space = _space({"weights.q1": {"log": [0.1, 1000], "points": 2}, "noise.std": [0, 1e-5]})
    a = points(space, sampling="random", seed=3, max_points=40, conditions=2, field="grid")
    assert len(a) == 20  # 40 runs over two conditions
    assert a == points(space, sampling="random", seed=3, max_points=40, conditions=2, field="grid")
    assert a != points(space, sampling="random", seed=4, max_points=40, conditions=2, field="grid")
    assert all(0.1 <= p["weights.q1"] <= 1000 and p["noise.std"] in (0, 1e-5) for p in a)
    decades = {math.floor(math.log10(p["weights.q1"])) for p in a}
    assert len(decades) >= 3  # log-uniform: every decade gets points, not only the top one


def test_the_point_cap_names_grid_and_counts_conditions():
    space = _space({"weights.q1": {"log": [0.1, 1000], "points": 9}, "weights.r": [0.1, 1, 10]})
    with pytest.raises(StudyError) as exc:
        points(space, sampling="grid", seed=0, max_points=50, conditions=2, field="grid")
    assert exc.value.loc == ("grid",)
    assert "9 x 3 values x 2 condition(s) = 54 runs" in exc.value.message


def test_a_range_needs_one_scale_and_positive_ends_for_log():
    for bad in ({"log": [0.1, 10]}, {"log": [0, 10], "points": 3}, {"log": [1, 2], "linear": [1, 2], "points": 2}):
        with pytest.raises(ValidationError):
            _space({"weights.q1": bad})


def test_apply_writes_dotted_paths_and_starts_weights_from_the_variants_defaults():
    spec = apply(ILC, {"weights.q1": 5.0, "true_plant.gain": 1.3, "axes.x.weights.r": 2.0})
    defaults = next(v.weights for v in VARIANTS if v.scheme.key == "ilc-2-current")
    assert spec["weights"] == {"q1": 5.0, "q2": defaults.q2, "r": defaults.r}
    assert spec["true_plant"] == {"gain": 1.3}
    assert spec["axes"]["x"]["weights"] == {"q1": 5.0, "q2": defaults.q2, "r": 2.0}
    assert ILC == {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}  # not changed in place
    check_spec(spec)
    with pytest.raises(StudyError) as exc:
        apply({**ILC, "trials": 20}, {"trials.x": 1}, field="grid")
    assert exc.value.loc == ("grid", "trials.x")


@pytest.mark.parametrize(
    ("space", "conditions", "loc", "words"),
    [
        ({"weights.q3": [1.0]}, [], ("grid", "weights.q3"), "Extra inputs"),
        ({"weights.q1": {"linear": [-1, 1], "points": 3}}, [], ("grid", "weights.q1"), "greater than 0"),
        ({"weights.q1": [1.0], "trials": [10, 5000]}, [], ("grid", "trials"), "less than or equal to 1000"),
        ({"weights.q1": [1.0]}, [{}, {"noise": {"std": -1}}], ("conditions", 1, "noise", "std"), "greater than"),
    ],
)
def test_check_space_names_the_field_a_bad_value_belongs_to(space, conditions, loc, words):
    with pytest.raises(StudyError) as exc:
        check_space(ILC, _space(space), conditions, field="grid")
    assert exc.value.loc == loc
    assert words in exc.value.message


def test_check_space_refuses_long_lists_before_checking_them():
    with pytest.raises(StudyError) as exc:
        check_space(
            ILC,
            _space({"weights.q1": [float(v) for v in range(1, 150)], "weights.r": list(range(1, 60))}),
            [],
            field="grid",
        )
    assert exc.value.loc == ("grid",) and "208 values listed, more than 200" in exc.value.message


def test_check_space_names_the_base_spec_when_it_is_the_spec_that_is_wrong():
    with pytest.raises(StudyError) as exc:
        check_space(
            {"scheme": {"mode": "rc", "models": 1, "error_path": "previous"}}, _space({"trials": [5]}), [], field="grid"
        )
    assert exc.value.loc[0] == "spec"


def test_trials_to_target_is_the_first_trial_three_decades_below_trial_one():
    mse = [1.0, 0.1, 0.01, 0.001, 0.0001]
    assert trials_to_target(mse) == 4
    assert trials_to_target(mse, target=0.05) == 3
    assert trials_to_target([1.0, 0.5]) is None


def _done(final, effort=1.0, ttt=10, mode=0.99, first=1.0):
    return Score("done", final_mse=final, first_mse=first, mean_effort=effort, trials_to_target=ttt, slowest_mode=mode)


def test_a_point_scores_its_worst_condition_and_failures_dominate():
    nominal, lab = _done(1e-9, effort=2.0, ttt=5), _done(1e-6, effort=1.0, ttt=None)
    worst = worst_case([nominal, lab])
    assert (worst.final_mse, worst.mean_effort, worst.trials_to_target) == (1e-6, 2.0, None)
    failed = worst_case([nominal, Score("failed", error="weights: not stabilisable")])
    assert failed.status == "failed" and failed.error == "weights: not stabilisable" and failed.final_mse is None
    assert worst_case([nominal, Score("queued")]).status == "queued"


def test_best_skips_unstable_diverged_and_over_budget_points():
    scores = [
        _done(1e-12, mode=1.2),  # unstable design
        _done(5.0, first=1.0),  # diverged
        _done(1e-10, effort=9.0),  # over the effort budget
        _done(1e-8, effort=3.0),
        _done(1e-9, effort=3.4, mode=1.0000000000000007),  # a mode on the circle, to rounding
        Score("failed", error="x"),
    ]
    assert scores[1].diverged and scores[0].stable is False and scores[4].stable
    assert best(scores) == 2
    assert best(scores, budget={"mean_effort": 3.5}) == 4
    assert best(scores, budget={"mean_effort": 0.5}) is None
    assert best([_done(1e-8, ttt=30), _done(1e-9, ttt=40)], objective="trials_to_target") == 0


def test_the_stored_slowest_mode_is_the_analysis_spectral_radius():
    spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "trials": 2, "axes": {"x": {}, "y": {}}}
    report = analyse(spec)
    expected = max(axis["spectral_radius"] for axis in report["axes"].values())
    assert outcome_of(run(spec)).summary["slowest_mode"] == pytest.approx(expected, abs=1e-12)


def test_the_choose_weights_sweeps_are_the_documented_grid_for_each_variant():
    folder = Path(__file__).resolve().parents[2] / "examples" / "sweeps" / "choose_weights"
    files = {path.stem: SweepCreate.model_validate_json(path.read_text()) for path in folder.glob("*.json")}
    assert set(files) == {v.scheme.key for v in VARIANTS}
    for variant in VARIANTS:
        body = files[variant.scheme.key]
        assert body.spec["scheme"] == variant.scheme.model_dump()
        assert body.conditions == [{}, LAB_CONDITIONS]
        check_space(body.spec, body.grid, body.conditions, field="grid")
        grid = points(
            body.grid, sampling=body.sampling, seed=body.seed, max_points=body.max_points, conditions=2, field="grid"
        )
        assert [(p["weights.q1"], p["weights.q2"]) for p in grid] == [
            (q1, q2) for q1 in (0.1, 1.0, 10.0, 100.0, 1000.0) for q2 in (0.01, 1.0)
        ]
        assert (variant.weights.q1, variant.weights.q2) in [(p["weights.q1"], p["weights.q2"]) for p in grid]
