"""What the 3D view reads: finished runs and trial signals, straight from the store (read only)."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session, sessionmaker

from . import repository as repo

__all__ = ["StoreSource"]


class StoreSource:
    """`list_runs()`, `trial(run_id, k)` and `spec(run_id)` as docs/api.md's viewer interface asks (k 1-based)."""

    def __init__(self, sessions: sessionmaker[Session]) -> None:
        self._sessions = sessions

    def list_runs(self) -> list[dict[str, Any]]:
        """Finished (done) runs: id, name, status, trials."""
        with self._sessions() as session:
            return repo.finished_runs(session)

    def trial(self, run_id: int, k: int) -> dict[str, Any]:
        """The body of `GET /api/runs/{run_id}/trials/{k}`; NotFound (a LookupError) if not stored."""
        with self._sessions() as session:
            return repo.read_trial(session, run=repo.get_run(session, run_id=run_id), k=k)

    def spec(self, run_id: int) -> dict[str, Any]:
        """The run's spec as stored; NotFound (a LookupError) for an unknown run."""
        with self._sessions() as session:
            return dict(repo.get_run(session, run_id=run_id).spec)
