"""Friction and saturation in the motion (issue 18): the view marks the samples where the rig's saturation
and friction bite, derived from the stored u, y and the run's spec (by `engine.rig.replay.drive`, as the
run detail's rig signals are), checked against the engine's own signals of the drive
(`AxisResult.rig["applied"]`, `["acting"]`), which the view never reads."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from ilcrc.engine import RunResult, run
from ilcrc.viewer import ResultSource, ViewerHandle, start_viewer
from ilcrc.viewer.moving_parts import CARRIAGE_GREY, SATURATED_AMBER
from tests.support.studies import until

from .conftest import SPEC, Tab, wait_for_session

LIMITS = {"x": 1.7, "y": 4.6}
"""Just above what the references need (X 1.65, Y 4.49: a lower limit is refused), so that the learned input,
which also pushes through the friction, meets them in the later trials."""
RIG_SPEC = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "trials": 12,
    "rig": {"friction": {}},
    "axes": {
        "x": {"rig": {"friction": {}, "saturation": {"limit": LIMITS["x"]}}},
        "y": {"rig": {"friction": {}, "saturation": {"limit": LIMITS["y"]}}},
        "z": {},
    },
}
"""The tests' rig run: default friction on every axis, saturation on X and Y (tests/browser/test_view_marks.py
runs the same spec through the service)."""
DELAYED_LIMIT = 4.6
DELAYED_SPEC = {
    "scheme": {"mode": "rc", "models": 2, "error_path": "previous"},
    "trials": 8,
    "axes": {"y": {"rig": {"friction": {}, "delay": {"samples": 2}, "saturation": {"limit": DELAYED_LIMIT}}}},
}
"""A rig whose drive acts 2 samples after the controller: RC, whose delay line carries the previous trial's
u into the next; Y's learned input meets the limit from trial 6 on."""


@pytest.fixture(scope="module")
def rig_result() -> RunResult:
    return run(RIG_SPEC)


@pytest.fixture(scope="module")
def plain_result() -> RunResult:
    return run(SPEC)


@pytest.fixture(scope="module")
def delayed_result() -> RunResult:
    return run(DELAYED_SPEC)


@pytest.fixture(scope="module")
def rig_viewer(rig_result: RunResult, plain_result: RunResult, delayed_result: RunResult) -> Iterator[ViewerHandle]:
    runs = {1: ("rig", rig_result), 2: ("plain", plain_result), 3: ("delayed", delayed_result)}
    handle = start_viewer(ResultSource(runs), port=0)
    yield handle
    handle.stop()


@pytest.fixture
def open_tab(rig_viewer: ViewerHandle) -> Iterator:
    tabs: list[Tab] = []

    def open_one(path: str) -> Tab:
        before = set(rig_viewer.sessions())
        tabs.append(Tab(rig_viewer.port, path))
        tabs[-1].session = wait_for_session(rig_viewer, before)
        return tabs[-1]

    yield open_one
    for tab in tabs:
        tab.close()


def test_the_marked_samples_are_those_where_the_drive_is_at_its_limit(open_tab, rig_result: RunResult) -> None:
    marked = 0
    for k in range(1, RIG_SPEC["trials"] + 1):
        bites = open_tab(f"/run/1/trial/{k}").session.frames.bites
        for i, name in enumerate("xyz"):
            applied = rig_result.axes[name].rig["applied"][k - 1, :, 0]
            limit = LIMITS.get(name)
            at_limit = np.abs(applied) >= limit if limit else np.zeros_like(applied, dtype=bool)  # clip gives ±limit
            np.testing.assert_array_equal(bites.saturated[:, i], at_limit, err_msg=f"trial {k}, axis {name}")
            clipped = rig_result.axes[name].rig["saturated"][k - 1]  # the engine's fraction of samples clipped
            assert np.mean(bites.saturated[:, i]) == pytest.approx(clipped, abs=1e-12), (k, name)
            marked += int(at_limit.sum())
    assert marked >= 10  # the drive does meet its limits in this run


def test_with_a_delay_the_marks_are_where_the_delayed_drive_is_at_its_limit(open_tab, delayed_result) -> None:
    axis = delayed_result.axes["y"]
    marked = moved = stalls = 0
    for k in range(1, DELAYED_SPEC["trials"] + 1):
        bites = open_tab(f"/run/3/trial/{k}").session.frames.bites
        at_limit = np.abs(axis.rig["applied"][k - 1, :, 0]) >= DELAYED_LIMIT
        np.testing.assert_array_equal(bites.saturated[:, 1], at_limit, err_msg=f"trial {k}")
        assert np.mean(bites.saturated[:, 1]) == pytest.approx(axis.rig["saturated"][k - 1], abs=1e-12), k
        assert not bites.saturated[:, [0, 2]].any() and bites.limits == (None, DELAYED_LIMIT, None)
        stalled = bites.stalled[:, 1]  # the delayed drive's output within the friction the engine applied
        assert np.all(np.abs(axis.rig["applied"][k - 1, stalled, 0]) <= np.abs(axis.rig["acting"][k - 1, stalled, 0]))
        marked, stalls = marked + int(at_limit.sum()), stalls + int(stalled.sum())
        moved += int(np.sum(at_limit != (np.abs(axis.u[k - 1, :, 0]) >= DELAYED_LIMIT)))
    assert marked >= 30  # the drive meets its limit in the later trials
    assert moved > 0  # where the controller's own u(i) is at the limit is not where the drive is
    assert stalls > 0  # trial 2's friction holds Y


def test_a_stall_is_marked_where_friction_matches_the_drive(open_tab, rig_result: RunResult) -> None:
    bites = open_tab("/run/1/trial/1").session.frames.bites
    assert bites.stalled.sum() >= 50  # trial 1 has not learned to push through the friction yet
    for i, name in enumerate("xyz"):
        axis = rig_result.axes[name]
        stalled = bites.stalled[:, i]
        friction = np.abs(axis.rig["acting"][0, :, 0])  # no disturbance in this spec: acting is the friction
        drive = np.abs(axis.rig["applied"][0, :, 0])
        assert np.all(drive[stalled] <= friction[stalled] + 1e-12), name
        speed = np.abs(np.diff(axis.y[0, :, 0], prepend=axis.y[0, 0, 0]))
        reference = np.abs(np.diff(axis.r[:, 0], prepend=axis.r[0, 0]))
        assert np.all(speed[stalled] < reference[stalled]), name


def test_the_carriage_turns_amber_while_the_drive_is_at_its_limit(open_tab) -> None:
    session = open_tab(f"/run/1/trial/{RIG_SPEC['trials']}").session
    saturated = np.flatnonzero(session.frames.bites.saturated.any(axis=1))
    stalled = np.flatnonzero(session.frames.bites.stalled.any(axis=1))
    free = np.flatnonzero(~(session.frames.bites.saturated.any(axis=1) | session.frames.bites.stalled.any(axis=1)))
    assert len(saturated) and len(stalled)
    plate, ball = session.parts.gantry.plate, session.parts.marks.stall
    session.seek(int(saturated[0]))
    assert tuple(plate.color) == SATURATED_AMBER
    session.seek(int(free[0]))
    assert tuple(plate.color) == CARRIAGE_GREY and not ball.visible
    session.seek(int(stalled[0]))
    assert ball.visible
    assert f"{len(saturated)} samples" in session.legend.content and session.legend.visible
    assert f"{len(stalled)} samples" in session.legend.content and "X ±1.7, Y ±4.6" in session.legend.content


def test_the_dots_mark_where_the_rig_bit_and_nothing_marks_a_plain_run(open_tab) -> None:
    tab = open_tab("/run/1/trial/1")

    def clouds() -> dict[str, dict]:
        return {m["name"]: m for m in tab.messages() if m["type"] == "PointCloudMessage"}

    until(lambda: "/marks/stalled" in clouds(), timeout_s=30)  # the trial's marks, sent in one go
    assert "/marks/saturated" not in clouds()  # trial 1 never reaches the limits
    plain = open_tab("/run/2/trial/1").session
    assert not plain.frames.bites.any and not plain.legend.visible


class OldStore(ResultSource):
    """A store whose run 1 has a spec this engine no longer accepts (a field since renamed)."""

    def spec(self, run_id: int) -> dict:
        return {**super().spec(run_id), "rig": {"friction": {"coulomb_v": 0.2}}}


def test_a_stored_spec_the_engine_no_longer_accepts_shows_without_marks(plain_result: RunResult) -> None:
    handle = start_viewer(OldStore({1: ("old", plain_result)}), port=0)
    tab = Tab(handle.port, "/run/1/trial/2")
    try:
        session = wait_for_session(handle, set())
        assert session.shown() == (1, 2) and not session.frames.bites.any and not session.legend.visible
    finally:
        tab.close()
        handle.stop()
