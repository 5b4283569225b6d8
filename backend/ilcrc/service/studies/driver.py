"""The service thread a kind of study runs on (`feeder.SweepFeeder`, `tuner.Tuner`): woken when a run ends
or a study is created, and every few seconds, it does one round over the running studies under the
driver's lock, the lock a cancel or delete takes too."""

from __future__ import annotations

import logging
import threading
from abc import ABC, abstractmethod

from sqlalchemy.orm import Session

from ..runner import JobManager

__all__ = ["StudyDriver"]


class StudyDriver(ABC):
    """Drives the running studies of one kind from one daemon thread; a subclass says what a round does."""

    thread_name = "ilcrc-studies"
    failure = "a round of the studies failed"
    """What the subclass's module logs when a round raises."""
    join_timeout = 5.0
    """Seconds `shutdown` waits for a round in progress."""

    def __init__(self, *, jobs: JobManager, max_active: int) -> None:
        self.jobs = jobs
        self.max_active = max_active
        self._lock = threading.RLock()  # one round, cancel or delete at a time: a cancel never misses a new run
        self._wake = threading.Event()
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._loop, name=self.thread_name, daemon=True)

    def start(self) -> None:
        """Listen for ended runs and go on with the studies a previous service left running."""
        self.jobs.on_finish(lambda _run_id: self._wake.set())
        self._thread.start()
        self._wake.set()

    def shutdown(self) -> None:
        self._closing.set()
        self._wake.set()
        self._thread.join(timeout=self.join_timeout)

    def created(self) -> None:
        """A study was stored: start it."""
        self._wake.set()

    def cancel(self, study_id: int) -> bool:
        """Stop the study and cancel its queued and running runs; False if it had already finished.
        (It opens its own write session inside the driver's lock: a caller holding the database's write
        lock while waiting for the driver's would deadlock with a driver waiting for the database.)"""
        with self._lock:
            return self.jobs.write(lambda session: self._cancel(session, study_id))

    @abstractmethod
    def delete(self, study_id: int, *, keep_runs: bool) -> None:
        """Cancel the study if it is running, then delete it, and its runs unless `keep_runs`."""

    @abstractmethod
    def _cancel(self, session: Session, study_id: int) -> bool:
        """running -> cancelled, and the study's active runs cancelled (in `session`); whether it was running."""

    @abstractmethod
    def _round(self) -> None:
        """One pass over the running studies (called under no lock: take `self._lock`)."""

    def _loop(self) -> None:
        while not self._closing.is_set():
            self._wake.wait(timeout=5.0)
            self._wake.clear()
            if self._closing.is_set():
                return
            try:
                self._round()
            except Exception:  # a bug in one round must not stop the studies: the next wake retries
                logging.getLogger(type(self).__module__).exception(self.failure)
