"""The viewer against a real viser server in this process, with real engine signals."""

from __future__ import annotations

import time

import numpy as np
import pytest

from ilcrc.engine import RunResult
from ilcrc.viewer import ViewerHandle, layout
from ilcrc.viewer.placement import CAMERA_LOOK_AT, CAMERA_POSITION
from ilcrc.viewer.playback import Clock
from ilcrc.viewer.session import Session
from tests.support.studies import until

from .conftest import TRIALS

STATIC_NODES = [
    "/light/sky",
    "/ground",
    "/gantry/rails/left",
    "/gantry/rails/right",
    "/gantry/posts/p0",
    "/pick_station",
    "/conveyor/bed",
    "/labels/x",
    "/labels/y",
    "/labels/z",
]
CLIENT_NODES = [
    "/gantry/bridge",
    "/gantry/bridge/carriage",
    "/gantry/bridge/carriage/gripper",
    "/gantry/bridge/carriage/gripper/error",
    "/ghost/bridge/carriage/gripper",
    "/payload",
    "/conveyor/belt",
    "/conveyor/belt/slat00",
    "/paths/reference",
    "/paths/actual",
]


def tool_point(session: Session) -> np.ndarray:
    """Where the scene's bridge, carriage and gripper poses put the tool point."""
    gantry = session.parts.gantry
    return np.array(
        [gantry.bridge.position[0], gantry.carriage.position[1], gantry.bridge.position[2] + gantry.gripper.position[2]]
    )


def axes_y(result: RunResult, k: int) -> np.ndarray:
    """(N, 3) outputs of trial k (1-based), straight from the engine's result."""
    return np.stack([result.axes[a].y[k - 1, :, 0] for a in ("x", "y", "z")], axis=1)


def test_the_client_receives_the_whole_scene(connect) -> None:
    tab = connect("/")

    def missing() -> list[str]:
        names = {message.get("name") for message in tab.messages()}
        return [name for name in STATIC_NODES + CLIENT_NODES if name not in names]

    until(lambda: not missing(), timeout_s=30)


def test_the_scene_is_lit_without_an_environment_map(connect) -> None:
    """viser's default environment map is prefiltered for a view's first frame: 3.4 s and 6 CPU-s in a browser
    without a GPU (software WebGL). The view turns it off and lights the scene with a hemisphere light."""
    tab = connect("/")
    until(lambda: any(message.get("name") == "/light/sky" for message in tab.messages()), timeout_s=30)
    maps = [message for message in tab.messages() if message["type"] == "EnvironmentMapMessage"]
    assert maps and all(message["hdri_data"] is None for message in maps), maps


def test_each_frame_puts_the_carriage_at_the_trials_output(connect, result: RunResult) -> None:
    session = connect("/run/1/trial/3").session
    assert session.frames is not None and session.frames.signals.trial == 3
    y = axes_y(result, 3)
    expected = layout.HOME + layout.GAIN * y * (1.0, 1.0, -1.0)
    for sample in range(len(y)):
        session.seek(sample)
        # viser skips a pose update that np.allclose calls unchanged (rtol 1e-5): a few µm in the scene.
        np.testing.assert_allclose(tool_point(session), expected[sample], rtol=2e-5, atol=1e-8)
    error = np.linalg.norm([result.axes[a].e[2, -1, 0] for a in ("x", "y", "z")]) * 1e3
    assert session.parts.error.text == f"e = {error:.2f} mm"


def last_position(messages: list[dict], name: str) -> np.ndarray:
    """The last position the client was told for node `name`."""
    return np.array([m["position"] for m in messages if m["type"] == "SetPositionMessage" and m["name"] == name][-1])


def test_the_browser_gets_the_poses_the_server_set(connect) -> None:
    tab = connect("/run/1/trial/2")
    tab.session.seek(77)
    parts = (("/gantry/bridge", "bridge"), ("/gantry/bridge/carriage", "carriage"))

    def arrived() -> bool:
        messages = tab.messages()
        told = {m["name"] for m in messages if m["type"] == "SetPositionMessage"}
        return all(
            name in told
            and np.allclose(last_position(messages, name), getattr(tab.session.parts.gantry, part).position)
            for name, part in parts
        )

    until(arrived, timeout_s=30)


def test_playback_moves_poses_only_at_about_thirty_frames_a_second(connect, viewer: ViewerHandle) -> None:
    tab = connect("/run/1/trial/1")
    until(lambda: tab.session.frames_sent > 3, timeout_s=30)  # playing: the trial's scene is sent by now
    before, start = len(tab.messages()), tab.session.frames_sent
    until(lambda: tab.session.frames_sent >= start + 30, timeout_s=30)  # a second of frames at 30 a second
    until(lambda: len(tab.messages()) > before, timeout_s=30)
    played = {m["type"] for m in tab.messages()[before:]}
    assert played <= {"SetPositionMessage", "SceneNodeUpdateMessage"}
    assert viewer.frame_rate() > 15.0  # the ticker's own rate over its last two seconds


def test_a_view_asked_to_start_paused_shows_each_trial_still_until_play_is_pressed(connect) -> None:
    still = connect("/run/1/trial/2/play/0").session
    witness = connect("/run/1/trial/1").session  # a playing view: its frames say that the ticker ran
    assert not still.clock.playing and still.play_button.label == "Play"
    sent, start = still.frames_sent, witness.frames_sent
    until(lambda: witness.frames_sent >= start + 10, timeout_s=30)
    assert still.frames_sent == sent and still.clock.sample == 0  # the trial's first sample, still
    still.show(1, 3)
    assert still.frames.signals.trial == 3 and not still.clock.playing and still.play_button.label == "Play"
    still.play_button.value = True  # pressed
    assert still.clock.playing and still.play_button.label == "Pause"
    still.show(1, 4)
    assert still.frames.signals.trial == 4 and still.clock.playing


def test_the_payload_rides_from_pick_to_place_then_on_the_belt(connect) -> None:
    frames = connect("/run/1/trial/4").session.frames
    pick, place = layout.handover_samples(frames.signals.r[:, 2])
    assert 0 < pick < len(frames.tip) // 2 < place
    offset = np.array([0.0, 0.0, layout.PAYLOAD_SIZE / 2])
    np.testing.assert_allclose(frames.payload[pick:place], frames.tip[pick:place] - offset)
    assert np.all(frames.payload[:pick, :2] == layout.PICK_XY)
    assert np.all(np.diff(frames.payload[place:, 1]) < 0)


def test_the_controls_change_what_is_shown(connect, result: RunResult) -> None:
    session = connect("/run/1/trial/1").session
    session.trial_slider.value = 2
    assert session.frames.signals.trial == 2 and "Trial 2 of 4" in session.status.content

    session.ghost_box.value = True
    session.seek(60)
    ghost = session.parts.ghost
    assert ghost.visible
    first = layout.tip_positions(axes_y(result, 1))[60]
    np.testing.assert_allclose(ghost.bridge.position[0], first[0])
    assert abs(ghost.bridge.position[0] - session.parts.gantry.bridge.position[0]) > 1e-4

    session.play_button.value = True
    assert session.clock.playing and session.play_button.label == "Pause"
    session.speed_slider.value = 2.0
    session.loop_box.value = False
    assert session.clock.speed == 2.0 and not session.clock.loop

    session.run_menu.value = next(label for label in session.run_menu.options if label.startswith("#2 "))
    assert session.run_id == 2 and session.frames.signals.trial == 1 and session.trial_slider.value == 1
    assert session.trial_slider.max == TRIALS


def test_two_tabs_watch_different_runs(connect) -> None:
    one, two = connect("/run/1/trial/1").session, connect("/run/2/trial/4").session
    assert (one.run_id, one.frames.signals.trial) == (1, 1)
    assert (two.run_id, two.frames.signals.trial) == (2, 4)
    one.seek(50)
    two.seek(50)
    assert not np.allclose(tool_point(one), tool_point(two))


def test_an_unknown_run_falls_back_to_the_newest(connect) -> None:
    session = connect("/run/99/trial/1").session
    assert session.run_id == 2 and session.frames is not None


def test_an_unknown_trial_leaves_the_shown_one(connect) -> None:
    session = connect("/run/1/trial/2").session
    session.show(1, TRIALS + 1)
    assert session.frames.signals.trial == 2


@pytest.mark.parametrize("loop, expected", [(True, 10), (False, 199)])
def test_the_clock_loops_or_stops_at_the_end(loop: bool, expected: int) -> None:
    clock = Clock(samples=200, dt=0.01)
    clock.loop = loop
    assert clock.advance(2.1) == expected and clock.playing == loop


def test_the_clock_refuses_speeds_outside_its_range() -> None:
    with pytest.raises(ValueError, match="speed"):
        Clock(samples=200, dt=0.01).speed = 8.0


def test_a_view_reset_to_the_initial_camera_gets_its_own_again(connect) -> None:
    """A busy browser can apply viser's initial camera after the one the view set on connecting: the view sets
    its camera again when the browser reports the initial pose, and leaves any other pose to the user."""
    tab = connect("/run/1/trial/1")
    framed = tab.session.camera

    def sets() -> list[list[float]]:
        return [m["position"] for m in tab.messages() if m["type"] == "SetCameraPositionMessage" and not m["initial"]]

    until(lambda: len(sets()) == 1, timeout_s=30)
    tab.report_camera(CAMERA_POSITION, CAMERA_LOOK_AT)
    until(lambda: len(sets()) == 2, timeout_s=30)
    np.testing.assert_allclose(sets()[-1], framed.position)

    reported: list[np.ndarray] = []  # by a camera callback of the test's, registered after the view's
    tab.session.client.camera.on_update(lambda camera: reported.append(camera.position.copy()))
    moved = (1.5, -0.5, 1.2)
    tab.report_camera(moved, CAMERA_LOOK_AT)  # the user's own pose
    until(lambda: any(np.allclose(p, moved) for p in reported), timeout_s=30)
    assert np.allclose(tab.session.client.camera.position, moved)  # setting the camera would have changed it
    assert len(sets()) == 2


def test_a_reloaded_page_keeps_its_camera_and_settings(connect, viewer: ViewerHandle) -> None:
    first = connect("/run/1/trial/1/tab/page-1")
    first.session.speed_slider.value = 2.0
    first.session.ghost_box.value = True
    before = first.session.memory()
    first.close()
    deadline = time.monotonic() + 30.0
    while first.session in viewer.sessions().values() and time.monotonic() < deadline:
        time.sleep(0.02)
    second = connect("/run/1/trial/3/tab/page-1").session
    assert second.frames.signals.trial == 3 and second.memory() == before
    assert second.clock.speed == 2.0 and second.parts.ghost.visible
    assert connect("/run/1/trial/3/tab/page-2").session.speed_slider.value == 1.0
