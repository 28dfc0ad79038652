"""A contest live in MuJoCo's interactive viewer, the brains driving, in real time.

The contest is `contest.play` itself (of the creatures `contest.prepare` made ready): its
per-step callback copies each physics state into the viewer's own copy of the world
(`contest.build_world`, the same model) and paces the loop against the wall clock, so what is shown is exactly the contest that scores. The viewer
(`mujoco.viewer.launch_passive`) keeps its mouse controls (rotate, pan, zoom); the camera starts
framed on the cube and the nearer creature and follows them until the mouse moves it.

Keys (the viewer's own meanings in its simulation mode, which a passive viewer leaves unused):

    space       pause / resume
    right       one frame forward while paused
    - / =       half / double speed (1/16 to 4 times real time)
    backspace   restart the contest from the start

The overlay shows the legend (each creature's colour, name and distance to the cube), the time
and speed, the keys, and, once the contest ends, how it ended and the fitness of each side.
If the machine cannot keep up, the contest runs as fast as it can (the overlay says "behind").
"""

from __future__ import annotations

import math
import os
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from bestiary.contest import ContestConfig, ContestResult, build_world, play, prepare
from bestiary.genome.model import Genome
from bestiary.viz.render import PREFIXES, Framing, Scene

SPEEDS = (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1.0, 2.0, 4.0)  # the speeds - and = step through
FPS = 30.0  # viewer frames per second (syncs of the viewer)
KEYS = ("space\nright\n- / =\nbackspace", "pause / resume\none frame forward (paused)\nhalf / double speed\nrestart")
_SPACE, _RIGHT, _BACKSPACE, _MINUS, _EQUAL = 32, 262, 259, 45, 61  # GLFW key codes


class NoDisplay(RuntimeError):
    """There is no display to open a window on (or OpenGL refused one)."""


def display_problem() -> str | None:
    """Why no viewer window can open here, or None (a display is set)."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "no display to open the viewer on (DISPLAY is not set); use `bestiary contest ... --video` instead"
    return None


@dataclass(eq=False)
class _Controls:
    """What the keys asked for; written by the viewer's thread, read by the contest's."""

    paused: bool = False
    steps: int = 0  # frames to advance while paused
    speed: int = SPEEDS.index(1.0)
    restart: bool = False

    def key(self, code: int) -> None:
        """The viewer's key_callback."""
        if code == _SPACE:
            self.paused = not self.paused
        elif code == _RIGHT:
            self.steps += 1
        elif code == _MINUS:
            self.speed = max(0, self.speed - 1)
        elif code == _EQUAL:
            self.speed = min(len(SPEEDS) - 1, self.speed + 1)
        elif code == _BACKSPACE:
            self.restart = True

    @property
    def factor(self) -> float:
        return SPEEDS[self.speed]


class _Restart(Exception):
    """Backspace: start the contest again."""


class _Stop(Exception):
    """The window was closed or the frame budget is spent."""


def watch(a: Genome, b: Genome | None, config: ContestConfig = ContestConfig(), labels: Sequence[str] = (),
          frames: int | None = None, on_frame: Callable[[object, int], None] | None = None,
          keys: Sequence[int] = ()) -> ContestResult | None:  # fmt: skip
    """Show the contest of a and b (b None: a alone with the cube) in MuJoCo's viewer until its
    window is closed; the result of the last contest finished, or None.

    `frames` stops after that many viewer frames (for tests and demos); `on_frame(handle, k)`
    is called after frame k is handed to the viewer; `keys` are pressed (GLFW codes) one per
    frame from the first, as if typed. Raises NoDisplay without a display, ValueError if a
    creature cannot enter the contest (build_world's message).
    """
    import mujoco

    if problem := display_problem():
        raise NoDisplay(problem)
    world = build_world(a, b, config)  # the viewer's copy of the world: same model as the contest's
    model, data = world.model, world.data
    controls = _Controls()
    try:
        import glfw
        import mujoco.viewer

        with warnings.catch_warnings():  # GLFW warns, then returns False: one line is enough
            warnings.simplefilter("ignore")
            ready = glfw.init()
        if not ready:  # tried here, where a failure is seen (the viewer's thread would hang on it)
            raise NoDisplay(f"cannot open the viewer window (no X server answers on {os.environ.get('DISPLAY')})")

        handle = mujoco.viewer.launch_passive(model, data, key_callback=controls.key, show_left_ui=False,
                                              show_right_ui=False)  # fmt: skip
    except NoDisplay:
        raise
    except Exception as exc:  # GLFW cannot open a window: a display that is not there
        raise NoDisplay(f"cannot open the viewer window ({str(exc).strip() or type(exc).__name__})") from None
    scene = Scene.of(model)
    framing = Framing(scene)
    names = [labels[k] if k < len(labels) and labels[k] else PREFIXES[k] for k in range(len(scene.creatures))]
    view = _View(handle, model, data, scene, framing, controls, names, config, frames, on_frame, list(keys))
    try:
        return view.run(a, b)
    finally:
        handle.close()
        _wait_closed(handle)


def _wait_closed(handle: object, timeout: float = 10.0) -> None:
    """Let the viewer's thread end before the interpreter does (it crashes if cut short)."""
    for thread in threading.enumerate():
        if thread is not threading.current_thread() and thread.daemon and "_launch_internal" in thread.name:
            thread.join(timeout)


class _View:
    """The loop: contests driven frame by frame, the viewer synced and its overlay written."""

    def __init__(self, handle, model, data, scene: Scene, framing: Framing, controls: _Controls,
                 names: list[str], config: ContestConfig, frames: int | None, on_frame, keys: list[int]) -> None:  # fmt: skip
        self.handle, self.model, self.data = handle, model, data
        self.scene, self.framing, self.controls = scene, framing, controls
        self.names, self.config, self.frames, self.on_frame, self.keys = names, config, frames, on_frame, keys
        self.frame = 0
        self.camera_home: tuple[np.ndarray, float] | None = None
        self.result: ContestResult | None = None
        self.behind = False
        self.contest_data = data
        self.start_clock()

    # --- the contest's side ---

    def run(self, a: Genome, b: Genome | None) -> ContestResult | None:
        ready = prepare(a, self.config), None if b is None else prepare(b, self.config)  # once, for every restart
        while True:
            self.controls.restart = False
            self.start_clock()
            try:
                result = play(*ready, self.config, on_step=self.step)
            except _Restart:
                continue
            except _Stop:
                return self.result
            self.result = result
            try:
                self.linger(result)  # shows the end until the window closes or backspace
            except _Restart:
                continue
            except _Stop:
                return self.result

    def start_clock(self) -> None:
        self.wall0, self.sim0 = time.perf_counter(), 0.0
        self.last_sync = -math.inf
        self.step_until: float | None = None

    def step(self, model, data, step: int) -> None:
        """play's on_step: after each physics step, pace, obey the keys, show the state."""
        c = self.controls
        if c.restart:
            raise _Restart
        self.contest_data = data
        t = float(data.time)
        frame_time = 1.0 / FPS
        if self.step_until is not None:  # stepping one frame forward while paused
            if t < self.step_until:
                return
            self.step_until = None  # there: paused again, at this step
        if c.paused:
            while c.paused and c.steps == 0:
                self.show(data, paused=True)
                if c.restart:
                    raise _Restart
            if c.paused:
                c.steps -= 1
                self.step_until = t + frame_time * c.factor
                return
            self.wall0, self.sim0 = time.perf_counter(), t  # resumed: no racing to catch up
        # real time: simulated time runs at `factor` times the wall clock since the last (re)start
        now = time.perf_counter()
        ahead = (t - self.sim0) / c.factor - (now - self.wall0)
        self.behind = ahead < -0.25
        if self.behind:  # cannot keep up: forget the lag instead of racing to catch up
            self.wall0, self.sim0 = now, t
        if ahead > 0:
            time.sleep(min(ahead, frame_time))
        if time.perf_counter() - self.last_sync >= frame_time:
            self.show(data)

    def linger(self, result: ContestResult) -> None:
        """After the end: keep the last state and the result on screen."""
        while True:
            self.show(self.contest_data, ended=result)
            if self.controls.restart:
                raise _Restart

    # --- the viewer's side ---

    def show(self, data, paused: bool = False, ended: ContestResult | None = None) -> None:
        """Copy the contest's state into the viewer, write the overlay, sync one frame."""
        import mujoco

        handle, model = self.handle, self.model
        if not handle.is_running() or (self.frames is not None and self.frame >= self.frames):
            raise _Stop
        if self.keys:
            self.controls.key(self.keys.pop(0))
        if data is not self.data:
            with handle.lock():
                self.data.qpos[:] = data.qpos
                self.data.qvel[:] = data.qvel
                self.data.time = data.time
                mujoco.mj_forward(model, self.data)
        self.follow()
        handle.set_texts(self.texts(paused, ended))
        handle.sync()
        self.last_sync = time.perf_counter()
        self.frame += 1
        if self.on_frame is not None:
            self.on_frame(handle, self.frame)
        if paused or ended:
            time.sleep(1.0 / FPS)

    def follow(self) -> None:
        """Frame the cube and the nearer creature, unless the mouse has moved the camera."""
        cam = self.handle.cam
        if self.camera_home is not None:
            lookat, distance = self.camera_home
            if not (np.allclose(cam.lookat, lookat, atol=1e-6) and abs(cam.distance - distance) < 1e-6):
                return  # the user took the camera
        lookat, distance = self.framing.follow(self.model, self.data, 1.0 / FPS)
        with self.handle.lock():
            self.framing.apply(cam, lookat, distance)
        self.camera_home = (np.array(cam.lookat), float(cam.distance))

    def texts(self, paused: bool, ended: ContestResult | None) -> list[tuple]:
        """The overlay: legend with distances (top left), time and state (top right), keys (bottom left),
        and the result once the contest is over (top centre)."""
        import mujoco

        grid, font = mujoco.mjtGridPos, mujoco.mjtFontScale
        distances = self.scene.distances(self.model, self.data)
        colours = [_colour_name(c) for c in self.scene.colours]
        legend = "\n".join(f"{colours[k]} {PREFIXES[k]}: {name}" for k, name in enumerate(self.names))
        reach = "\n".join(f"{d:.2f} m to cube" for d in distances) if distances else ""
        state = "ended" if ended else "paused" if paused else "behind" if self.behind else "running"
        clock = f"{self.data.time:.2f} / {self.config.seconds:g} s\n{self.controls.factor:g} x  {state}"
        out = [(font.mjFONTSCALE_150, grid.mjGRID_TOPLEFT, legend, reach),
               (font.mjFONTSCALE_150, grid.mjGRID_TOPRIGHT, "time\nspeed", clock),
               (font.mjFONTSCALE_100, grid.mjGRID_BOTTOMLEFT, *KEYS)]
        if ended is not None:
            out.append((font.mjFONTSCALE_150, grid.mjGRID_BOTTOMRIGHT, *describe_result(ended, self.names)))
        return out


def describe_result(result: ContestResult, names: Sequence[str]) -> tuple[str, str]:
    """The end of a contest as overlay columns (labels, values): how it ended, each side's
    fitness (or why it is out), the winner."""
    ends = {"still": "both at rest" if not result.solo else "at rest", "time": "time up",
            "disqualified": "disqualified", "not-viable": "not viable", "cut": "cut"}  # fmt: skip
    left, right = ["ended"], [f"{ends.get(result.ended, result.ended)} after {result.sim_time:.2f} s"]
    for k, name in enumerate(names[: 1 if result.solo else 2]):
        why = result.disqualified[k]
        left.append(name)
        right.append(f"fitness {result.fitness[k]:.2f}" + (f" ({why})" if why else ""))
    if not result.solo and result.fitness[0] != result.fitness[1]:
        left.append("winner")
        right.append(names[0] if result.fitness[0] > result.fitness[1] else names[1])
    return "\n".join(left), "\n".join(right)


def _colour_name(rgb: Sequence[float]) -> str:
    """A word for a creature's colour (the viewer's text has one colour)."""
    r, g, b = rgb[:3]
    return "red" if r >= max(g, b) else "blue" if b >= g else "green"
