"""How often one run's spec is parsed and checked on its way from `POST /api/runs` to the Riccati solver.

    .venv/bin/python scripts/spec_walk.py                  # the checkout's backend/
    .venv/bin/python scripts/spec_walk.py OTHER/backend    # another tree, e.g. an old commit's

Submits the default three-axis spec (`{"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}`, with
`trials` 2 to keep it short) to the service's own app in this process, on a SQLite file in a temporary folder,
with an executor that hands each job, pickled and unpickled as the process pool's pipe does, to the pool
worker's own `run_job`. A profile hook counts the calls, in every thread, of: pydantic's parse of a RunSpec
(its model validator `_axes_given`, which every parse runs once), `problem.resolve`, `design.check_inputs`,
`design.weight_sizes` and `riccati.solve.dlqr`. Prints each count.
"""

from __future__ import annotations

import argparse
import collections
import pickle
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 2}


class InlineExecutor:
    """Runs each job in one thread, in submission order, through the pool worker's `run_job`."""

    def __init__(self) -> None:
        self.jobs: list[tuple[int, Any]] = []
        self.thread: threading.Thread | None = None

    def start(self, on_event: Any) -> None:
        self.on_event = on_event

    def submit(self, run_id: int, payload: Any) -> None:
        self.thread = threading.Thread(target=self._run, args=(run_id, pickle.dumps(payload)))
        self.thread.start()

    def _run(self, run_id: int, payload: bytes) -> None:
        from ilcrc.service.jobs import JobStarted
        from ilcrc.service.jobs.worker import event_of, run_job

        class Sink:
            def send(self, message: Any) -> None:
                if message[0] != "progress":
                    self.last = message

        sink, stop = Sink(), threading.Event()
        self.on_event(JobStarted(run_id))
        run_job(sink, pickle.loads(payload), stop)
        self.on_event(event_of(run_id, sink.last))

    def cancel(self, run_id: int) -> None:
        pass

    def shutdown(self) -> None:
        pass


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", nargs="?", type=Path, default=ROOT / "backend", help="the folder holding ilcrc/")
    args = parser.parse_args()
    sys.path.insert(0, str(args.source.resolve()))

    from fastapi.testclient import TestClient

    from ilcrc.engine import design, problem, spec
    from ilcrc.engine.riccati import solve
    from ilcrc.service.app import create_app
    from ilcrc.service.settings import Settings

    watched = {
        spec.RunSpec._axes_given.__code__: "pydantic parses of the RunSpec",
        problem.resolve.__code__: "problem.resolve",
        design.check_inputs.__code__: "design.check_inputs",
        design.weight_sizes.__code__: "design.weight_sizes",
        solve.dlqr.__code__: "riccati.solve.dlqr",
    }
    counts: collections.Counter[str] = collections.Counter()

    def profile(frame: Any, event: str, _arg: Any) -> None:
        if event == "call" and frame.f_code in watched:
            counts[watched[frame.f_code]] += 1

    executor = InlineExecutor()
    with tempfile.TemporaryDirectory() as folder:
        values = {
            "database_url": f"sqlite:///{Path(folder) / 'walk.db'}",
            "solutions_dir": Path(folder) / "solutions",
            "viewer_port": None,
            "workers": 1,
            "allowed_hosts": ["testserver"],
        }
        settings = Settings(**{k: v for k, v in values.items() if k in Settings.model_fields})
        with TestClient(create_app(settings, executor=executor), headers={"X-Requested-With": "ilcrc"}) as client:
            threading.setprofile(profile)
            sys.setprofile(profile)
            response = client.post("/api/runs", json={"spec": SPEC})
            response.raise_for_status()
            assert executor.thread is not None
            executor.thread.join(timeout=600)
            sys.setprofile(None)
            threading.setprofile(None)  # type: ignore[arg-type]
            run_id = response.json()["id"]
            deadline = time.monotonic() + 60
            while (status := client.get(f"/api/runs/{run_id}").json()["status"]) in ("queued", "running"):
                if time.monotonic() > deadline:
                    break
                time.sleep(0.05)
    print(f"POST /api/runs of {SPEC} (run {run_id}, {status}), in every thread:")
    for name in watched.values():
        print(f"  {counts[name]:>3}  {name}")
    return 0 if status == "done" else 1


if __name__ == "__main__":
    sys.exit(main())
