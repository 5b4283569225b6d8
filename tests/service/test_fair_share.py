"""Fair sharing of the workers between studies and single runs (`studies.driver`, `jobs.pool`): in process on
a real SQLite file and a real PostgreSQL database with the scripted executor (the test sees what is submitted,
in which order and with which priority), and the real process pool's queue.

- a run a user posts goes to the executor before every study run still queued, and the pool starts it next;
- studies share their slots round-robin, a new study getting the next free one;
- however many studies run, a single POST /api/runs is not a 429 while single runs have room: the studies
  leave a reserve of the active-run limit."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from ilcrc.service.jobs import JobEvent, JobStarted, Priority, ProcessPool
from ilcrc.service.studies.driver import SLOTS_PER_WORKER, reserve_for
from tests.service import test_api_logic as in_process
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.studies import submit, until

pytestmark = pytest.mark.sqlite_file  # runs on both databases by itself

BASE = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}

client = in_process.client  # the fixtures: an app (one worker) on a fresh SQLite file and a PostgreSQL database
executor = in_process.executor
_client = in_process._client


def _sweep(client, points: int, name: str) -> dict:
    body = {"spec": BASE, "grid": {"weights.q1": {"log": [0.1, 1000], "points": points}}, "name": name}
    return submit(client, "/api/sweeps", body)


def _study_of(client, run_id: int) -> str:
    """The study tag of a run (`sweep-3`)."""
    return next(t for t in client.get(f"/api/runs/{run_id}").json()["tags"] if t.startswith("sweep-"))


def _finish(executor: ScriptedExecutor, run_id: int) -> None:
    executor.report(JobStarted(run_id))
    executor.finish(run_id)


def test_seven_sweeps_of_100_points_never_make_a_single_post_a_429(client, executor):
    for k in range(7):
        _sweep(client, 100, f"sweep {k}")
    until(lambda: len(executor.submitted) == SLOTS_PER_WORKER)  # one worker: two study runs at a time
    time.sleep(0.3)
    assert len(executor.submitted) == SLOTS_PER_WORKER
    response = client.post("/api/runs", json={"spec": BASE})
    assert response.status_code == 202, response.text


def test_with_slots_beyond_the_limit_the_studies_leave_its_reserve_to_single_runs(tmp_path: Path, executor):
    limit, workers = 100, 64  # 128 slots: more than the 100 active runs the service allows
    with _client(tmp_path / "a.db", executor, workers=workers, max_active_runs=limit) as c:
        for k in range(7):
            _sweep(c, 100, f"sweep {k}")
        studies = limit - reserve_for(limit)
        until(lambda: len(executor.submitted) == studies)
        time.sleep(0.3)
        assert len(executor.submitted) == studies == 90
        for _ in range(reserve_for(limit)):
            assert c.post("/api/runs", json={"spec": BASE}).status_code == 202
        refused = c.post("/api/runs", json={"spec": BASE})
        assert refused.status_code == 429 and "100 runs are queued or running" in refused.json()["detail"]


def test_a_users_run_goes_before_every_queued_study_run(tmp_path: Path):
    first = ScriptedExecutor()
    with _client(tmp_path / "a.db", first) as c:
        _sweep(c, 10, "long sweep")
        until(lambda: len(first.submitted) == SLOTS_PER_WORKER)
        single = c.post("/api/runs", json={"spec": BASE}).json()["id"]
        studied = [run_id for run_id, _ in first.submitted if run_id != single]
        assert first.priorities[single] == Priority.interactive
        assert {first.priorities[run_id] for run_id in studied} == {Priority.study}
    again = ScriptedExecutor()  # a restart submits the queued runs again, each with its priority
    with _client(tmp_path / "a.db", again) as c:
        until(lambda: len(again.submitted) == 1 + SLOTS_PER_WORKER)
        assert again.priorities == first.priorities


def test_the_studies_slots_go_round_robin_and_a_new_study_gets_the_next_free_one(tmp_path: Path, executor):
    with _client(tmp_path / "a.db", executor, max_active_runs=3) as c:  # studies: at most 3 - 1 active runs
        singles = [c.post("/api/runs", json={"spec": BASE}).json()["id"] for _ in range(2)]
        a, b = _sweep(c, 10, "a"), _sweep(c, 10, "b")  # no room for them yet: both wait
        time.sleep(0.3)
        assert [run_id for run_id, _ in executor.submitted] == singles
        for run_id in singles:
            _finish(executor, run_id)
        until(lambda: len(executor.submitted) == 4)
        active = [run_id for run_id, _ in executor.submitted[2:]]
        order = [_study_of(c, run_id) for run_id in active]
        assert order == [f"sweep-{a['id']}", f"sweep-{b['id']}"]  # one each, not both to the older one
        for _ in range(4):  # the oldest run ends; its slot goes to the study after the one served last
            _finish(executor, active.pop(0))
            submitted = len(executor.submitted)
            until(lambda n=submitted: len(executor.submitted) == n + 1)
            active.append(executor.submitted[-1][0])
            order.append(_study_of(c, active[-1]))
        assert order == [f"sweep-{s}" for s in (a["id"], b["id"])] * 3
        new = _sweep(c, 10, "c")
        time.sleep(0.3)
        assert len(executor.submitted) == 8  # no free slot yet: the new study waits for one
        _finish(executor, active.pop(0))
        until(lambda: len(executor.submitted) == 9)
        assert _study_of(c, executor.submitted[-1][0]) == f"sweep-{new['id']}"


SMALL = {**BASE, "trials": 2}
LONG = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 1000}


@pytest.mark.slow
def test_the_pool_starts_a_users_run_before_the_study_runs_queued_before_it(tmp_path: Path):
    """The real pool, one worker: while it runs a long job, three study jobs then a user's are queued; the
    user's starts next."""
    started: list[int] = []
    ended = threading.Event()

    def on_event(event: JobEvent) -> None:
        if isinstance(event, JobStarted):
            started.append(event.run_id)
            if len(started) == 5:
                ended.set()

    pool = ProcessPool(1, solutions_dir=tmp_path / "solutions")
    pool.start(on_event)
    try:
        pool.submit(1, LONG, priority=Priority.study)
        until(lambda: started == [1])
        for run_id in (2, 3, 4):
            pool.submit(run_id, {**SMALL, "trials": run_id}, priority=Priority.study)
        pool.submit(5, SMALL, priority=Priority.interactive)
        assert ended.wait(60), f"started so far: {started}"
        assert started == [1, 5, 2, 3, 4]
    finally:
        pool.shutdown()
