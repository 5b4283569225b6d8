"""Tunings in process: `TestClient(create_app(...))` on a real SQLite file and a real PostgreSQL database,
with the scripted executor standing in for the workers, so that the test decides when each evaluation's
runs end or fail (`studies.tuner`, `routes/tunings.py`), and Optuna's real study read back from where
docs/api.md says it is."""

from __future__ import annotations

import math
import time
from pathlib import Path

import optuna
import pytest
from alembic.script import ScriptDirectory
from sqlalchemy import create_engine, text

from ilcrc.service.db import alembic_config
from ilcrc.service.jobs import JobStarted
from ilcrc.service.settings import Settings
from ilcrc.service.studies.optuna_storage import SCHEMA, optuna_storage
from ilcrc.service.studies.tuner import tuning_tag
from tests.service import test_api_logic as in_process
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.studies import run_submitted, submit, until

pytestmark = [pytest.mark.store, pytest.mark.sqlite_file]  # runs on both databases by itself

BASE = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}
LAB = {"true_plant": {"gain": 1.3}}
TUNING = {
    "spec": BASE,
    "space": {"weights.q1": {"log": [0.1, 1000]}, "weights.q2": [0.01, 1]},
    "conditions": [{}, LAB],
    "evaluations": 5,
    "startup": 3,
    "seed": 7,
    "name": "q1 x q2",
    "tags": ["study"],
}

client = in_process.client  # the fixtures: an app on a fresh SQLite file and on a fresh PostgreSQL database
executor = in_process.executor
_client = in_process._client


def _tuning(client, body=TUNING) -> dict:
    return submit(client, "/api/tunings", body)


def _finish_all(client, executor: ScriptedExecutor, tuning_id: int, fail: dict[int, str] | None = None) -> dict:
    """Run every run the tuning submits (failing the n-th submitted ones in `fail`) until it is done."""
    done: set[int] = set()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        submitted = list(executor.submitted)
        by_id = {run_id: fail[index] for index, (run_id, _spec) in enumerate(submitted) if fail and index in fail}
        run_submitted(executor, done, by_id)
        view = client.get(f"/api/tunings/{tuning_id}").json()
        if view["status"] != "running":
            return view
        time.sleep(0.05)
    raise AssertionError("the tuning did not finish")


def _study(client, tuning_id: int) -> optuna.Study:
    """The tuning's Optuna study, loaded afresh by its name from the storage beside the service's database."""
    name = client.get(f"/api/tunings/{tuning_id}").json()["study"]
    return optuna.load_study(study_name=name, storage=optuna_storage(client.app.state.settings.database_url))


def test_a_tuning_evaluates_each_point_under_every_condition_and_tells_optuna_the_worst_case(client, executor):
    tuning = _tuning(client)
    assert tuning["progress"] == {"done": 0, "total": 5} and tuning["status"] == "running"
    assert tuning["parallel"] == 1  # one worker, two runs per evaluation
    until(lambda: len(executor.submitted) == 2)
    time.sleep(0.2)
    assert len(executor.submitted) == 2  # the next evaluation waits for this one's outcome
    nominal, lab = (spec for _, spec in executor.submitted)
    assert lab["true_plant"] == {"gain": 1.3} and "true_plant" not in nominal
    assert nominal["weights"]["r"] == 1.0 and 0.1 <= nominal["weights"]["q1"] <= 1000
    view = _finish_all(client, executor, tuning["id"])
    assert view["status"] == "done" and view["progress"] == {"done": 5, "total": 5}
    assert len(executor.submitted) == 10
    for evaluation in view["evaluations"]:
        assert evaluation["state"] == "complete" and evaluation["feasible"] is True
        assert evaluation["final_mse"] == max(r["final_mse"] for r in evaluation["runs"])
        assert evaluation["value"] == pytest.approx(math.log10(evaluation["final_mse"]))
        run = client.get(f"/api/runs/{evaluation['run_ids'][0]}").json()
        assert run["spec"]["weights"]["q1"] == evaluation["params"]["weights.q1"]
        assert tuning_tag(tuning["id"]) in run["tags"] and "study" in run["tags"]
    values = [e["value"] for e in view["evaluations"]]
    assert view["best_so_far"] == [min(values[: i + 1]) for i in range(5)]
    assert view["best"]["value"] == min(values)
    trials = _study(client, tuning["id"]).trials
    assert [t.state for t in trials] == [optuna.trial.TrialState.COMPLETE] * 5
    assert [t.values[0] for t in trials] == values
    assert [t.params for t in trials] == [e["params"] for e in view["evaluations"]]
    assert client.get("/api/runs", params={"tag": tuning_tag(tuning["id"])}).json()["count"] == 10


def test_the_same_seed_draws_the_same_points(client, executor):
    first = _finish_all(client, executor, _tuning(client)["id"])
    again = _finish_all(client, executor, _tuning(client)["id"])
    other = _finish_all(client, executor, _tuning(client, {**TUNING, "seed": 8})["id"])
    params = [[e["params"] for e in view["evaluations"]] for view in (first, again, other)]
    assert params[0] == params[1] and params[0] != params[2]


def test_scored_on_one_condition_minimises_that_conditions_final_mse(client, executor):
    view = _finish_all(client, executor, _tuning(client, {**TUNING, "scored_on": 1})["id"])
    for evaluation in view["evaluations"]:
        assert evaluation["value"] == pytest.approx(math.log10(evaluation["runs"][1]["final_mse"]))


def test_a_weighted_objective_adds_effort_to_log10_of_the_final_mse(client, executor):
    body = {**TUNING, "objective": {"final_mse": 1, "mean_effort": 0.5}, "conditions": []}
    view = _finish_all(client, executor, _tuning(client, body)["id"])
    for e in view["evaluations"]:
        assert e["value"] == pytest.approx(math.log10(e["final_mse"]) + 0.5 * e["mean_effort"])


def test_a_failing_run_is_told_fail_with_its_reason_and_the_tuning_goes_on(client, executor):
    reason = "weights.q1: has 2 entries; this design needs 1 or 200"
    view = _finish_all(client, executor, _tuning(client)["id"], fail={1: reason})
    failed = view["evaluations"][0]
    assert failed["state"] == "fail" and failed["status"] == "failed" and failed["error"] == reason
    assert failed["value"] is None and failed["runs"][1]["error"] == reason
    assert view["progress"] == {"done": 5, "total": 5} and view["best"]["number"] != 0
    assert view["best_so_far"][0] is None
    states = [t.state for t in _study(client, view["id"]).trials]
    assert states[0] == optuna.trial.TrialState.FAIL and states[1:] == [optuna.trial.TrialState.COMPLETE] * 4


def test_a_budget_is_a_constraint_an_evaluation_beyond_it_is_never_best(client, executor):
    view = _finish_all(client, executor, _tuning(client, {**TUNING, "budget": {"mean_effort": 1e-12}})["id"])
    assert all(e["state"] == "complete" and e["feasible"] is False for e in view["evaluations"])
    assert view["best"] is None and view["best_so_far"] == [None] * 5
    trials = _study(client, view["id"]).trials
    assert all(t.system_attrs["constraints"][-1] > 0 for t in trials)  # what TPE saw: the budget broken


def test_parallel_evaluations_are_at_most_the_services_workers(tmp_path: Path, executor):
    with _client(tmp_path / "a.db", executor, workers=2) as c:
        tuning = _tuning(c, {**TUNING, "conditions": []})
        assert tuning["parallel"] == 2
        until(lambda: len(executor.submitted) == 2)
        time.sleep(0.2)
        assert len(executor.submitted) == 2
        view = _finish_all(c, executor, tuning["id"])
        assert view["progress"]["done"] == 5 and len({str(e["params"]) for e in view["evaluations"]}) == 5


def test_cancel_cancels_the_open_evaluation_and_asks_no_more(client, executor):
    tuning = _tuning(client)
    until(lambda: len(executor.submitted) == 2)
    executor.report(JobStarted(executor.submitted[0][0]))
    response = client.post(f"/api/tunings/{tuning['id']}/cancel")
    assert response.status_code == 200 and response.json()["status"] == "cancelled"
    view = client.get(f"/api/tunings/{tuning['id']}").json()
    (evaluation,) = view["evaluations"]
    assert evaluation["state"] == "fail" and evaluation["status"] == "cancelled"
    assert set(executor.cancelled) == {run_id for run_id, _ in executor.submitted}
    assert [t.state for t in _study(client, tuning["id"]).trials] == [optuna.trial.TrialState.FAIL]
    assert client.post(f"/api/tunings/{tuning['id']}/cancel").status_code == 409
    time.sleep(0.3)
    assert len(executor.submitted) == 2


def test_delete_removes_the_tuning_its_runs_and_its_optuna_study(client, executor):
    kept = _finish_all(client, executor, _tuning(client)["id"])
    gone = _finish_all(client, executor, _tuning(client)["id"])
    storage = optuna_storage(client.app.state.settings.database_url)
    assert len(optuna.get_all_study_summaries(storage)) == 2
    assert client.delete(f"/api/tunings/{kept['id']}", params={"keep_runs": True}).status_code == 204
    assert client.delete(f"/api/tunings/{gone['id']}").status_code == 204
    assert client.get(f"/api/tunings/{gone['id']}").status_code == 404
    assert client.get("/api/runs", params={"tag": tuning_tag(kept["id"])}).json()["count"] == 10
    assert client.get("/api/runs", params={"tag": tuning_tag(gone["id"])}).json()["count"] == 0
    assert client.get("/api/tunings").json()["count"] == 0
    assert optuna.get_all_study_summaries(storage) == []


def test_a_restarted_service_goes_on_with_its_tunings(tmp_path: Path):
    first = ScriptedExecutor()
    with _client(tmp_path / "a.db", first) as c:
        tuning = _tuning(c)
        until(lambda: len(first.submitted) == 2)
        first.report(JobStarted(first.submitted[0][0]))
        first.finish(first.submitted[0][0])
    again = ScriptedExecutor()
    with _client(tmp_path / "a.db", again) as c:
        until(lambda: len(again.submitted) == 1)  # the queued run of the open evaluation, submitted again
        assert again.submitted[0][0] == first.submitted[1][0]
        view = _finish_all(c, again, tuning["id"])
        assert view["progress"] == {"done": 5, "total": 5}
        assert [e["state"] for e in view["evaluations"]] == ["complete"] * 5
        trials = _study(c, tuning["id"]).trials
        assert [t.number for t in trials] == [0, 1, 2, 3, 4]
        assert [t.values[0] for t in trials] == [e["value"] for e in view["evaluations"]]
        assert len({str(e["params"]) for e in view["evaluations"]}) == 5  # no point drawn twice


def _our_head() -> str | None:
    """The service's newest migration: its alembic_version must still say that, not Optuna's."""
    return ScriptDirectory.from_config(alembic_config(Settings().migrations_dir)).get_current_head()


def test_on_sqlite_the_study_is_in_a_file_beside_the_services(tmp_path: Path, executor):
    with _client(tmp_path / "ilcrc.db", executor) as c:
        _finish_all(c, executor, _tuning(c)["id"])
    engine = create_engine(f"sqlite:///{tmp_path / 'ilcrc.optuna.db'}")
    with engine.connect() as conn:
        assert conn.execute(text("SELECT count(*) FROM trials")).scalar() == 5  # Optuna's trials
    engine.dispose()
    ours = create_engine(f"sqlite:///{tmp_path / 'ilcrc.db'}")
    with ours.connect() as conn:
        assert conn.execute(text("SELECT version_num FROM alembic_version")).scalar() == _our_head()
        assert "studies" not in {r[0] for r in conn.execute(text("SELECT name FROM sqlite_master"))}
    ours.dispose()


def test_on_postgresql_the_study_is_in_its_own_schema_of_the_services_database(postgres, tmp_path: Path, executor):
    url = postgres.new_database()
    with _client(url, executor) as c:
        view = _finish_all(c, executor, _tuning(c)["id"])
    engine = create_engine(url)
    with engine.connect() as conn:
        where = text("SELECT table_schema FROM information_schema.tables WHERE table_name = :name")
        assert {r[0] for r in conn.execute(where, {"name": "trials"})} == {"public", SCHEMA}
        assert {r[0] for r in conn.execute(where, {"name": "studies"})} == {SCHEMA}
        assert conn.execute(text("SELECT version_num FROM public.alembic_version")).scalar() == _our_head()
        told = conn.execute(text(f"SELECT count(*) FROM {SCHEMA}.trials WHERE state = 'COMPLETE'")).scalar()
        assert told == 5
        ours = conn.execute(text("SELECT count(DISTINCT run_id) FROM public.trials")).scalar()
        assert ours == 10 == 2 * view["progress"]["done"]  # our per-trial metrics, untouched
    engine.dispose()


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"evaluations": 201}, ["body", "evaluations"], "less than or equal to 200"),
        ({"evaluations": 200, "conditions": [{}] * 6}, ["body", "evaluations"], "more than 1000 runs"),
        ({"scored_on": 2}, ["body", "scored_on"], "there are 2 conditions"),
        ({"space": {"weights.q9": [1.0]}}, ["body", "space", "weights.q9"], "Extra inputs"),
        ({"space": {"weights.q1": {"log": [-1, 1]}}}, ["body", "space", "weights.q1"], "greater than 0"),
        ({"space": {"weights.q1": [{"a": 1}]}}, ["body", "space", "weights.q1"], ""),
        ({"space": {"weights.q1": {"log": [10, 1]}}}, ["body", "space", "weights.q1"], "lo <= hi"),
        ({"objective": {"peak": 1}}, ["body", "objective"], ""),
        ({"objective": "fastest"}, ["body", "objective"], ""),
        ({"budget": {"peak": 1.0}}, ["body", "budget", "peak", "[key]"], ""),
        ({"conditions": [{}, {"noise": {"std": -1}}]}, ["body", "conditions", 1, "noise", "std"], "greater than"),
    ],
)
def test_a_bad_tuning_is_a_422_naming_its_field(client, executor, change, loc, words):
    response = client.post("/api/tunings", json={**TUNING, **change})
    assert response.status_code == 422, response.text
    matching = [e for e in response.json()["detail"] if e["loc"][: len(loc)] == loc]
    assert matching, response.text
    assert any(words in e["msg"] for e in matching), response.text
    assert client.get("/api/tunings").json()["count"] == 0 and executor.submitted == []
