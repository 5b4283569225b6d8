"""GET /api/runs/{id}/analysis against a real service and its database (SQLite, or PostgreSQL in the second
pass): the design analysis of the run's spec, the same report as POST /api/designs, computed once and
stored in `run_analyses` for a request that could change the store otherwise (the dashboard's and the
client's, which send X-Requested-With); a cross-site page's GET is answered and changes nothing."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np
import pytest
from sqlalchemy import create_engine, text

from tests.support.api import CLIENT_HEADERS, DEFAULT_SPEC, wait_status
from tests.support.live_server import LiveService

pytestmark = pytest.mark.store  # the run's stored analysis

QUICK_SPEC = {**DEFAULT_SPEC, "trials": 2, "axes": {"x": {}}}


def _stored(service: LiveService, run_id: int) -> list[tuple[int, str]]:
    engine = create_engine(service.database_url)
    try:
        with engine.connect() as db:
            query = text("SELECT run_id, engine_version FROM run_analyses WHERE run_id = :run_id")
            return [tuple(row) for row in db.execute(query, {"run_id": run_id})]
    finally:
        engine.dispose()


def _leaves(report: object) -> list[object]:
    """Every number, string and flag of a report, in order."""
    if isinstance(report, dict):
        return [leaf for key in sorted(report) for leaf in [key, *_leaves(report[key])]]
    if isinstance(report, list):
        return [leaf for item in report for leaf in _leaves(item)]
    return [report]


def _same_report(a: dict, b: dict) -> None:
    left, right = _leaves(a), _leaves(b)
    assert len(left) == len(right)
    numbers = [(x, y) for x, y in zip(left, right, strict=True) if isinstance(x, float)]
    assert [x for x in left if not isinstance(x, float)] == [y for y in right if not isinstance(y, float)]
    np.testing.assert_allclose([x for x, _ in numbers], [y for _, y in numbers], rtol=0, atol=1e-10)


@pytest.fixture(scope="module")
def finished(service: LiveService) -> int:
    created = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK_SPEC}, timeout=30)
    assert created.status_code == 202, created.text
    run_id = created.json()["id"]
    assert wait_status(service.url, run_id, {"done", "failed"})["status"] == "done"
    return run_id


def test_the_analysis_of_a_run_is_its_specs_design_report_and_is_stored(service: LiveService, finished: int):
    assert _stored(service, finished) == []
    first = httpx.get(f"{service.url}/api/runs/{finished}/analysis", headers=CLIENT_HEADERS, timeout=300)
    assert first.status_code == 200, first.text
    (row,) = _stored(service, finished)
    assert row[0] == finished
    design = httpx.post(f"{service.url}/api/designs", json={"spec": QUICK_SPEC}, timeout=300)
    assert design.status_code == 200, design.text
    _same_report(first.json(), design.json())
    again = httpx.get(f"{service.url}/api/runs/{finished}/analysis", timeout=30)
    assert again.status_code == 200 and again.json() == first.json()
    assert list(first.json()["axes"]) == ["x"] and "lifted" in first.json()["axes"]["x"]


def test_requests_that_arrive_together_share_one_computation(service: LiveService):
    created = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK_SPEC, "name": "together"}, timeout=30)
    run_id = created.json()["id"]
    with ThreadPoolExecutor(3) as pool:
        answers = list(
            pool.map(
                lambda _i: httpx.get(f"{service.url}/api/runs/{run_id}/analysis", headers=CLIENT_HEADERS, timeout=300),
                range(3),
            )
        )
    assert [a.status_code for a in answers] == [200, 200, 200], [a.text[:200] for a in answers]
    assert answers[0].json() == answers[1].json() == answers[2].json()
    assert len(_stored(service, run_id)) == 1


def test_a_deleted_run_takes_its_analysis_with_it(service: LiveService):
    created = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK_SPEC}, timeout=30)
    run_id = created.json()["id"]
    wait_status(service.url, run_id, {"done", "failed"})
    analysis = httpx.get(f"{service.url}/api/runs/{run_id}/analysis", headers=CLIENT_HEADERS, timeout=300)
    assert analysis.status_code == 200 and _stored(service, run_id)
    assert httpx.delete(f"{service.url}/api/runs/{run_id}", headers=CLIENT_HEADERS, timeout=30).status_code == 204
    assert _stored(service, run_id) == []
    missing = httpx.get(f"{service.url}/api/runs/{run_id}/analysis", timeout=30)
    assert missing.status_code == 404 and str(run_id) in missing.json()["detail"]


@pytest.mark.parametrize(
    "headers",
    [{}, {"Origin": "http://evil.example", "X-Requested-With": "ilcrc"}, {"Sec-Fetch-Site": "cross-site"}],
    ids=["no-csrf-header", "foreign-origin", "cross-site-img"],
)
def test_a_get_that_could_not_mutate_is_answered_and_stores_nothing(service: LiveService, finished: int, headers):
    """What a page on another site can make a browser send (an <img> GET, a fetch without custom headers) or
    a foreign Origin: the same report, not kept."""
    stored = httpx.get(f"{service.url}/api/runs/{finished}/analysis", headers=CLIENT_HEADERS, timeout=300).json()
    created = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK_SPEC, "name": "cross-site"}, timeout=30)
    run_id = created.json()["id"]
    answer = httpx.get(f"{service.url}/api/runs/{run_id}/analysis", headers=headers, timeout=300)
    assert answer.status_code == 200, answer.text
    _same_report(answer.json(), stored)
    assert _stored(service, run_id) == [], f"a GET with {headers} stored the analysis"
