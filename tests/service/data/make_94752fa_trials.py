"""Make `94752fa_trials.db` and `94752fa_trials.json`: runs stored by the code of commit 94752fa (a `trial_axes`
row per trial and axis, before migration 0012 put each axis's series in one blob), and the exact bytes that
code's API answered for every read of them. tests/service/test_series_migration.py upgrades the database and
asks the new code the same, byte for byte.

Run it with the old code first on the path, from this repository's root:

    git archive 94752fa | tar -x -C /tmp/94752fa
    PYTHONPATH=/tmp/94752fa/backend .venv/bin/python tests/service/data/make_94752fa_trials.py

The runs (real engine runs, one worker, in process):
1. the gantry's three axes, ILC with two models, 3 trials at N = 40;
2. RC with one model, one axis, rig effects (friction, saturation, noise), 3 trials (its rig replay reads the trial
   before);
3. a coupled 2x2 plant (two outputs: MSE per channel), ILC with one model, 3 trials;
4. a measured run of run 1, streamed a trial at a time (2 trials), then finished;
5. a run whose design fails (an uncontrollable plant: no trials, its metrics are empty and its trials 404).
"""

from __future__ import annotations

import base64
import json
import shutil
import sqlite3
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from fastapi.testclient import TestClient

from ilcrc.engine import run as run_spec
from ilcrc.service.app import create_app
from ilcrc.service.db import make_engine, make_sessions
from ilcrc.service.settings import Settings
from ilcrc.service.viewer_source import StoreSource

HERE = Path(__file__).resolve().parent
HEADERS = {"X-Requested-With": "ilcrc"}
GANTRY = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 3, "samples": 40}
RIG = {
    "scheme": {"mode": "rc", "models": 1, "error_path": "current"},
    "trials": 3,
    "samples": 40,
    "axes": {"x": {}},
    "rig": {"friction": {}, "saturation": {"limit": 8.0}, "seed": 2},
    "noise": {"std": 1e-5, "seed": 4},
}
_A = [[0.9, 0.1, 0.0, 0.0], [-0.1, 0.8, 0.0, 0.05], [0.0, 0.0, 0.7, 0.2], [0.0, 0.0, -0.2, 0.6]]
_B = [[1.0, 0.0], [0.0, 0.3], [0.2, 1.0], [0.0, 0.5]]
_C = [[1.0, 0.0, 0.4, 0.0], [0.3, 0.0, 1.0, 0.2]]
_T = np.arange(40) / 40
COUPLED = {
    "scheme": {"mode": "ilc", "models": 1, "error_path": "current"},
    "trials": 3,
    "plant": {"a": _A, "b": _B, "c": _C, "d": [[0.0, 0.0], [0.0, 0.0]], "dt": 0.01},
    "reference": np.column_stack([np.sin(np.pi * _T) ** 2, np.sin(2 * np.pi * _T) * np.sin(np.pi * _T)]).tolist(),
}
FAILING = {**GANTRY, "axes": {"x": {"plant": {"dt": 0.01, "a": [[0.5]], "b": [[0.0]], "c": [[1.0]], "d": [[0.0]]}}}}


def reads(run_id: int, trials: int) -> list[str]:
    """The paths a user reads of a stored run (the dashboard's detail, compare and export, the rig replay)."""
    paths = ["", "/metrics", "/export?format=csv", "/export?format=json", "/spectrum?trials=2"]
    paths += [f"/trials/{k}" for k in range(1, trials + 2)] + [f"/rig/{k}" for k in sorted({1, max(trials, 1)})]
    return [f"/api/runs/{run_id}{path}" for path in paths]


def _done(client: TestClient, run_id: int) -> int:
    deadline = time.monotonic() + 300
    while (status := client.get(f"/api/runs/{run_id}").json()["status"]) in ("queued", "running"):
        if time.monotonic() > deadline:
            raise SystemExit(f"run {run_id} is still {status}")
        time.sleep(0.05)
    return run_id


def _b64(x: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(x, dtype="<f8").tobytes()).decode()


def make_runs(client: TestClient) -> dict[int, int]:
    """The runs of the module docstring; their ids and trials."""
    made = {}
    for spec in (GANTRY, RIG, COUPLED):
        made[_done(client, client.post("/api/runs", json={"spec": spec, "tags": ["old"]}).json()["id"])] = 3
    opened = client.post("/api/runs/1/measured", json={"trials": 3, "source": {"tool": "make_94752fa_trials"}})
    measured = opened.json()["id"]
    result = run_spec(GANTRY)
    for k in (1, 2):
        axes = {a: {"y": _b64(x.r - x.e[k - 1]), "u": _b64(x.u[k - 1])} for a, x in result.axes.items()}
        client.put(f"/api/runs/{measured}/measured/trials/{k}", json={"axes": axes}).raise_for_status()
    client.post(f"/api/runs/{measured}/measured/finish", json={"ended": "two trials"}).raise_for_status()
    made[measured] = 2
    made[_done(client, client.post("/api/runs", json={"spec": FAILING}).json()["id"])] = 0
    return made


def answers(client: TestClient, sessions: Any, made: dict[int, int]) -> dict[str, Any]:
    """Status and body text of every read, and the viewer source's trials as JSON text."""
    ids = ",".join(map(str, made))
    paths = [f"/api/runs?ids={ids}", f"/api/runs/newest?ids={ids}"]
    paths += [path for run_id, trials in made.items() for path in reads(run_id, trials)]
    out: dict[str, Any] = {}
    for path in paths:
        response = client.get(path)
        out[path] = {"status": response.status_code, "body": response.text}
    source = StoreSource(sessions)
    for run_id, trials in made.items():
        for k in range(1, trials + 1):
            out[f"viewer {run_id} {k}"] = json.dumps(source.trial(run_id, k))
    return out


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "ilcrc.db"
        values = {"database_url": f"sqlite:///{db}", "solutions_dir": Path(tmp) / "solutions", "viewer_port": None}
        settings = Settings(**values, workers=1, allowed_hosts=["testserver"])
        with TestClient(create_app(settings), base_url="http://testserver", headers=HEADERS) as client:
            made = make_runs(client)
            engine = make_engine(settings.database_url)
            recorded = {"runs": made, "answers": answers(client, make_sessions(engine).read, made)}
            engine.dispose()
        with sqlite3.connect(db) as connection:  # one file, no WAL beside it
            connection.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            connection.execute("PRAGMA journal_mode=DELETE")
        shutil.copy(db, HERE / "94752fa_trials.db")
    (HERE / "94752fa_trials.json").write_text(json.dumps(recorded, indent=1) + "\n")


if __name__ == "__main__":
    main()
