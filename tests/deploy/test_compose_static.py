"""The lab deployment's files, checked without a container engine (scripts/container-test.sh runs them):
the compose file, the Dockerfile, .env.example and the lock files agree with each other and with the
service's settings."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
import yaml
from pydantic import AliasChoices

from ilcrc.service.settings import Settings

REPO = Path(__file__).resolve().parents[2]
DOCKER = REPO / "docker"
COMPOSE_ONLY = {
    "ILCRC_PUBLISH": "the address both ports are published on",
    "ILCRC_BASE": "the base image of both builds",
    "ILCRC_IMAGE": "the service image's tag",
    "ILCRC_POSTGRES_IMAGE": "the PostgreSQL image's tag",
    "ILCRC_POSTGRES_PASSWORD": "the PostgreSQL password, also part of ILCRC_DATABASE_URL",
    "ILCRC_PIP_CA": "a CA bundle for pip in the build (scripts/image.sh)",
    "ILCRC_ENGINE": "podman or docker (scripts/image.sh)",
}
"""Variables that compose or scripts/image.sh read, and that are not settings of the service."""


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load((DOCKER / "compose.yml").read_text())


@pytest.fixture(scope="module")
def dockerfile() -> str:
    return (DOCKER / "Dockerfile").read_text()


def setting_names() -> set[str]:
    """Every environment name that Settings reads: ILCRC_<FIELD>, and the aliases a field declares."""
    names = set()
    for field, info in Settings.model_fields.items():
        alias = info.validation_alias
        if isinstance(alias, AliasChoices):
            names |= {c.upper() for c in alias.choices if isinstance(c, str) and c.upper().startswith("ILCRC_")}
        names.add(f"ILCRC_{field.upper()}")
    return names


def env_example() -> dict[str, str]:
    """NAME=value lines of .env.example, the commented-out ones too (they document options)."""
    out = {}
    for line in (DOCKER / ".env.example").read_text().splitlines():
        m = re.match(r"#?\s*(ILCRC_[A-Z_]+)=(.*)$", line.strip())
        if m:
            out[m.group(1)] = m.group(2)
    return out


def test_the_builds_name_files_that_exist(compose):
    for name in ("ilcrc", "postgres"):
        build = compose["services"][name]["build"]
        context = (DOCKER / build["context"]).resolve()
        assert (context / build.get("dockerfile", "Dockerfile")).is_file(), (name, build)
    service = compose["services"]["ilcrc"]["build"]
    assert (DOCKER / service["context"]).resolve() / service["dockerfile"] == DOCKER / "Dockerfile"


def test_ports_are_published_on_loopback_unless_a_variable_says_otherwise(compose):
    ports = compose["services"]["ilcrc"]["ports"]
    assert len(ports) == 2
    for port in ports:
        host, outside, inside = re.fullmatch(r"(\$\{[^}]+\}):(\$\{[^}]+\}|\d+):(\$\{[^}]+\}|\d+)", port).groups()
        assert host == "${ILCRC_PUBLISH:-127.0.0.1}", port
        assert outside == inside, f"{port}: the dashboard finds the 3D view by the port number the service knows"
    assert "ports" not in compose["services"]["postgres"], "the database is reached on the compose network only"


def test_runs_live_in_a_named_volume(compose, dockerfile):
    service = compose["services"]["ilcrc"]
    assert "ilcrc-data:/data" in service["volumes"]
    assert "ilcrc-data" in compose["volumes"]
    assert 'VOLUME ["/data"]' in dockerfile
    assert "ILCRC_DATABASE_URL=sqlite:////data/" in dockerfile
    assert "${ILCRC_DATABASE_URL:-sqlite:////data/" in service["environment"]["ILCRC_DATABASE_URL"]


def test_the_image_checks_its_readiness_and_runs_unprivileged(dockerfile):
    assert re.search(r"^HEALTHCHECK .*\n?.*?/api/ready", dockerfile, re.MULTILINE)
    assert re.search(r"^USER 1000", dockerfile, re.MULTILINE)
    assert re.search(r'^CMD \["ilcrc", "serve"\]$', dockerfile, re.MULTILINE)


def test_stop_grace_outlasts_the_service_shutdown(compose):
    grace = compose["services"]["ilcrc"]["stop_grace_period"]
    seconds = float(re.fullmatch(r"(\d+)s", grace).group(1))
    assert seconds > Settings.model_fields["shutdown_grace_s"].default + 5, grace


def test_the_service_gets_every_line_of_the_env_file_and_does_not_restart_forever(compose):
    """Any setting in docker/.env reaches the container (not only the names the compose file lists), and a
    start that fails for good (exit status 2: a newer database) is not repeated without end."""
    service = compose["services"]["ilcrc"]
    assert service["env_file"] == ".env"  # docker/.env: beside the compose file, where compose reads it too
    assert re.fullmatch(r"on-failure:\d", service["restart"]), service["restart"]
    assert set(service["environment"]) == {"ILCRC_API_TOKEN", "ILCRC_PORT", "ILCRC_VIEWER_PORT", "ILCRC_DATABASE_URL"}


def test_the_build_context_sends_what_the_dockerfile_copies_and_never_the_env_file(dockerfile):
    allowed = [line[1:] for line in (REPO / ".dockerignore").read_text().splitlines() if line.startswith("!")]
    copied = re.findall(r"^COPY (?!--from)(.+) \S+$", dockerfile, re.MULTILINE)
    sources = {path.rstrip("/") for line in copied for path in line.split()}
    assert sources <= set(allowed), sources - set(allowed)
    assert not any(".env" in name for name in allowed)


def test_every_ilcrc_variable_is_a_setting_or_a_documented_compose_option(compose, dockerfile):
    settings = setting_names()
    passed = set(compose["services"]["ilcrc"]["environment"])
    from_image = set(re.findall(r"\b(ILCRC_[A-Z_]+)=", dockerfile))
    assert passed <= settings, f"not settings, yet passed to the service: {passed - settings}"
    assert from_image <= settings, f"not settings, yet set in the image: {from_image - settings}"
    referenced = set(re.findall(r"\$\{(ILCRC_[A-Z_]+)", (DOCKER / "compose.yml").read_text()))
    documented = set(env_example())
    assert referenced <= settings | set(COMPOSE_ONLY), referenced - settings - set(COMPOSE_ONLY)
    assert documented <= settings | set(COMPOSE_ONLY), documented - settings - set(COMPOSE_ONLY)
    assert referenced - {"ILCRC_API_TOKEN"} <= documented | {"ILCRC_API_TOKEN"}, referenced - documented
    assert "ILCRC_API_TOKEN" in documented and env_example()["ILCRC_API_TOKEN"] == "", "no token in the example"


def test_the_dockerfile_installs_the_lock_before_the_source(dockerfile):
    lines = dockerfile.splitlines()
    lock = next(i for i, s in enumerate(lines) if s.startswith("COPY") and "requirements.lock" in s)
    install = next(i for i, s in enumerate(lines) if "--require-hashes" in s and "requirements.lock" in s)
    source = next(i for i, s in enumerate(lines) if s.startswith("COPY backend"))
    assert lock < install < source
    assert "pip install -e" not in dockerfile and "--no-deps" in lines[install]


def _names(requirements: list[str]) -> set[str]:
    return {re.sub(r"[-_.]+", "-", re.match(r"[A-Za-z0-9_.-]+", r).group(0)).lower() for r in requirements}


def _locked(path: Path) -> set[str]:
    return {m.lower() for m in re.findall(r"^([A-Za-z0-9_.-]+)==", path.read_text(), re.MULTILINE)}


def test_the_locks_cover_pyproject():
    """A dependency added to pyproject.toml without `bash scripts/lock.sh` would be missing in the image."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    deps, extras = project["project"]["dependencies"], project["project"]["optional-dependencies"]
    runtime = _names(deps + extras["postgres"] + extras["dask"])  # the image runs the Dask workers too
    assert runtime <= _locked(REPO / "requirements.lock"), runtime - _locked(REPO / "requirements.lock")
    test = runtime | _names(extras["test"])
    assert test <= _locked(REPO / "requirements-test.lock"), test - _locked(REPO / "requirements-test.lock")
    build = _names(project["build-system"]["requires"])
    assert build <= _locked(REPO / "requirements-build.lock")
    for lock in ("requirements.lock", "requirements-test.lock", "requirements-build.lock"):
        text = (REPO / lock).read_text()
        pins = re.findall(r"^[A-Za-z0-9].*==.*$", text, re.MULTILINE)
        hashed = re.findall(r"^[A-Za-z0-9].*==.*\\\n\s+--hash=sha256:", text, re.MULTILINE)
        assert pins and len(pins) == len(hashed), f"{lock}: every pin has its hashes (pip --require-hashes)"


def test_the_dask_scheduler_and_workers_run_the_service_image_unpublished(compose):
    services = compose["services"]
    for name in ("scheduler", "worker"):
        service = services[name]
        assert service["profiles"] == ["dask"], f"{name}: only with --profile dask"
        assert service["image"] == services["ilcrc"]["image"] and service["build"] == services["ilcrc"]["build"]
        assert "ports" not in service, f"{name}: Dask's protocol carries pickled code: the compose network only"
        assert "container_name" not in service, f"{name}: a fixed name would break --scale"
        check = " ".join(service["healthcheck"]["test"])
        port = re.search(r"--dashboard-address 127\.0\.0\.1:(\d+)", " ".join(service["command"])).group(1)
        assert f"http://127.0.0.1:{port}/health" in check, f"{name}: the image's own check is the API's"
    scheduler, worker = services["scheduler"]["command"], services["worker"]["command"]
    assert scheduler[:2] == ["dask", "scheduler"] and scheduler[scheduler.index("--port") + 1] == "8786"
    assert worker[:3] == ["dask", "worker", "tcp://scheduler:8786"]
    assert worker[worker.index("--nthreads") + 1] == "1", "one run at a time per worker: scale with --scale"
    assert services["worker"]["depends_on"]["scheduler"]["condition"] == "service_healthy"
    assert not any("ilcrc-data" in volume for volume in services["worker"]["volumes"]), "workers never see the database"
    assert "depends_on" not in services["ilcrc"], "the service starts without the dask profile too"


def test_the_service_is_pointed_at_the_scheduler_by_its_setting(compose):
    assert env_example()["ILCRC_DASK_SCHEDULER"] == "tcp://scheduler:8786"
    assert Settings(dask_scheduler=env_example()["ILCRC_DASK_SCHEDULER"]).dask_scheduler == "tcp://scheduler:8786"
