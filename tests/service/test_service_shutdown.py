"""A clean stop (SIGTERM) of a real service in the middle of a run with a dashboard's event stream open: the
stream ends at once and cleanly, the log says nothing went wrong, and the run is queued again from its
first trial for the next start (test_service_lifecycle.py: a restart runs the queued runs)."""

from __future__ import annotations

import signal
import sqlite3
import threading
import time

import httpx
import pytest

from ilcrc.client import parse_sse
from tests.support.live_server import live_service

# reads the stopped service's SQLite file and restarts on it
# slow, left out of --quick: a live service stopped and started
pytestmark = [pytest.mark.sqlite_file, pytest.mark.slow]

# A run that computes trials for seconds after its first one (the gantry's three axes, friction and saturation
# stepped sample by sample: 1.5 s to the first trial, 10 s in all, in process at load 14 on two cores).
LONG_RUN = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "trials": 1000,
    "rig": {"friction": {}, "saturation": {}},
}


def test_a_stop_ends_the_event_streams_cleanly_and_queues_the_running_run_again(tmp_path):
    with live_service(tmp_path, workers=1, env={"ILCRC_SHUTDOWN_GRACE_S": "10"}) as svc:
        run_id = httpx.post(f"{svc.url}/api/runs", json={"spec": LONG_RUN}, timeout=30).json()["id"]
        seen: list[tuple[str, dict]] = []
        live = threading.Event()

        def follow() -> None:
            with httpx.stream("GET", f"{svc.url}/api/runs/{run_id}/events", timeout=120) as stream:
                for event in parse_sse(stream.iter_lines()):
                    seen.append(event)
                    live.set()

        reader = threading.Thread(target=follow)
        reader.start()
        assert live.wait(120), f"no progress from run {run_id}: {svc.log()[-2000:]}"
        asked = time.monotonic()
        code = svc.stop()
        stopped_in = time.monotonic() - asked
        reader.join(10)
        assert not reader.is_alive(), "the event stream is still open after the service stopped"
    assert code in (0, -signal.SIGTERM), svc.log()  # uvicorn re-raises the signal after its clean shutdown
    assert stopped_in < 10, f"the stop waited {stopped_in:.1f} s: for the open stream's grace time?"
    assert [kind for kind, _ in seen] == ["progress"] * len(seen), "a stop sends no closing event"
    log = svc.log()
    for sign in ("ERROR", "Traceback", "Cancel", "Exception in ASGI application"):
        assert sign not in log, f"{sign!r} in the log of a clean stop:\n{log}"
    assert f"runs {run_id} interrupted by the shutdown: queued again for the next start" in log, log
    with sqlite3.connect(svc.db_path) as db:
        row = db.execute("SELECT status, started_at, trials_done, error FROM runs WHERE id = ?", (run_id,)).fetchone()
        assert db.execute("SELECT count(*) FROM trials WHERE run_id = ?", (run_id,)).fetchone() == (0,)
    assert row == ("queued", None, 0, None)
