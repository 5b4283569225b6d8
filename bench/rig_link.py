"""The rig link in real time at 1 kHz: `ilcrc rig simulate --realtime` against `ilcrc rig bridge` on loopback, the
bridge's trials streamed into a real `ilcrc serve`, as a lab would run it.

    .venv/bin/python bench/rig_link.py [--trials 10] [--axes x,y,z] [--controllers python,compiled]

The plant is the gantry's axis model sampled at 1 kHz (the seed's 100 Hz model taken back to continuous time by the
matrix logarithm of its zero-order hold, then held at 1 ms: the same poles and zeros in s), so a trial of the 2 s
pick-and-place cycle is N = 2000 samples and 10 trials take 20 s of real time. ILC with two models, current error,
default weights, friction and saturation (limit 8 V) on every axis of the rig (the design run, stored for the bridge, is
the same spec without them: they do not enter the design). For each kind of controller the bridge steps (the
Python Stepper, or the compiled C99 export through ctypes) it prints the rig's report: round trip (MEASURE sent to
INPUT received) p50/p99/max, missed deadlines (no INPUT within 1 ms of the tick: the drive held its last input),
late replies, tick jitter (how late the rig's sleep let it send), and the machine's load before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from scipy.linalg import expm, logm

from ilcrc.engine.plants import gantry_axis

__all__ = ["main"]


def gantry_at_1khz() -> dict[str, Any]:
    """The gantry axis model resampled from 100 Hz to 1 kHz (zero-order hold both ways), as a spec's plant."""
    plant, dt = gantry_axis(), 0.001
    n, p = plant.n, plant.p
    held = np.block([[plant.a, plant.b], [np.zeros((p, n)), np.eye(p)]])
    continuous = np.real(logm(held)) / plant.dt
    step = expm(continuous * dt)
    return {
        "a": step[:n, :n].tolist(),
        "b": step[:n, n:].tolist(),
        "c": plant.c.tolist(),
        "d": plant.d.tolist(),
        "dt": dt,
    }


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cli(*args: str, **kwargs: Any) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "ilcrc.cli", *args], text=True, **kwargs)


def _wait_line(proc: subprocess.Popen[str], text: str, timeout: float = 300.0) -> str:
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout
    for line in proc.stdout:
        if text in line:
            return line
        if time.monotonic() > deadline:
            break
    raise RuntimeError(f"no line with {text!r} from {proc.args}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--axes", default="x,y,z")
    parser.add_argument("--controllers", default="python,compiled")
    args = parser.parse_args(argv)
    spec = {
        "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
        "trials": args.trials,
        "plant": gantry_at_1khz(),
        "axes": {name: {} for name in args.axes.split(",")},
        "rig": {"friction": {}, "saturation": {"limit": 8.0}},
    }
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "spec.json").write_text(json.dumps(spec))
        port = _free_port()
        serve = _cli(
            "serve",
            "--db",
            str(work / "ilcrc.db"),
            "--port",
            str(port),
            "--viewer-port",
            "0",
            "--workers",
            "1",
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        url = f"http://127.0.0.1:{port}"
        try:
            _wait_healthy(url, serve)
            # the design run without the rig (its effects do not enter the design; the service's own stepped rig
            # simulation at N = 2000 would take far longer than the bench): the rig side has them
            design = {key: value for key, value in spec.items() if key != "rig"} | {"trials": 1}
            run_id = httpx.post(f"{url}/api/runs", json={"spec": design}, timeout=60).json()["id"]
            while httpx.get(f"{url}/api/runs/{run_id}", timeout=30).json()["status"] not in ("done", "failed"):
                time.sleep(0.5)
            print(f"design run {run_id}: N = 2000 at 1 kHz, axes {args.axes}, {args.trials} trials of 2 s")
            for kind in args.controllers.split(","):
                print(f"{kind}: {_one(kind, url, run_id, work, args.trials)}", flush=True)
        finally:
            serve.terminate()
            serve.wait(timeout=60)
    return 0


def _wait_healthy(url: str, serve: subprocess.Popen[str], timeout_s: float = 600.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if serve.poll() is not None:
            raise RuntimeError(f"ilcrc serve exited with {serve.returncode}")
        try:
            if httpx.get(f"{url}/api/health", timeout=2).status_code == 200:
                return
        except httpx.TransportError:
            pass
        time.sleep(0.5)
    raise RuntimeError(f"ilcrc serve did not answer within {timeout_s:g} s")


def _one(kind: str, url: str, run_id: int, work: Path, trials: int) -> str:
    extra: list[str] = []
    if kind == "compiled":
        subprocess.run(
            [
                sys.executable,
                "-m",
                "ilcrc.cli",
                "export",
                "--run",
                str(run_id),
                "--url",
                url,
                "--format",
                "c",
                "--out",
                str(work),
            ],
            check=True,
            capture_output=True,
        )
        flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC"]
        subprocess.run(["gcc", *flags, str(work / "ilcrc_controller.c"), "-o", str(work / "lib.so")], check=True)
        extra = ["--compiled", str(work / "lib.so")]
    bridge = _cli(
        "rig",
        "bridge",
        "--run",
        str(run_id),
        "--listen",
        "127.0.0.1:0",
        "--url",
        url,
        "--trials",  # the design run has one trial: the rig runs `trials`
        str(trials),
        *extra,
        stdout=subprocess.PIPE,
    )
    try:
        line = _wait_line(bridge, "listening on 127.0.0.1:")
        port = line.split("127.0.0.1:")[1].split()[0]
        before = os.getloadavg()
        report = work / f"{kind}.json"
        rig = _cli(
            "rig",
            "simulate",
            "--spec",
            str(work / "spec.json"),
            "--connect",
            f"127.0.0.1:{port}",
            "--realtime",
            "--json",
            str(report),
            stdout=subprocess.PIPE,
        )
        rig.communicate(timeout=600)
        summary = _wait_line(bridge, "measured run ")
        bridge.wait(timeout=120)
    finally:
        if bridge.poll() is None:
            bridge.kill()
    r = json.loads(report.read_text())
    rt, jit = r["round_trip_us"], r["jitter_us"]
    return (
        f"{r['trials']} trials, {r['samples']} samples; round trip p50 {rt['p50']:.0f} us, p99 {rt['p99']:.0f} us, "
        f"max {rt['max']:.0f} us; missed deadlines {r['missed_deadlines']} "
        f"({r['missed_deadlines'] / r['samples']:.2%}), "
        f"late replies {r['late_replies']}; tick jitter p50 {jit['p50']:.0f} us, p99 {jit['p99']:.0f} us, max "
        f"{jit['max']:.0f} us; load before {before[0]:.2f}, after {r['load'][0]:.2f} (1 min)\n  bridge: "
        f"{summary.strip()}"
    )


if __name__ == "__main__":
    sys.exit(main())
