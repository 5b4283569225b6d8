"""The job's body, run in a worker process: the engine run, reported over a pipe to the service."""

from __future__ import annotations

from multiprocessing.connection import Connection
from multiprocessing.synchronize import Event
from typing import Any

from pydantic import ValidationError

from ilcrc.engine import Cancelled, EngineError, run

from ..outcome import outcome_of

__all__ = ["run_job"]


def run_job(conn: Connection, spec: dict[str, Any], stop: Event) -> None:
    """Run `spec`; send ("progress", k, trials, mse) per trial, then one of ("done", Outcome),
    ("failed", msg) or ("cancelled",).

    If the service has gone, the next send fails and the worker ends.
    """
    try:
        result = run(
            spec, progress=lambda k, trials, mse: conn.send(("progress", k, trials, mse)), should_stop=stop.is_set
        )
        conn.send(("done", outcome_of(result)))
    except Cancelled:
        conn.send(("cancelled",))
    except (EngineError, ValidationError) as exc:
        conn.send(("failed", str(exc)))
    except Exception as exc:  # an engine bug fails this run only, with its message
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()
