"""The active-run limit holds under concurrent submissions: 150 POST /api/runs at once, of runs far too long to
end meanwhile, against a real `ilcrc serve` on a real PostgreSQL, accept exactly `max_active_runs` (under READ
COMMITTED the count and the insert were two steps, and 107 of 150 got in; `repository.room_for_runs` now takes
a lock first)."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import live_service

pytestmark = pytest.mark.slow  # left out of --quick: 150 concurrent POSTs on PostgreSQL

LIMIT = 100
POSTS = 150
NEVER_ENDING = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "trials": 1000,
    "axes": {"x": {"plant": {"zeros": [], "poles": [-20.0], "gain": 20.0, "dt": 0.001}}},
}
"""At 1 kHz the pick-and-place cycle has N = 2000 samples: a design of seconds and 1000 long trials, so that no
run ends (and frees room) while the POSTs arrive."""


def test_150_concurrent_posts_accept_exactly_the_limit_on_postgresql(postgres, tmp_path: Path):
    env = {"ILCRC_MAX_ACTIVE_RUNS": str(LIMIT)}
    with live_service(tmp_path, workers=1, database_url=postgres.new_database(), env=env) as svc:
        start = threading.Barrier(POSTS)

        def post(_: int) -> int:
            with httpx.Client(base_url=f"{svc.url}/api", timeout=120, headers=CLIENT_HEADERS) as api:
                start.wait()
                return api.post("/runs", json={"spec": NEVER_ENDING}).status_code

        with ThreadPoolExecutor(POSTS) as pool:
            statuses = list(pool.map(post, range(POSTS)))
        assert set(statuses) <= {202, 429}, statuses
        assert statuses.count(202) == LIMIT, f"{statuses.count(202)} accepted against a limit of {LIMIT}"
        runs = httpx.get(f"{svc.url}/api/runs", params={"limit": 500}, timeout=30).json()
        assert runs["count"] == LIMIT and {r["status"] for r in runs["data"]} <= {"queued", "running"}
