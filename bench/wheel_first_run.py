"""A wheel's first service start and first run, with numba's kernels compiled at install (README "Installed from
a wheel": `python -m ilcrc.engine.warm_up` once) against the baseline of the same wheel without that step (an
empty kernel cache: the workers compile while the service starts), measured in the same run.

    .venv/bin/python -m bench.wheel_first_run [--workers 1]

It builds the checkout's wheel, unpacks it into a fresh virtual environment whose dependencies come from this
interpreter's site-packages (as tests/service/test_wheel_install.py does: no package index), and for each case
starts `ilcrc serve` from an empty folder with an empty NUMBA_CACHE_DIR (the compiled case fills it first), then
times the start to /api/health and one small run from its POST to done.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import sysconfig
import tempfile
import time
import venv
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
SPEC = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"z": {}}}
HEADERS = {"X-Requested-With": "ilcrc"}


def _install(root: Path) -> Path:
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(root / "dist"), str(REPO)], check=True
    )
    wheel = next((root / "dist").glob("ilcrc-*.whl"))
    venv.create(root / "venv", with_pip=False)
    site = next((root / "venv" / "lib").glob("python3*/site-packages"))
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    python = root / "venv" / "bin" / "python"
    subprocess.run([python, "-m", "zipfile", "-e", str(wheel), str(site)], check=True)
    return python


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _case(python: Path, folder: Path, *, compiled: bool, workers: int) -> tuple[float, float, float]:
    """(install step s, start to health s, first run s) for one case."""
    folder.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("ILCRC_") and k != "PYTHONPATH"}
    env["NUMBA_CACHE_DIR"] = str(folder / "numba-cache")
    install = 0.0
    if compiled:
        started = time.monotonic()
        subprocess.run([python, "-m", "ilcrc.engine.warm_up"], check=True, env=env, cwd=folder)
        install = time.monotonic() - started
    port = _free_port()
    cmd = [python, "-m", "ilcrc", "serve", "--port", str(port), "--viewer-port", "0", "--workers", str(workers)]
    cmd += ["--db", str(folder / "lab.db")]
    log = (folder / "serve.log").open("wb")
    started = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        while True:
            if proc.poll() is not None:
                raise SystemExit((folder / "serve.log").read_text())
            try:
                if httpx.get(f"{base}/api/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.2)
        health = time.monotonic() - started
        started = time.monotonic()
        run = httpx.post(f"{base}/api/runs", json={"spec": SPEC}, headers=HEADERS, timeout=60).json()
        while httpx.get(f"{base}/api/runs/{run['id']}", timeout=30).json()["status"] in ("queued", "running"):
            time.sleep(0.1)
        first = time.monotonic() - started
    finally:
        proc.terminate()
        proc.wait(timeout=60)
        log.close()
    return install, health, first


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="ilcrc-wheel-bench-") as scratch:
        root = Path(scratch)
        python = _install(root)
        cold = _case(python, root / "not-compiled", compiled=False, workers=args.workers)
        warm = _case(python, root / "compiled", compiled=True, workers=args.workers)
    print(f"load {os.getloadavg()[0]:.1f}, workers {args.workers}")
    print(f"{'':34} {'install step':>12} {'start to health':>16} {'first run':>10}")
    for name, (install, health, first) in (("without `ilcrc.engine.warm_up`", cold), ("with it at install", warm)):
        print(f"{name:34} {install:11.1f}s {health:15.1f}s {first:9.1f}s")
    print(f"first run: {cold[2] / warm[2]:.1f}x faster with the install step; start to health {cold[1] / warm[1]:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
