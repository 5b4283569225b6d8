"""The runs list at a lab's scale, in process on a real SQLite file and a real PostgreSQL database: the server
searches, filters, sorts and pages the runs (`GET /api/runs`), resolves any list of ids however old, lists every
tag and condition (`/api/runs/facets`) and answers a preset's newest complete set (`/api/runs/newest`).

The runs are made through the API (a sweep through `POST /api/sweeps`), finished by the scripted executor with
the engine's real results; the oracle is what the test made, filtered and sorted here in Python."""

from __future__ import annotations

import math

import pytest

from tests.service import test_api_logic as in_process
from tests.support.studies import run_submitted, submit, until

pytestmark = pytest.mark.sqlite_file  # runs on both databases by itself

client = in_process.client  # the fixtures: an app on a fresh SQLite file and on a fresh PostgreSQL database
executor = in_process.executor

ILC = {"mode": "ilc", "models": 1, "error_path": "current"}
RC = {"mode": "rc", "models": 1, "error_path": "current"}
LAB = {"true_plant": {"gain": 1.3}, "noise": {"std": 1e-5, "seed": 1}}


def _post(client, name: str, *, scheme: dict = ILC, tags: tuple[str, ...] = (), notes: str = "", **spec) -> int:
    body = {"spec": {"scheme": scheme, "trials": 3, "axes": {"x": {}}, **spec}, "name": name, "tags": list(tags)}
    response = client.post("/api/runs", json={**body, "notes": notes})
    assert response.status_code == 202, response.text
    return response.json()["id"]


@pytest.fixture
def lab(client, executor) -> dict[str, int]:
    """A small lab: two paper-like sets (the older one whole, the newer one with a failed run), a classical
    run, single runs with notes and conditions, and a sweep of four runs. Name -> id."""
    ids = {
        "old ilc": _post(client, "fig20 ilc-1-current", tags=("paper",)),
        "old rc": _post(client, "fig19 rc-1-current", scheme=RC, tags=("paper",)),
        "p-type": _post(client, "p-type", scheme={"family": "p-type"}, tags=("classical",)),
        "noisy": _post(client, "noisy 100% try", notes="Slow at 17 Hz", tags=("mine",), **LAB),
        "rig": _post(client, "rig try", rig={"friction": {}, "saturation": {"limit": 8.0}}),
        "new ilc": _post(client, "fig20 ilc-1-current", tags=("paper",)),
        "new rc": _post(client, "fig19 rc-1-current", scheme=RC, tags=("paper",)),
    }
    sweep = submit(
        client,
        "/api/sweeps",
        {"spec": {"scheme": ILC, "trials": 3, "axes": {"x": {}}}, "grid": {"weights.q1": [0.1, 1, 10, 100]}},
    )
    runs = len(ids) + 4
    ids["sweep"] = sweep["id"]
    done: set[int] = set()
    fail = {ids["new rc"]: "a design that did not converge"}
    # the sweep feeds its runs as the workers free up (fair sharing), so the workers are played until all ran
    until(lambda: run_submitted(executor, done, fail) or len(done) == runs)
    until(lambda: all(client.get(f"/api/runs/{i}").json()["status"] in ("done", "failed") for i in done))
    return ids


def _page(client, **params) -> dict:
    response = client.get("/api/runs", params=params)
    assert response.status_code == 200, response.text
    return response.json()


def _names(client, **params) -> list[str]:
    return [run["name"] for run in _page(client, limit=500, **params)["data"]]


def test_search_finds_every_word_in_the_name_tags_or_notes(client, lab):
    assert sorted(_names(client, q="FIG20")) == ["fig20 ilc-1-current"] * 2
    assert _names(client, q="slow 17") == ["noisy 100% try"]  # both words, from the notes, any case
    assert _names(client, q="mine try") == ["noisy 100% try"]  # a tag and a word of the name
    assert _names(client, q="100%") == ["noisy 100% try"]  # % is a character, not a wildcard
    assert _names(client, q="1_0") == []  # and so is _
    assert _names(client, q=f"#{lab['rig']}") == ["rig try"]
    empty = _page(client, q="fig15")
    assert empty == {"data": [], "count": 0}


def test_filters_narrow_the_list_and_count_what_they_let_through(client, lab):
    everything = _page(client, limit=500)
    assert everything["count"] == 11 and len(everything["data"]) == 11
    assert _page(client, family="p-type")["count"] == 1
    assert _page(client, family="internal-model", mode="rc")["count"] == 2
    assert _names(client, condition="gain 1.3, noise 10 µm") == ["noisy 100% try"]
    assert _names(client, condition="friction + saturation (limit 8)") == ["rig try"]
    assert _page(client, origin="sweep")["count"] == 4
    assert _page(client, origin="single")["count"] == 7
    assert _page(client, origin="study", tag=f"sweep-{lab['sweep']}")["count"] == 4
    assert _page(client, status="failed")["data"][0]["id"] == lab["new rc"]
    finals = sorted(r["summary"]["final_mse"] for r in everything["data"] if r["summary"])
    middle = finals[len(finals) // 2]
    below = _page(client, final_mse_max=middle, limit=500)
    assert below["count"] == len([f for f in finals if f <= middle])
    assert all(r["summary"]["final_mse"] <= middle for r in below["data"])
    newest = everything["data"][0]["created_at"]
    assert [r["id"] for r in _page(client, since=newest)["data"]] == [
        r["id"] for r in everything["data"] if r["created_at"] >= newest
    ]
    assert _page(client, until="2000-01-01T00:00:00")["count"] == 0


def test_a_time_bound_at_the_edge_of_the_calendar_is_a_bound_not_a_server_error(client, lab):
    """Year 1 at +01:00 is year 0 in UTC, and year 9999 at -05:00 is year 10000: beyond what a datetime holds
    (schemathesis found the first as a 500). They bound the list like any time before or after every run."""
    assert _page(client, until="0001-01-01T00:05:00+01:00")["count"] == 0
    assert _page(client, since="0001-01-01T00:05:00+01:00")["count"] == 11
    assert _page(client, since="9999-12-31T23:00:00-05:00")["count"] == 0
    assert _page(client, until="9999-12-31T23:00:00-05:00")["count"] == 11


def test_a_run_shows_its_condition(client, lab):
    conditions = {r["name"]: r["condition"] for r in _page(client, limit=500)["data"]}
    assert conditions["noisy 100% try"] == "gain 1.3, noise 10 µm"
    assert conditions["rig try"] == "friction + saturation (limit 8)"
    assert conditions["p-type"] == "design model"


def test_a_noise_past_a_float_in_micrometres_is_stored_and_labelled(client):
    """Found by the schemathesis test: a std of 7.8e307 m was a 500 (its label in µm overflowed)."""
    run_id = _post(client, "loud", noise={"std": 7.845406285427074e307})
    assert client.get(f"/api/runs/{run_id}").json()["condition"] == "noise inf µm"


def test_a_true_plant_past_floating_point_is_422_at_its_field_and_nothing_is_stored(client):
    """Found by the schemathesis test: a gain of 2.8e101 on a pole scale of 1.7e308 (each finite) was a 500."""
    before = client.get("/api/runs").json()["count"]
    spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "trials": 2}
    response = client.post("/api/runs", json={"spec": {**spec, "true_plant": {"gain": 2.8e101, "pole_scale": 1.7e308}}})
    assert response.status_code == 422, response.text
    (error,) = response.json()["detail"]
    assert error["loc"] == ["body", "spec", "true_plant"] and "no finite plant" in error["msg"]
    assert client.get("/api/runs").json()["count"] == before


def test_pages_cover_the_list_once_in_order_and_sort_keys_put_missing_values_last(client, lab):
    whole = [r["id"] for r in _page(client, limit=500)["data"]]
    assert whole == sorted(whole, reverse=True)  # newest first
    pages = [r["id"] for offset in range(0, 12, 3) for r in _page(client, limit=3, offset=offset)["data"]]
    assert pages == whole
    for sort in ("final_mse", "-final_mse"):
        runs = _page(client, sort=sort, limit=500)["data"]
        finals = [r["summary"]["final_mse"] if r["summary"] else None for r in runs]
        present = [f for f in finals if f is not None]
        assert finals == present + [None] * (len(finals) - len(present)), "runs without a final MSE come last"
        assert present == sorted(present, reverse=sort.startswith("-"))
    schemes = [
        (r["scheme"].get("family", "internal-model"), r["scheme"]["mode"])
        for r in _page(client, sort="scheme", limit=500)["data"]
    ]
    assert schemes == sorted(schemes)
    names = _names(client, sort="-name")
    assert names == sorted(names, reverse=True)


def test_a_list_of_ids_resolves_every_run_however_old(client, lab, executor):
    for i in range(6):
        _post(client, f"newer {i}")
    old = [lab["old ilc"], lab["old rc"], lab["p-type"]]
    assert lab["old ilc"] not in [r["id"] for r in _page(client, limit=5)["data"]]
    page = _page(client, ids=",".join(map(str, [*old, 999_999])))
    assert sorted(r["id"] for r in page["data"]) == sorted(old) and page["count"] == 3  # an unknown id: absent
    too_many = client.get("/api/runs", params={"ids": ",".join(str(i) for i in range(1, 502))})
    assert too_many.status_code == 422 and too_many.json()["detail"][0]["loc"] == ["query", "ids"]
    assert "at most 500" in too_many.json()["detail"][0]["msg"]
    bad = client.get("/api/runs", params={"ids": "1,two"})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "ids"]
    for path in ("/api/runs", "/api/runs/newest"):  # beyond the 32-bit id column: PostgreSQL answered 500
        huge = client.get(path, params={"ids": "1,9800573924"})
        assert huge.status_code == 422 and huge.json()["detail"][0]["loc"] == ["query", "ids"], huge.text


def test_facets_list_every_tag_and_condition_with_its_count(client, lab):
    facets = client.get("/api/runs/facets").json()
    assert facets["total"] == 11
    tags = {t["tag"]: t["count"] for t in facets["tags"]}
    assert tags == {"paper": 4, "classical": 1, "mine": 1, f"sweep-{lab['sweep']}": 4}
    assert [t["tag"] for t in facets["tags"]] == sorted(tags)
    conditions = {c["condition"]: c["count"] for c in facets["conditions"]}
    assert conditions == {"design model": 9, "gain 1.3, noise 10 µm": 1, "friction + saturation (limit 8)": 1}


def test_the_newest_set_of_a_tag_has_one_run_per_scheme_that_did_not_fail(client, lab):
    newest = client.get("/api/runs/newest", params={"tag": "paper"}).json()["data"]
    # the newer ILC run, and the older RC run: the newer one failed
    assert [r["id"] for r in newest] == sorted([lab["new ilc"], lab["old rc"]])
    assert client.get("/api/runs/newest", params={"tag": "nothing"}).json() == {"data": []}
    classical = client.get("/api/runs/newest", params={"tag": "classical"}).json()["data"]
    assert [r["scheme"] for r in classical] == [{"family": "p-type", "mode": "ilc"}]
    by_condition = client.get("/api/runs/newest", params={"origin": "single", "by_condition": True}).json()["data"]
    assert {(r["scheme"].get("family", r["scheme"]["mode"]), r["condition"]) for r in by_condition} == {
        ("ilc", "design model"),
        ("rc", "design model"),
        ("p-type", "design model"),
        ("ilc", "gain 1.3, noise 10 µm"),
        ("ilc", "friction + saturation (limit 8)"),
    }


def test_a_renamed_or_retagged_run_is_found_by_its_new_words_only(client, lab):
    run_id = lab["rig"]
    patch = client.patch(f"/api/runs/{run_id}", json={"name": "Belt Change", "tags": ["after-service"]})
    assert patch.status_code == 200, patch.text
    assert _names(client, q="belt") == ["Belt Change"]
    assert _names(client, q="after-service") == ["Belt Change"]
    assert _names(client, q="rig try") == []
    assert math.isfinite(client.get(f"/api/runs/{run_id}").json()["summary"]["final_mse"])
