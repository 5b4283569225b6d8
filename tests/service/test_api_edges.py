"""The REST API at the edges of the input space (issue 27), in process: `TestClient(create_app(...))` on a real
SQLite file with its real design and preview pools (worker processes), and a hypothesis search of the engine's
edge specs (`tests/engine/edge_cases.py`: unstable, non-minimum-phase plants, poles and zeros on the unit circle,
relative degree 0 to 3, 2 x 2 plants, weights from 1e-12 to 1e12, every scheme and family). POST /api/designs and
POST /api/designs/preview answer 200 or a 422 whose detail names the spec's field and the reason, never a 500;
POST /api/runs accepts (202) or refuses (422) at once. EXAMPLES examples, each within DEADLINE."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, event, given, note, settings

from ilcrc.engine import RunSpec
from ilcrc.service.app import create_app
from tests.engine.edge_cases import baseline_specs, paper_specs
from tests.support.api import in_process_settings
from tests.support.scripted_executor import ScriptedExecutor

pytestmark = pytest.mark.sqlite_file  # the engine's edges through the API, not the store's: one pass is enough

EXAMPLES = 15
DEADLINE = 60_000
"""Milliseconds an example may take: three analyses in worker processes (most take well under a second)."""


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    """One app for the whole search (its pools start once); runs go to a scripted executor and never execute."""
    folder = tmp_path_factory.mktemp("edges")
    app = create_app(in_process_settings(folder), executor=ScriptedExecutor())
    with TestClient(app, base_url="http://testserver", headers={"X-Requested-With": "ilcrc"}) as c:
        yield c


def _answered_or_named(response: httpx.Response, what: str) -> None:
    """200 (202 for a run), or a 422 whose every error is located in the spec's fields with a message."""
    assert response.status_code in (200, 202, 422), f"{what}: {response.status_code} {response.text[:500]}"
    if response.status_code == 422:
        for error in response.json()["detail"]:
            assert error["loc"][:2] == ["body", "spec"] and error["msg"], (what, error)
            assert len(error["loc"]) == 2 or error["loc"][2] in RunSpec.model_fields, (what, error)
        event(f"{what}: 422 under {response.json()['detail'][0]['loc'][2:3]}")
    else:
        event(f"{what}: {response.status_code}")


@settings(
    max_examples=EXAMPLES,
    deadline=DEADLINE,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
)
@given(paper=paper_specs(), classical=baseline_specs())
def test_the_api_answers_every_edge_spec_or_names_the_field_never_500(
    client: TestClient, paper: dict, classical: dict
) -> None:
    """A paper variant through designs, preview and runs; a classical family through designs and runs."""
    note(repr(paper))
    note(repr(classical))
    for spec in (paper, classical):
        _answered_or_named(client.post("/api/designs", json={"spec": spec}), "designs")
        _answered_or_named(client.post("/api/runs", json={"spec": spec}), "runs")
    _answered_or_named(client.post("/api/designs/preview", json={"spec": paper}), "preview")


def test_the_reproductions_of_issue_27_are_422_naming_their_field(client: TestClient) -> None:
    """norm-optimal on 1/(z - 1.2) at N = 200 (numpy's LinAlgError, a 500, before) and RC with q2 = 1e12."""
    unstable = {"scheme": {"family": "norm-optimal"}, "plant": {"num": [1.0], "den": [1.0, -1.2], "dt": 0.01}}
    ratio = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "axes": {"x": {}}}
    ratio["weights"] = {"q1": 1.0, "q2": 1e12, "r": 1.0}
    for spec, loc in ((unstable, ["body", "spec", "plant"]), (ratio, ["body", "spec", "weights", "q1"])):
        response = client.post("/api/designs", json={"spec": spec})
        assert response.status_code == 422, response.text
        assert response.json()["detail"][0]["loc"] == loc
