"""Make `d81a820_studies.db` and `d81a820_studies.json`: a database of sweeps and tunings made by the code of
commit d81a820 (before sweeps and tunings became one `studies` table, migration 0009), and what that code's API
answered for each of them. tests/service/test_study_migration.py upgrades it and asks the new code the same.

Run it with the old code first on the path, from this repository's root:

    git archive d81a820 | tar -x -C /tmp/d81a820
    PYTHONPATH=/tmp/d81a820/backend .venv/bin/python tests/service/data/make_d81a820_studies.py

It starts the old `ilcrc serve` (one worker) on a new SQLite file and makes, with real engine runs:
- sweep 1, done: 3 x 1 points under two conditions, one of them a design that fails (q1 = 1e300), a budget,
  and one of its runs deleted afterwards (a `deleted` point);
- sweep 2, done: random sampling, seeded;
- sweep 3, cancelled after its first points;
- sweep 4, deleted (so that the id sequence has a gap);
- tuning 1, done: 4 evaluations under two conditions, a budget some break;
- tuning 2, cancelled; tuning 3, deleted;
- sweep 5 and tuning 4, still running when the service stopped: every run of the sweep fed, the tuning with
  its one open evaluation (one worker, two conditions: `parallel` = 1), their runs all queued behind a long
  single run (which the stop interrupts).
Then it reads every list and study in process through the old app with an executor that runs nothing (so
nothing moves while it reads), and writes the answers and a copy of the database (no WAL beside it).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

HERE = Path(__file__).resolve().parent
BASE = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}
LONG = {"scheme": BASE["scheme"], "trials": 1000}
"""Three axes, 1000 trials: still running when the service is stopped (an interrupted run stores no trials)."""
LAB = {"true_plant": {"gain": 1.3}}
HEADERS = {"X-Requested-With": "ilcrc"}


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _until(check: Callable[[], Any], what: str, timeout_s: float = 600.0) -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(0.05)
    raise SystemExit(f"timed out waiting for {what}")


def _post(api: httpx.Client, path: str, body: dict[str, Any]) -> dict[str, Any]:
    response = api.post(path, json=body)
    if response.status_code != 202:
        raise SystemExit(f"POST {path}: {response.status_code} {response.text}")
    return dict(response.json())


def _settled(api: httpx.Client, path: str) -> dict[str, Any]:
    return dict(_until(lambda: (v := api.get(path).json())["status"] != "running" and v, path))


def make_studies(api: httpx.Client) -> None:
    """The studies of the module docstring, through the old service's API."""
    sweep = _post(
        api,
        "/sweeps",
        {
            "spec": BASE,
            "grid": {"weights.q1": [0.1, 10.0, 1e300], "weights.r": [1.0]},
            "conditions": [{}, LAB],
            "budget": {"mean_effort": 0.3},
            "name": "q1 with a failure",
            "tags": ["old"],
        },
    )
    done = _settled(api, f"/sweeps/{sweep['id']}")
    api.delete(f"/runs/{done['points'][1]['runs'][1]['run_id']}").raise_for_status()
    random = _post(
        api,
        "/sweeps",
        {
            "spec": BASE,
            "grid": {"weights.q1": {"log": [0.1, 1000], "points": 2}},
            "sampling": "random",
            "seed": 7,
            "max_points": 4,
            "objective": "trials_to_target",
            "target": 0.5,
        },
    )
    _settled(api, f"/sweeps/{random['id']}")
    cancelled = _post(api, "/sweeps", {"spec": BASE, "grid": {"weights.q1": {"log": [0.1, 1000], "points": 40}}})
    _until(lambda: api.get(f"/sweeps/{cancelled['id']}").json()["progress"]["done"] >= 2, "two points of sweep 3")
    api.post(f"/sweeps/{cancelled['id']}/cancel").raise_for_status()
    deleted = _post(api, "/sweeps", {"spec": BASE, "grid": {"weights.q1": [1.0]}})
    _settled(api, f"/sweeps/{deleted['id']}")
    api.delete(f"/sweeps/{deleted['id']}").raise_for_status()

    space = {"weights.q1": {"log": [0.1, 1000]}, "weights.q2": [0.01, 1]}
    tuning = _post(
        api,
        "/tunings",
        {
            "spec": BASE,
            "space": space,
            "conditions": [{}, LAB],
            "evaluations": 4,
            "startup": 2,
            "seed": 3,
            "budget": {"mean_effort": 0.2},
            "name": "q1 x q2",
            "tags": ["old"],
        },
    )
    _settled(api, f"/tunings/{tuning['id']}")
    stopped = _post(api, "/tunings", {"spec": BASE, "space": space, "evaluations": 30, "seed": 1})
    _until(lambda: api.get(f"/tunings/{stopped['id']}").json()["progress"]["done"] >= 2, "two evaluations")
    api.post(f"/tunings/{stopped['id']}/cancel").raise_for_status()
    gone = _post(api, "/tunings", {"spec": BASE, "space": space, "evaluations": 1})
    _settled(api, f"/tunings/{gone['id']}")
    api.delete(f"/tunings/{gone['id']}").raise_for_status()

    _post(api, "/runs", {"spec": LONG})  # keeps the one worker busy: the two studies' runs stay queued
    running = _post(api, "/sweeps", {"spec": BASE, "grid": {"weights.q1": [0.1, 1.0, 10.0]}, "name": "left running"})
    open_ = _post(
        api,
        "/tunings",
        {"spec": BASE, "space": space, "conditions": [{}, LAB], "evaluations": 3, "name": "left running"},
    )
    _until(lambda: api.get(f"/sweeps/{running['id']}").json()["points"][2]["run_id"], "sweep 5 fed")
    _until(lambda: api.get(f"/tunings/{open_['id']}").json()["evaluations"], "tuning 4's first evaluation")


class NoExecutor:
    """An executor that runs nothing: the studies stay as the database holds them while they are read."""

    def start(self, on_event: Callable[[Any], None]) -> None:
        pass

    def submit(self, run_id: int, spec: dict[str, Any]) -> None:
        pass

    def cancel(self, run_id: int) -> None:
        pass

    def shutdown(self) -> None:
        pass


def read_answers(db: Path) -> dict[str, Any]:
    """GET of both lists and of every study, by the old app in process."""
    from fastapi.testclient import TestClient

    from ilcrc.service.app import create_app
    from ilcrc.service.settings import Settings

    settings = Settings(
        database_url=f"sqlite:///{db}",
        workers=1,
        viewer_port=None,
        allowed_hosts=["testserver"],
        solutions_dir=db.parent / "solutions",
    )
    with TestClient(create_app(settings, executor=NoExecutor()), headers=HEADERS) as client:
        # the studies' threads make their first round as the app starts (nothing to do: the runs never end
        # here): the answers are taken once two reads 0.1 s apart agree
        answers, deadline = _answers(client), time.monotonic() + 30
        while True:
            time.sleep(0.1)
            again = _answers(client)
            if again == answers:
                return answers
            if time.monotonic() > deadline:
                raise RuntimeError("the old app's studies did not settle within 30 s")
            answers = again


def _answers(client: Any) -> dict[str, Any]:
    answers: dict[str, Any] = {}
    for kind in ("sweeps", "tunings"):
        listed = client.get(f"/api/{kind}", params={"limit": 100}).json()
        answers[f"/api/{kind}"] = listed
        for study in listed["data"]:
            answers[f"/api/{kind}/{study['id']}"] = client.get(f"/api/{kind}/{study['id']}").json()
    return answers


def main() -> None:
    import ilcrc.service.studies.feeder  # noqa: F401  # the old code's module: refuse to run on the new one

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="ilcrc-d81a820-"))
    db = work / "ilcrc.db"
    port = _free_port()
    command = [
        sys.executable,
        "-m",
        "ilcrc.cli",
        "serve",
        "--db",
        str(db),
        "--port",
        str(port),
        "--viewer-port",
        str(_free_port()),
        "--workers",
        "1",
    ]
    with (work / "serve.log").open("wb") as log:
        proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}/api", timeout=30, headers=HEADERS) as api:
            _until(lambda: _healthy(api), "the old service")
            make_studies(api)
    finally:
        proc.terminate()
        proc.wait(60)
    answers = read_answers(db)
    out = args.out / "d81a820_studies.db"
    out.unlink(missing_ok=True)
    with sqlite3.connect(db) as source, sqlite3.connect(out) as copy:
        source.backup(copy)
        copy.execute("VACUUM")
    (args.out / "d81a820_studies.json").write_text(json.dumps(answers, indent=1, sort_keys=True) + "\n")
    shutil.rmtree(work)
    print(f"wrote {out} and its answers ({len(answers)} GETs)")


def _healthy(api: httpx.Client) -> bool:
    try:
        return api.get("/health").status_code == 200
    except httpx.TransportError:
        return False


if __name__ == "__main__":
    main()
