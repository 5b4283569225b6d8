"""The package as a lab installs it: a wheel in a fresh virtual environment, `ilcrc serve` started from a
folder outside the checkout, serves the dashboard, migrates its database and completes a run."""

from __future__ import annotations

import os
import re
import shutil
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

# serves from a SQLite file given with --db
# slow, left out of --quick: builds and installs the wheel into a fresh venv
pytestmark = [pytest.mark.store, pytest.mark.sqlite_file, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
READY_S = 180.0
"""A generous ceiling for the service's start (its imports are slow on a machine busy with other work)."""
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
    # the install's last step, as in the image: numba's kernels compiled once, not by the first service's workers
    # while it starts (the service then waited for them past its ready timeout once). numba keys its cache by the
    # source's hash, so the checkout's cache (scripts/bootstrap.sh compiled it) serves the wheel's identical
    # sources: the step loads them (about 20 s of CPU less); it compiles what the cache lacks
    _copy_kernel_cache(REPO / "backend" / "ilcrc", site / "ilcrc")
    compiled = subprocess.run(
        [python, "-m", "ilcrc.engine.warm_up"], capture_output=True, text=True, env=_clean_env(), timeout=600
    )
    assert compiled.returncode == 0, compiled.stderr[-3000:]
    return python


def _copy_kernel_cache(source: Path, installed: Path) -> None:
    """numba's cache files (`__pycache__/*.nbi`, `*.nbc`) of `source` into the same folders under `installed`."""
    for cached in [*source.rglob("__pycache__/*.nbi"), *source.rglob("__pycache__/*.nbc")]:
        target = installed / cached.relative_to(source)
        if target.parent.parent.is_dir():
            target.parent.mkdir(exist_ok=True)
            shutil.copy2(cached, target)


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


def test_the_readmes_from_python_runs_on_the_wheel_which_declares_python_control(installed, tmp_path):
    """README "From Python" starts with `import control`: the wheel must depend on it, and the block must run
    against the installed package (not the checkout), from a folder outside it."""
    readme = (REPO / "README.md").read_text()
    block = re.search(r"### From Python\n\n```python\n(.*?)\n```", readme, re.DOTALL)
    assert block is not None, "README.md has no ```python block under ### From Python"
    requires = subprocess.run(
        [installed, "-c", "from importlib.metadata import requires; print('\\n'.join(requires('ilcrc')))"],
        capture_output=True,
        text=True,
        env=_clean_env(),
    )
    declared = {re.match(r"[A-Za-z0-9_.-]+", line).group(0).lower() for line in requires.stdout.splitlines()}
    assert "control" in declared, requires.stdout
    script = tmp_path / "from_python.py"
    script.write_text("import matplotlib\nmatplotlib.use('Agg')\n" + block.group(1) + "\nprint(result)\n")
    ran = subprocess.run(
        [installed, str(script)], capture_output=True, text=True, cwd=tmp_path, env=_clean_env(), timeout=300
    )
    assert ran.returncode == 0, ran.stderr[-3000:]
    assert "ilc" in ran.stdout, ran.stdout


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
        deadline = time.monotonic() + READY_S
        while True:
            log_text = (tmp_path / "serve.log").read_text()
            assert proc.poll() is None, log_text
            assert time.monotonic() < deadline, f"not serving after {READY_S} s:\n{log_text}"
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
