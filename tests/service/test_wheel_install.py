"""The package as a lab installs it: a wheel in a fresh virtual environment, `ilcrc serve` started from a
folder outside the checkout, serves the dashboard, migrates its database and completes a run."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import time
import venv
from pathlib import Path

import httpx
import pytest

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import free_port

pytestmark = pytest.mark.sqlite_file  # serves from a SQLite file given with --db

REPO = Path(__file__).resolve().parents[2]
SPEC = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"z": {}}}


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv with the built wheel in it. Its dependencies come from this interpreter's
    site-packages through a .pth file (a path, not a site folder: the checkout's editable install is not
    seen), so the test needs no package index and checks what the wheel itself carries."""
    root = tmp_path_factory.mktemp("wheel")
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(root / "dist"), str(REPO)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert built.returncode == 0, built.stderr[-3000:]
    wheel = next((root / "dist").glob("ilcrc-*.whl"))
    env_dir = root / "venv"
    venv.create(env_dir, with_pip=False)
    site = next((env_dir / "lib").glob("python3*/site-packages"))
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    python = env_dir / "bin" / "python"
    unpacked = subprocess.run([python, "-m", "zipfile", "-e", str(wheel), str(site)], capture_output=True, text=True)
    assert unpacked.returncode == 0, unpacked.stderr
    # the install's last step, as in the image: numba's kernels compiled once (about 20 s of CPU), not by the
    # first service's workers while it starts (the service then waited for them past this test's 60 s once)
    compiled = subprocess.run(
        [python, "-m", "ilcrc.engine.warm_up"], capture_output=True, text=True, env=_clean_env(), timeout=600
    )
    assert compiled.returncode == 0, compiled.stderr[-3000:]
    return python


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if not k.startswith("ILCRC_") and k != "PYTHONPATH"}


def test_the_wheel_carries_the_dashboard_and_the_migrations(installed):
    where = subprocess.run(
        [
            installed,
            "-c",
            "import ilcrc, pathlib; p = pathlib.Path(ilcrc.__file__).parent; "
            "print(p); print((p / 'web' / 'index.html').is_file(), "
            "(p / 'alembic' / 'env.py').is_file())",
        ],
        capture_output=True,
        text=True,
        cwd="/",
        env=_clean_env(),
    )
    package, found = where.stdout.splitlines()
    assert not package.startswith(str(REPO)) and found == "True True"
    version = subprocess.run([installed, "-m", "ilcrc", "--version"], capture_output=True, text=True, env=_clean_env())
    assert version.stdout.startswith("ilcrc ")


@pytest.mark.slow
def test_ilcrc_serve_from_anywhere_serves_the_dashboard_and_completes_a_run(installed, tmp_path):
    port = free_port()
    cmd = [
        installed,
        "-m",
        "ilcrc",
        "serve",
        "--port",
        str(port),
        "--viewer-port",
        "0",
        "--workers",
        "1",
        "--db",
        str(tmp_path / "lab.db"),
    ]
    log = (tmp_path / "serve.log").open("wb")
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT, env=_clean_env())
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            assert proc.poll() is None, (tmp_path / "serve.log").read_text()
            assert time.monotonic() < deadline, "not serving after 60 s:\n" + (tmp_path / "serve.log").read_text()
            try:
                if httpx.get(f"{base}/api/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.2)
        page = httpx.get(f"{base}/", timeout=10)
        assert page.status_code == 200 and "<html" in page.text.lower()
        run = httpx.post(f"{base}/api/runs", json={"spec": SPEC}, headers=CLIENT_HEADERS, timeout=30).json()
        while time.monotonic() < deadline + 60:
            status = httpx.get(f"{base}/api/runs/{run['id']}", timeout=10).json()["status"]
            if status not in ("queued", "running"):
                break
            time.sleep(0.2)
        assert status == "done"
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        log.close()
    assert "no dashboard" not in (tmp_path / "serve.log").read_text()
