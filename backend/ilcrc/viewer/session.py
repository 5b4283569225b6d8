"""One browser tab: its GUI controls, its moving parts, and the trial it plays."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import viser

from .link import ViewRequest
from .marks import Bites
from .memory import TabMemory
from .moving_parts import MovingParts
from .placement import PlacedLabel, frame, place_labels
from .playback import Clock, Frames
from .projection import Camera
from .source import TrialCache

NO_RUNS = "(no finished runs)"
PANEL_INSET_PX = 10.0


class Session:
    """Per-client state. GUI callbacks run on viser's thread pool; `tick` on its event loop."""

    def __init__(
        self,
        client: viser.ClientHandle,
        cache: TrialCache,
        request: ViewRequest,
        *,
        compact: bool = False,
        memory: TabMemory | None = None,
        camera: Camera | None = None,
    ) -> None:
        """compact: a small (embedded) view, whose controls start folded away;
        memory: the playback settings this page's view had before it was reloaded;
        camera: the camera the view set on connecting (its labels are placed for it)."""
        self.client = client
        self.camera = camera or frame(800, 600)
        self.labels: list[PlacedLabel] = []
        self.tab = request.tab
        self._cache = cache
        self._lock = threading.RLock()
        self._runs: dict[str, dict[str, Any]] = {}
        self.frames: Frames | None = None
        self.clock = Clock(samples=1, dt=1.0)
        self._shown: int | None = None
        self._loaded_run: int | None = None
        self.frames_sent = 0
        self.moves = 0
        """How often the view's own Trial slider chose a trial (the page follows when this grows)."""
        self.autoplay = request.play
        """Whether a trial plays once shown: a view asked to start paused (`/play/0`) shows each trial still,
        from its first sample, until its Play button is pressed."""
        with client.atomic():
            client.gui.set_panel_label("ilcrc · view")
            self.parts = MovingParts(client.scene)
            self._build_gui(compact, memory or TabMemory.DEFAULT)
            self.parts.ghost.visible = bool(self.ghost_box.value)
            self._place_labels(np.empty((0, 3)))  # for a view with no run to show; each trial places them again
        self.refresh_runs(prefer=request.run)
        if self.run_id is not None:
            self.show(self.run_id, request.trial or 1)
        self._wire()

    # --- GUI -------------------------------------------------------------------------------

    def _build_gui(self, compact: bool, memory: TabMemory) -> None:
        gui = self.client.gui
        if compact:  # at the bottom right, as viser's sheet on a narrow canvas is: the camera is framed above it
            gui.main_panel.float(x=-PANEL_INSET_PX, y=-PANEL_INSET_PX)
        with gui.add_folder("ilcrc · gantry pick-and-place", expand_by_default=not compact):
            self._add_controls(gui, memory)

    def _add_controls(self, gui: viser.GuiApi, memory: TabMemory) -> None:
        self.run_menu = gui.add_dropdown("Run", (NO_RUNS,))
        self.trial_slider = gui.add_slider("Trial", min=1, max=2, step=1, initial_value=1)
        self.play_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
        self.speed_slider = gui.add_slider("Speed", min=0.25, max=4.0, step=0.25, initial_value=memory.speed)
        self.loop_box = gui.add_checkbox("Loop", initial_value=memory.loop)
        self.ghost_box = gui.add_checkbox("Compare with trial 1", initial_value=memory.ghost)
        self.status = gui.add_markdown("")
        self.legend = gui.add_markdown("", visible=False)
        self.refresh_button = gui.add_button("Refresh runs", icon=viser.Icon.REFRESH)

    def _wire(self) -> None:
        """Connect the controls, once the first trial is shown."""
        self.run_menu.on_update(lambda _: self._on_run())
        self.trial_slider.on_update(lambda _: self._on_trial())
        self.play_button.on_click(lambda _: self._on_play())
        self.speed_slider.on_update(lambda _: setattr(self.clock, "speed", float(self.speed_slider.value)))
        self.loop_box.on_update(lambda _: setattr(self.clock, "loop", bool(self.loop_box.value)))
        self.ghost_box.on_update(lambda _: self._on_ghost())
        self.refresh_button.on_click(lambda _: self.refresh_runs(prefer=self.run_id))

    def refresh_runs(self, *, prefer: int | None) -> None:
        """Re-read the finished runs into the run selector, keeping `prefer` selected if present."""
        runs = self._cache.list_runs()
        self._runs = {f"#{run['id']} {run['name']}": run for run in sorted(runs, key=lambda r: -int(r["id"]))}
        options = tuple(self._runs) or (NO_RUNS,)
        chosen = next((label for label, run in self._runs.items() if int(run["id"]) == prefer), options[0])
        self.run_menu.options = options
        self.run_menu.value = chosen  # type: ignore[misc]  # viser's handles declare `value` twice (props and input); the setter exists
        self.run_menu.disabled = not self._runs

    def memory(self) -> TabMemory:
        """This view's camera pose and playback settings, for its page's next reload."""
        camera = self.client.camera
        return TabMemory(
            position=TabMemory.vector(camera.position),
            look_at=TabMemory.vector(camera.look_at),
            speed=float(self.speed_slider.value),
            loop=bool(self.loop_box.value),
            ghost=bool(self.ghost_box.value),
        )

    @property
    def run_id(self) -> int | None:
        """Id of the run chosen in the selector."""
        run = self._runs.get(self.run_menu.value)
        return int(run["id"]) if run else None

    def _on_run(self) -> None:
        if self.run_id is not None and (self.frames is None or self._loaded_run != self.run_id):
            self.show(self.run_id, 1)

    def _on_trial(self) -> None:
        if self.run_id is not None and self.frames is not None and self.frames.signals.trial != self.trial_slider.value:
            self.show(self.run_id, int(self.trial_slider.value))
            self.moves += 1

    def shown(self) -> tuple[int, int] | None:
        """(run id, 1-based trial) on screen, or None before the first trial is loaded."""
        frames = self.frames
        return None if frames is None or self._loaded_run is None else (self._loaded_run, frames.signals.trial)

    def _on_ghost(self) -> None:
        with self._lock:
            self.parts.ghost.visible = bool(self.ghost_box.value)
            self._draw(self.clock.sample)

    def _on_play(self) -> None:
        playing = not self.clock.playing
        self.autoplay = self.autoplay or playing
        self.set_playing(playing)

    def set_playing(self, playing: bool) -> None:
        """Play or pause, and relabel the button."""
        self.clock.playing = playing
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

    # --- loading and playing -------------------------------------------------------------

    def show(self, run_id: int, trial: int) -> None:
        """Load trial `trial` (1-based) of run `run_id` and play it from its start (show its start, paused,
        while `autoplay` is off)."""
        try:
            signals = self._cache.get(run_id, trial)
            rigs = self._cache.rigs(run_id)
            before = rigs.before(signals.trial)
            bites = Bites.of(signals, rigs, None if before is None else self._cache.get(run_id, before))
            frames = Frames.of(signals, self._cache.get(run_id, 1), bites)
        except (LookupError, ValueError) as exc:
            self.client.add_notification("Cannot show this trial", str(exc), color="red", auto_close_seconds=5.0)
            return
        with self._lock:
            self.frames, self._loaded_run = frames, run_id
            self.clock = Clock(samples=signals.samples, dt=signals.dt)
            self.clock.speed = float(self.speed_slider.value)
            self.clock.loop = bool(self.loop_box.value)
            self.clock.playing = self.autoplay
            self._shown = 0
            self._draw(0)
        self.set_playing(self.autoplay)
        self._sync_controls(run_id, signals.trial, signals.trials)
        self.status.content = f"Trial {signals.trial} of {signals.trials} · MSE {signals.mse:.3g} m²"
        self.client.gui.set_panel_label(f"Trial {signals.trial} of {signals.trials} · view")
        self.parts.paths.draw(frames.reference, frames.tip)
        self._draw_marks(frames, rigs.marked)
        self._place_labels(frames.tip)

    def _draw_marks(self, frames: Frames, shown: bool) -> None:
        """The dots of where the rig bit in this trial, and their legend (for a run with friction or saturation)."""
        bites = frames.bites
        saturated, stalled = np.any(bites.saturated, axis=1), np.any(bites.stalled, axis=1)
        self.parts.marks.draw(frames.tip, saturated, stalled)
        limits = ", ".join(
            f"{axis.upper()} ±{limit:g}" for axis, limit in zip("xyz", bites.limits, strict=True) if limit
        )
        self.legend.content = (
            f"**Rig marks**  \n■ amber carriage and dots: the drive at its limit ({limits or 'none set'}), "
            f"{int(saturated.sum())} samples  \n● cyan ball and dots: friction holds an axis, "
            f"{int(stalled.sum())} samples"
        )
        self.legend.visible = shown

    def _place_labels(self, tip: np.ndarray) -> None:
        """The world labels, placed for this view's camera clear of each other and of the error label riding
        with the tool point along `tip` (the trial's scene path)."""
        self.labels = place_labels(self.camera, tip)
        for placed in self.labels:
            label = placed.label
            self.client.scene.add_label(label.name, label.text, position=placed.at, anchor=placed.anchor)

    def _sync_controls(self, run_id: int, trial: int, trials: int) -> None:
        label = next((label for label, run in self._runs.items() if int(run["id"]) == run_id), None)
        if label is not None and self.run_menu.value != label:
            self.run_menu.value = label  # type: ignore[misc]  # viser's handles declare `value` twice (props and input); the setter exists
        self.trial_slider.max = max(trials, 2)
        self.trial_slider.value = trial  # type: ignore[misc]  # viser's handles declare `value` twice (props and input); the setter exists

    def tick(self, wall: float) -> None:
        """Advance the clock by `wall` seconds and redraw if the sample changed."""
        with self._lock:
            sample = self.clock.advance(wall)
            if self.frames is not None and sample != self._shown:
                self._shown = sample
                self._draw(sample)

    def seek(self, sample: int) -> None:
        """Pause on `sample` (0-based) and show it."""
        with self._lock:
            self.set_playing(False)
            self.clock.seek(sample)
            self._shown = sample
            self._draw(sample)

    def _draw(self, sample: int) -> None:
        """Pose every moving part for `sample`, as one atomic update (caller holds the lock)."""
        frames = self.frames
        if frames is None:
            return
        parts = self.parts
        with self.client.atomic():
            parts.gantry.move(frames.tip[sample])
            if parts.ghost.visible:
                parts.ghost.move(frames.ghost[sample])
            parts.payload.position = tuple(frames.payload[sample])
            parts.conveyor.shift(frames.belt[sample])
            parts.error.text = f"e = {frames.error_mm[sample]:.2f} mm"
            parts.marks.show(bool(frames.bites.saturated[sample].any()), bool(frames.bites.stalled[sample].any()))
        self.frames_sent += 1
