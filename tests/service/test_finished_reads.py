"""The memory of finished runs' encoded bodies stays within its bound and keeps only done runs."""

from __future__ import annotations

import json

from ilcrc.service.finished_reads import FinishedReads
from ilcrc.service.models import Run, RunStatus


def _run(run_id: int, status: str = RunStatus.done) -> Run:
    return Run(id=run_id, status=status)


def _reader(payload: dict, calls: list[int]):
    def read() -> dict:
        calls.append(1)
        return payload

    return read


def test_a_done_run_is_encoded_once_and_a_running_one_every_time():
    reads = FinishedReads(max_bytes=1 << 20)
    calls: list[int] = []
    for _ in range(3):
        body = reads.response(_run(1), "metrics", _reader({"mse": [1.0, 0.5]}, calls)).body
    assert json.loads(body) == {"mse": [1.0, 0.5]} and len(calls) == 1
    for _ in range(3):
        reads.response(_run(2, RunStatus.running), "metrics", _reader({"mse": []}, calls))
    assert len(calls) == 4


def test_the_least_recently_read_bodies_go_first_when_the_bound_is_reached():
    payload = {"x": "a" * 100}
    size = len(json.dumps(payload, separators=(",", ":")))
    reads = FinishedReads(max_bytes=3 * size)
    calls: list[int] = []
    for run_id in (1, 2, 3):
        reads.response(_run(run_id), "metrics", _reader(payload, calls))
    reads.response(_run(1), "metrics", _reader(payload, calls))  # 1 is now the most recent
    reads.response(_run(4), "metrics", _reader(payload, calls))  # 2 makes room
    assert len(calls) == 4
    reads.response(_run(1), "metrics", _reader(payload, calls))
    reads.response(_run(2), "metrics", _reader(payload, calls))
    assert len(calls) == 5


def test_forget_drops_every_body_of_a_run_and_a_zero_bound_keeps_nothing():
    reads = FinishedReads(max_bytes=1 << 20)
    calls: list[int] = []
    reads.response(_run(1), "metrics", _reader({}, calls))
    reads.response(_run(1), "trial 1", _reader({}, calls))
    reads.forget(1)
    reads.response(_run(1), "metrics", _reader({}, calls))
    assert len(calls) == 3
    off = FinishedReads(max_bytes=0)
    off.response(_run(1), "metrics", _reader({}, calls))
    off.response(_run(1), "metrics", _reader({}, calls))
    assert len(calls) == 5
