"""An open network is closed by default: the Host allow-list, same-origin mutations, the API token,
the refusal to start exposed without one, and the 3D view's Origin check (service/security.py).

The in-process tests drive `create_app` through Starlette's TestClient (base URL on 127.0.0.1, so its
Host is an allowed one); the others start real `ilcrc serve` processes and speak HTTP and websockets.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import viser
from fastapi.testclient import TestClient
from pydantic import SecretStr
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from ilcrc.client import ApiError, Client
from ilcrc.origins import Origin, host_name, is_loopback, split_host
from ilcrc.service.app import create_app
from ilcrc.service.security import InsecureBinding, allowed_hosts, startup_problem, token_required
from ilcrc.service.settings import Settings
from tests.support.api import CLIENT_HEADERS, DEFAULT_SPEC, wait_status
from tests.support.live_server import LiveService, free_port, live_service, serve_command, service_env

TOKEN = "correct-horse-battery-staple"
QUICK_SPEC = {**DEFAULT_SPEC, "trials": 2, "axes": {"z": {}}}
# A design of seconds (a 407-state Riccati equation): still running while the forged cancel arrives.
SLOW_SPEC = {
    "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
    "samples": 400,
    "trials": 1000,
    "axes": {"x": {}},
}
FORM = {"Content-Type": "text/plain"}  # what <form enctype="text/plain"> posts, no preflight
EVIL = "http://evil.example"


def _settings(tmp: Path, **values: object) -> Settings:
    defaults: dict[str, object] = {
        "workers": 1,
        "viewer_port": None,
        "allowed_hosts": (),
        "allowed_origins": (),
        "api_token": None,
    }
    return Settings.for_sqlite_file(tmp / "ilcrc.db", **(defaults | values))


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    """The app in process, no token, `https://lab.example:8443` as an extra allowed origin."""
    settings = _settings(tmp_path_factory.mktemp("local"), allowed_origins=("https://lab.example:8443",))
    with TestClient(create_app(settings), base_url="http://127.0.0.1:8000") as client:
        yield client


@pytest.fixture(scope="module")
def guarded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    """The app in process with an API token and `lab.example` as an extra allowed host."""
    settings = _settings(tmp_path_factory.mktemp("guarded"), api_token=SecretStr(TOKEN), allowed_hosts=("lab.example",))
    with TestClient(create_app(settings), base_url="http://127.0.0.1:8000") as client:
        yield client


# ---- the parts: Host and Origin values ----


def test_hosts_and_origins_compare_without_case_and_with_default_ports() -> None:
    assert split_host("[::1]:8000") == ("[::1]", 8000)
    assert split_host("LocalHost") == ("localhost", None)
    assert split_host("evil.example:80x") == ("", None)
    assert [host_name(h) for h in ("::1", "[::1]:8000", "Lab.Example:8000", "lab.example.")] == [
        "[::1]",
        "[::1]",
        "lab.example",
        "lab.example",
    ]
    assert Origin.parse("http://LAB.example") == Origin("http", "lab.example", 80)
    assert Origin.parse("null") is None and Origin.parse("file:///x") is None
    assert Origin.parse("https://lab.example").matches_host("lab.example")
    assert not Origin.parse("http://127.0.0.1:8000").matches_host("127.0.0.1:8001")
    assert [is_loopback(h) for h in ("127.0.0.1", "127.1.2.3", "::1", "localhost", "0.0.0.0", "lab.example")] == [
        True,
        True,
        True,
        True,
        False,
        False,
    ]


def test_the_settings_read_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ILCRC_ALLOWED_HOSTS", " lab.example, 192.0.2.7 ,,")
    monkeypatch.setenv("ILCRC_ALLOWED_ORIGINS", "https://lab.example:8443")
    monkeypatch.setenv("ILCRC_API_TOKEN", TOKEN)
    settings = Settings(host="0.0.0.0")
    assert settings.allowed_hosts == ("lab.example", "192.0.2.7")
    assert settings.allowed_origins == ("https://lab.example:8443",)
    assert token_required(settings) and TOKEN not in repr(settings) and startup_problem(settings) is None
    assert allowed_hosts(settings) == {"127.0.0.1", "localhost", "[::1]", "lab.example", "192.0.2.7"}
    monkeypatch.setenv("ILCRC_API_TOKEN", "  ")
    assert not token_required(Settings())


# ---- Host allow-list (in process) ----


@pytest.mark.parametrize("host", ["127.0.0.1:8000", "localhost", "[::1]:9", "LOCALHOST:8000"])
def test_loopback_hosts_are_answered(local: TestClient, host: str) -> None:
    assert local.get("/api/health", headers={"Host": host}).status_code == 200


def test_a_foreign_host_gets_400_on_every_method(local: TestClient) -> None:
    for method in ("GET", "DELETE"):
        response = local.request(method, "/api/runs/1", headers={"Host": "evil.example:8000", **CLIENT_HEADERS})
        assert response.status_code == 400
        assert "ILCRC_ALLOWED_HOSTS" in response.json()["detail"] and "evil.example" in response.json()["detail"]
    assert local.get("/", headers={"Host": "evil.example"}).status_code == 400  # the dashboard too


def test_allowed_hosts_extend_the_list(guarded: TestClient, local: TestClient) -> None:
    assert guarded.get("/api/health", headers={"Host": "lab.example"}).status_code == 200
    assert local.get("/api/health", headers={"Host": "lab.example"}).status_code == 400


def test_a_specific_bound_address_is_an_allowed_host(tmp_path: Path) -> None:
    settings = _settings(tmp_path, host="192.0.2.7", api_token=SecretStr(TOKEN))
    client = TestClient(create_app(settings), base_url="http://192.0.2.7:8000")  # no lifespan: refusals only
    assert client.delete("/api/runs/1", headers={"Host": "evil.example"}).status_code == 400
    assert client.delete("/api/runs/1", headers=CLIENT_HEADERS).status_code == 401  # past the Host check


# ---- mutations: same origin, no form content type (in process) ----


def test_a_cross_origin_form_post_is_refused(local: TestClient) -> None:
    response = local.post("/api/runs/1/cancel", content=b"x=1", headers={"Origin": EVIL, **FORM})
    assert response.status_code == 403
    assert "Origin" in response.json()["detail"] and "ILCRC_ALLOWED_ORIGINS" in response.json()["detail"]
    json_from_evil = local.post("/api/runs", json={"spec": QUICK_SPEC}, headers={"Origin": EVIL})
    assert json_from_evil.status_code == 403


def test_a_form_content_type_or_none_is_refused_even_without_origin(local: TestClient) -> None:
    form = local.post("/api/runs/1/cancel", content=b"x=1", headers=FORM)
    assert form.status_code == 415 and "X-Requested-With: ilcrc" in form.json()["detail"]
    bare = local.delete("/api/runs/1")
    assert bare.status_code == 403 and "application/json" in bare.json()["detail"]
    url_encoded = local.patch("/api/runs/1", data={"name": "x"})
    assert url_encoded.status_code == 415


def test_same_origin_requests_reach_the_routes(local: TestClient) -> None:
    same = {"Origin": "http://127.0.0.1:8000"}
    created = local.post("/api/runs", json={"spec": QUICK_SPEC}, headers=same)
    assert created.status_code == 202, created.text
    run_id = created.json()["id"]
    # no Origin (not a browser) with the header; an allowed origin; the Host's own origin on localhost
    assert local.delete("/api/runs/99999", headers=CLIENT_HEADERS).status_code == 404
    assert (
        local.patch(
            f"/api/runs/{run_id}", json={"name": "lab"}, headers={"Origin": "https://lab.example:8443"}
        ).status_code
        == 200
    )
    assert (
        local.patch(
            f"/api/runs/{run_id}",
            json={"name": "local"},
            headers={"Origin": "http://localhost:8000", "Host": "localhost:8000"},
        ).status_code
        == 200
    )
    other_port = local.patch(f"/api/runs/{run_id}", json={"name": "x"}, headers={"Origin": "http://127.0.0.1:9"})
    assert other_port.status_code == 403


def test_safe_methods_ignore_origin_and_content_type(local: TestClient) -> None:
    assert local.get("/api/runs", headers={"Origin": EVIL, **FORM}).status_code == 200
    assert local.get("/api/health").json()["auth"] == {"token_required": False}


# ---- the API token (in process) ----


def test_a_token_is_required_for_mutations(guarded: TestClient) -> None:
    missing = guarded.post("/api/runs", json={"spec": QUICK_SPEC})
    assert missing.status_code == 401 and missing.headers["www-authenticate"].startswith("Bearer")
    wrong = guarded.post("/api/runs", json={"spec": QUICK_SPEC}, headers={"Authorization": "Bearer nope"})
    assert wrong.status_code == 401 and wrong.json() == {"detail": "wrong API token"}
    basic = guarded.post("/api/runs", json={"spec": QUICK_SPEC}, headers={"Authorization": f"Basic {TOKEN}"})
    assert basic.status_code == 401
    right = guarded.post("/api/runs", json={"spec": QUICK_SPEC}, headers={"Authorization": f"Bearer {TOKEN}"})
    assert right.status_code == 202, right.text
    assert guarded.get("/api/runs").status_code == 200  # reading needs none
    health = guarded.get("/api/health").json()
    assert health["auth"] == {"token_required": True} and TOKEN not in str(health)


def test_exposed_without_a_token_does_not_build(tmp_path: Path) -> None:
    for host in ("0.0.0.0", "::", "192.0.2.7", "lab.example"):
        problem = startup_problem(_settings(tmp_path, host=host))
        assert problem is not None and "ILCRC_API_TOKEN" in problem and "\n" not in problem
        with pytest.raises(InsecureBinding):
            create_app(_settings(tmp_path, host=host))
    assert startup_problem(_settings(tmp_path, host="0.0.0.0", api_token=SecretStr(TOKEN))) is None
    assert startup_problem(_settings(tmp_path, host="127.0.0.1")) is None
    assert "allowed origin" in (startup_problem(_settings(tmp_path, allowed_origins=("lab.example",))) or "")


# ---- a real `ilcrc serve` ----


@pytest.mark.slow
def test_a_forged_form_cancel_leaves_the_run_running(service: LiveService) -> None:
    run_id = httpx.post(f"{service.url}/api/runs", json={"spec": SLOW_SPEC}, timeout=30).json()["id"]
    try:
        wait_status(service.url, run_id, {"running"})
        forged = httpx.post(
            f"{service.url}/api/runs/{run_id}/cancel", content=b"", timeout=30, headers={"Origin": EVIL, **FORM}
        )
        assert forged.status_code == 403, forged.text
        assert httpx.get(f"{service.url}/api/runs/{run_id}").json()["status"] == "running"
    finally:
        own = {"Origin": service.url, **CLIENT_HEADERS}
        assert httpx.post(f"{service.url}/api/runs/{run_id}/cancel", headers=own, timeout=30).status_code == 200


def test_a_rebound_host_cannot_delete(service: LiveService) -> None:
    run_id = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK_SPEC}, timeout=30).json()["id"]
    wait_status(service.url, run_id, {"done"})
    rebound = httpx.delete(
        f"{service.url}/api/runs/{run_id}",
        timeout=30,
        headers={"Host": f"evil.example:{service.port}", **CLIENT_HEADERS},
    )
    assert rebound.status_code == 400 and "evil.example" in rebound.json()["detail"]
    assert httpx.get(f"{service.url}/api/runs/{run_id}").status_code == 200
    same_origin = {"Origin": service.url, "Content-Type": "application/json"}
    assert httpx.delete(f"{service.url}/api/runs/{run_id}", headers=same_origin).status_code == 204


def test_same_origin_json_is_accepted_live(service: LiveService) -> None:
    host = f"localhost:{service.port}"
    created = httpx.post(
        f"{service.url}/api/runs",
        json={"spec": QUICK_SPEC, "name": "same-origin"},
        headers={"Origin": f"http://{host}", "Host": host},
        timeout=30,
    )
    assert created.status_code == 202, created.text
    assert httpx.get(f"{service.url}/api/health").json()["auth"] == {"token_required": False}


@pytest.mark.slow
def test_serving_on_every_address_without_a_token_refuses_to_start(tmp_path: Path) -> None:
    env = service_env()
    cmd = serve_command(host="0.0.0.0", port=free_port(), viewer_port=free_port(), db_path=tmp_path / "ilcrc.db")
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env, check=False)
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ilcrc serve: refusing to listen on 0.0.0.0"), done.stderr
    assert "ILCRC_API_TOKEN" in lines[0] and not (tmp_path / "ilcrc.db").exists()


@pytest.mark.slow
def test_with_a_token_mutations_need_it_and_clients_send_it(tmp_path: Path) -> None:
    with live_service(tmp_path, workers=1, env={"ILCRC_API_TOKEN": TOKEN}) as svc:
        url = f"{svc.url}/api/runs"
        body = {"spec": QUICK_SPEC}
        missing = httpx.post(url, json=body)
        assert missing.status_code == 401 and missing.headers["www-authenticate"].startswith("Bearer")
        assert httpx.post(url, json=body, headers={"Authorization": "Bearer wrong"}).status_code == 401
        assert httpx.post(url, json=body, headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 202
        assert httpx.get(f"{svc.url}/api/health").json()["auth"] == {"token_required": True}

        with Client(svc.url, token="wrong") as api, pytest.raises(ApiError) as refused:
            api.submit(QUICK_SPEC)
        assert refused.value.status == 401
        with Client(svc.url, token=TOKEN) as api:
            run = api.wait(api.submit(QUICK_SPEC, name="by token")["id"])
            assert run["status"] == "done"
            api.delete(run["id"])

        spec_file = tmp_path / "spec.json"
        spec_file.write_text(json.dumps(QUICK_SPEC))
        cli = [sys.executable, "-m", "ilcrc.cli", "submit", str(spec_file), "--url", svc.url]
        base = {k: v for k, v in os.environ.items() if k != "ILCRC_API_TOKEN"}
        without = subprocess.run(cli, capture_output=True, text=True, timeout=60, env=base, check=False)
        assert without.returncode == 1 and "HTTP 401" in without.stderr
        with_token = subprocess.run(
            cli, capture_output=True, text=True, timeout=60, check=False, env=base | {"ILCRC_API_TOKEN": TOKEN}
        )
        assert with_token.returncode == 0 and "submitted run" in with_token.stdout, with_token.stderr


# ---- the 3D view's websocket ----


def _open_view(port: int, origin: str | None) -> bytes | str:
    """The first message the view sends a client with this Origin (raises InvalidStatus if refused)."""
    with connect(
        f"ws://127.0.0.1:{port}/",
        origin=origin,
        subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[arg-type,list-item]
        open_timeout=30,
    ) as ws:
        return ws.recv(timeout=30)


def test_the_view_refuses_foreign_origins(service: LiveService) -> None:
    foreign = (EVIL, f"http://evil.example:{service.viewer_port}", "null", f"http://127.0.0.1.evil:{service.port}")
    for origin in foreign:
        with pytest.raises(InvalidStatus) as refused:
            _open_view(service.viewer_port, origin)
        assert refused.value.response.status_code == 403
    for origin in (f"http://127.0.0.1:{service.viewer_port}", f"http://localhost:{service.port}", None):
        assert _open_view(service.viewer_port, origin)
    # the view's page itself (a plain GET) is not an upgrade and is served to anyone who may reach it
    assert httpx.get(f"http://127.0.0.1:{service.viewer_port}/", headers={"Origin": EVIL}).status_code == 200
