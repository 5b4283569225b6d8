"""Tunings in process: `TestClient(create_app(...))` on a real SQLite file and a real PostgreSQL database,
with the scripted executor standing in for the workers, so that the test decides when each evaluation's
runs end or fail (`studies.driver`, `routes/tunings.py`); what the service asks is checked against one Optuna
study asked and told as it goes, and a tuning goes on from a backup of its database."""

from __future__ import annotations

import math
import sqlite3
import subprocess
import time
from pathlib import Path

import optuna
import pytest
from optuna.distributions import CategoricalDistribution, FloatDistribution
from sqlalchemy import create_engine, inspect, text

from ilcrc.service import repository as repo
from ilcrc.service.jobs import JobStarted
from ilcrc.service.studies.driver import study_tag
from tests.service import test_api_logic as in_process
from tests.support.postgres import postgres_bin
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.studies import finish_study, run_submitted, submit, until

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
DISTRIBUTIONS = {"weights.q1": FloatDistribution(0.1, 1000, log=True), "weights.q2": CategoricalDistribution([0.01, 1])}
"""TUNING's space as Optuna's distributions, written out for the reference study."""

client = in_process.client  # the fixtures: an app on a fresh SQLite file and on a fresh PostgreSQL database
executor = in_process.executor
_client = in_process._client


def _tuning(client, body=TUNING) -> dict:
    return submit(client, "/api/tunings", body)


def _finish_all(client, executor: ScriptedExecutor, tuning_id: int, fail: dict[int, str] | None = None) -> dict:
    """Run every run the tuning submits (failing the n-th submitted ones in `fail`) until it is done."""
    return finish_study(client, executor, f"/api/tunings/{tuning_id}", fail)


def tuning_tag(tuning_id: int) -> str:
    return study_tag("tuning", tuning_id)


def _constraints(client, tuning_id: int) -> list[list[float] | None]:
    """The constraints stored with each of the tuning's points (what its TPE sampler reads)."""
    with client.app.state.sessions.read() as session:
        study = repo.get_study(session, kind="tuning", number=tuning_id)
        return [point.constraints for point in repo.study_points(session, study_id=study.id)]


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
    assert all(c is not None and max(c) <= 0 for c in _constraints(client, tuning["id"]))  # every one feasible
    assert client.get("/api/runs", params={"tag": tuning_tag(tuning["id"])}).json()["count"] == 10


def test_the_points_are_those_one_optuna_study_asked_and_told_as_it_goes_would_give(client, executor):
    """No Optuna storage: each ask rebuilds the study from the stored points; the seeded sampler's asks are
    still exactly those of one study that was told each evaluation when it ended (one open at a time)."""
    view = _finish_all(client, executor, _tuning(client)["id"])
    assert view["parallel"] == 1
    sampler = optuna.samplers.TPESampler(seed=7, n_startup_trials=3)
    reference = optuna.create_study(sampler=sampler)
    for evaluation in view["evaluations"]:
        assert evaluation["feasible"] is True  # so every constraint is <= 0, as told here
        trial = reference.ask(DISTRIBUTIONS)
        assert trial.params == evaluation["params"], evaluation["number"]
        trial.set_constraint("0", -1.0)
        reference.tell(trial, evaluation["value"])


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
    assert [e["state"] for e in view["evaluations"]] == ["fail"] + ["complete"] * 4


def test_a_budget_is_a_constraint_an_evaluation_beyond_it_is_never_best(client, executor):
    view = _finish_all(client, executor, _tuning(client, {**TUNING, "budget": {"mean_effort": 1e-12}})["id"])
    assert all(e["state"] == "complete" and e["feasible"] is False for e in view["evaluations"])
    assert view["best"] is None and view["best_so_far"] == [None] * 5
    assert all(c[-1] > 0 for c in _constraints(client, view["id"]))  # what TPE reads: the budget broken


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
    assert evaluation["error"] == "cancelled with the tuning"
    assert client.post(f"/api/tunings/{tuning['id']}/cancel").status_code == 409
    time.sleep(0.3)
    assert len(executor.submitted) == 2


def test_delete_removes_the_tuning_and_its_runs(client, executor):
    kept = _finish_all(client, executor, _tuning(client)["id"])
    gone = _finish_all(client, executor, _tuning(client)["id"])
    assert client.delete(f"/api/tunings/{kept['id']}", params={"keep_runs": True}).status_code == 204
    assert client.delete(f"/api/tunings/{gone['id']}").status_code == 204
    assert client.get(f"/api/tunings/{gone['id']}").status_code == 404
    assert client.get("/api/runs", params={"tag": tuning_tag(kept["id"])}).json()["count"] == 10
    assert client.get("/api/runs", params={"tag": tuning_tag(gone["id"])}).json()["count"] == 0
    assert client.get("/api/tunings").json()["count"] == 0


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
        assert [e["number"] for e in view["evaluations"]] == [0, 1, 2, 3, 4]
        assert len({str(e["params"]) for e in view["evaluations"]}) == 5  # no point drawn twice


def test_on_sqlite_the_service_writes_no_optuna_file_beside_its_database(tmp_path: Path, executor):
    with _client(tmp_path / "ilcrc.db", executor) as c:
        _finish_all(c, executor, _tuning(c)["id"])
    assert not (tmp_path / "ilcrc.optuna.db").exists()
    engine = create_engine(f"sqlite:///{tmp_path / 'ilcrc.db'}")
    assert {"studies", "study_points", "study_runs"} <= set(inspect(engine).get_table_names())
    engine.dispose()


def test_on_postgresql_the_service_makes_no_optuna_schema(postgres, executor):
    url = postgres.new_database()
    with _client(url, executor) as c:
        _finish_all(c, executor, _tuning(c)["id"])
    engine = create_engine(url)
    with engine.connect() as conn:
        schemas = {row[0] for row in conn.execute(text("SELECT schema_name FROM information_schema.schemata"))}
    assert "ilcrc_optuna" not in schemas
    engine.dispose()


def _backup(database: Path | str, into: Path, postgres) -> Path | str:
    """A backup of the live `database` (SQLite's online backup; PostgreSQL's pg_dump): where it is."""
    if isinstance(database, Path):
        copy = into / "backup.db"
        with sqlite3.connect(database) as source, sqlite3.connect(copy) as target:
            source.backup(target)
        return copy
    dump = into / "backup.sql"
    bindir = postgres_bin()
    subprocess.run(
        [str(bindir / "pg_dump"), "--no-owner", "-f", str(dump), database.replace("+psycopg", "")], check=True
    )
    return dump


def _restore(backup: Path | str, database: Path | str, postgres) -> Path | str:
    """The backup restored where a new machine would have it: a new SQLite file in another folder (nothing
    of the old one beside it), or a new PostgreSQL database from the dump."""
    if isinstance(database, Path):
        restored = database.parent / "restored" / database.name
        restored.parent.mkdir()
        Path(backup).rename(restored)
        return restored
    url = postgres.new_database()
    psql = postgres_bin() / "psql"
    subprocess.run(
        [str(psql), "-q", "-v", "ON_ERROR_STOP=1", "-f", str(backup), url.replace("+psycopg", "")],
        check=True,
        capture_output=True,
    )
    return url


@pytest.mark.parametrize("backend", ["sqlite", "postgresql"])
def test_a_tuning_restored_from_a_backup_taken_while_it_ran_goes_on_and_cancels_cleanly(backend, tmp_path, request):
    """The backup holds the tuning whole (no second store): restored, the service goes on from the point the
    backup saw, finishes it, and a cancel of a restored tuning answers 200."""
    postgres = request.getfixturevalue("postgres") if backend == "postgresql" else None
    database: Path | str = tmp_path / "ilcrc.db" if postgres is None else postgres.new_database()
    body = {**TUNING, "evaluations": 6}
    first = ScriptedExecutor()
    with _client(database, first) as c:
        tuning = _tuning(c, body)
        other = _tuning(c, body)
        done: set[int] = set()
        until(
            lambda: run_submitted(first, done) or c.get(f"/api/tunings/{tuning['id']}").json()["progress"]["done"] >= 2
        )
        backup = _backup(database, tmp_path, postgres)
        seen = c.get(f"/api/tunings/{tuning['id']}").json()
        _finish_all(c, first, tuning["id"])  # it goes on after the backup (and the restore takes it back)
    restored = _restore(backup, database, postgres)
    again = ScriptedExecutor()
    with _client(restored, again) as c:
        view = c.get(f"/api/tunings/{tuning['id']}").json()
        assert view["status"] == "running" and 2 <= view["progress"]["done"] <= seen["progress"]["done"]
        cancelled = c.post(f"/api/tunings/{other['id']}/cancel")  # restored with its evaluation open
        assert cancelled.status_code == 200, cancelled.text
        assert cancelled.json()["status"] == "cancelled"
        finished = _finish_all(c, again, tuning["id"])
        assert finished["status"] == "done" and finished["progress"] == {"done": 6, "total": 6}
        assert [e["number"] for e in finished["evaluations"]] == list(range(6))
        assert {e["state"] for e in finished["evaluations"]} <= {"complete", "fail"}
        assert len({str(e["params"]) for e in finished["evaluations"]}) == 6  # no point drawn twice
        assert c.post(f"/api/tunings/{other['id']}/cancel").status_code == 409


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
        ({"budget": {"mean_effort": -1}}, ["body", "budget", "mean_effort"], "never below 0 (a mean of u^2)"),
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
