"""`bestiary watch`: MuJoCo's viewer with the brains driving, under a virtual X display (Xvfb).

`make test` installs Debian's xvfb when it is missing and it can (as root, as CI runs); without
Xvfb the viewer tests are skipped, saying so. Each viewer runs in a child process: a viewer
window belongs to its process for good.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.contest import ContestConfig, run_contest
from bestiary.genome.io import load
from bestiary.palette import CREATURE_RGBA
from bestiary.viz import watch

SCRIPT = Path(__file__).with_name("viewer_script.py")
SPACE, RIGHT, BACKSPACE, MINUS, EQUAL = 32, 262, 259, 45, 61


@pytest.fixture(scope="module")
def display():
    """A virtual X display (its DISPLAY value), for the tests of this module."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (Debian's xvfb; `make test` installs it as root)")
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    try:
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(10)


def _env(display: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    if display:
        env["DISPLAY"] = display
    return env


def _view(display: str, tmp_path: Path, frames: int, seconds: float, keys: tuple[int, ...] = ()):
    shot = tmp_path / "shot.png"
    done = subprocess.run([sys.executable, str(SCRIPT), str(frames), str(seconds), str(shot), *map(str, keys)],
                          env=_env(display), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1]), np.asarray(Image.open(shot).convert("RGB"))


def _near(image: np.ndarray, rgb, tolerance: int) -> int:
    return int((np.abs(image.astype(int) - rgb).max(axis=-1) <= tolerance).sum())


def test_the_viewer_shows_the_contest_and_its_result(display, tmp_path):
    out, image = _view(display, tmp_path, frames=45, seconds=0.5)
    assert out["ended"] == "time"  # the contest ran to its end inside the viewer
    expected = run_contest(load("example:reacher"), load("example:worm"), ContestConfig(seconds=0.5))
    assert out["fitness"] == pytest.approx(list(expected.fitness))  # the same contest as `bestiary contest`
    assert out["times"][-1] == pytest.approx(0.5, abs=0.01)
    assert image.std() > 20  # not blank
    cube = (np.array([0.95, 0.8, 0.2]) * 255).astype(int)
    assert _near(image, cube, 60) > 500  # the cube, lit
    for rgba in CREATURE_RGBA:  # both creatures
        hue = np.array(rgba[:3])
        shaded = image.astype(float) / np.maximum(image.max(axis=-1, keepdims=True), 1)
        assert (np.abs(shaded - hue / hue.max()).max(axis=-1) < 0.12).sum() > 100
    corner = image[:60, :300]  # the overlay's legend, white text on a dark panel
    assert (corner > 220).all(axis=-1).sum() > 50


def test_space_pauses_and_right_steps_one_frame(display, tmp_path):
    out, _ = _view(display, tmp_path, frames=12, seconds=2.0, keys=(0, SPACE, 0, 0, 0, RIGHT))
    times = out["times"]
    paused = times[2]
    assert times[2:6] == [paused] * 4  # no time passes while paused
    dt = ContestConfig().timestep
    assert times[-1] - paused == pytest.approx(math.ceil(1 / watch.FPS / dt) * dt)  # 1/30 s, in whole steps
    assert out["ended"] is None  # the contest never reached its end


def test_backspace_restarts_the_contest(display, tmp_path):
    out, _ = _view(display, tmp_path, frames=14, seconds=2.0, keys=(0,) * 10 + (BACKSPACE,))
    times = out["times"]
    assert times[9] > 0.1
    assert min(times[11:]) < times[9] / 2  # back near the start


def test_keys_set_the_speed_within_its_range():
    controls = watch._Controls()
    assert controls.factor == 1.0
    for _ in range(10):
        controls.key(MINUS)
    assert controls.factor == watch.SPEEDS[0] == 1 / 16
    for _ in range(10):
        controls.key(EQUAL)
    assert controls.factor == watch.SPEEDS[-1] == 4.0
    controls.key(SPACE)
    assert controls.paused
    controls.key(SPACE)
    assert not controls.paused


def test_watch_command_runs_a_solo_and_a_runs_champions_under_a_display(display, tmp_path):
    cmd = [sys.executable, "-m", "bestiary.cli", "watch"]
    done = subprocess.run(cmd + ["example:reacher", "--solo", "--seconds", "0.2", "--frames", "30"],
                          env=_env(display), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "ended: time up after 0.20 s; reacher" in done.stderr
    run = tmp_path / "run"  # two species (the default), generations 0 and 1
    made = CliRunner().invoke(app, ["evolve", "--population", "4", "--generations", "2", "--seconds", "0.3",
                                    "--out", str(run)])
    assert made.exit_code == 0, made.output
    done = subprocess.run(cmd + [str(run), "--gen", "0", "--seconds", "0.2", "--frames", "30"],
                          env=_env(display), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert re.search(r"; A gen 0 [0-9.]+, B gen 0 [0-9.]+$", done.stderr.strip()), done.stderr
    late = subprocess.run(cmd + [str(run), "--gen", "7"], env=_env(display), capture_output=True, text=True,
                          timeout=300)
    assert late.returncode == 1
    assert late.stderr.strip() == "error: --gen: 7 is outside the complete generations [0, 1]"


def test_without_a_display_watch_says_so_in_one_line():
    result = CliRunner(env={"DISPLAY": "", "WAYLAND_DISPLAY": ""}).invoke(
        app, ["watch", "example:reacher", "example:worm"])
    assert result.exit_code == 1
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: no display to open the viewer on")


def test_watch_command_errors_are_one_line():
    runner = CliRunner(env={"DISPLAY": ":0"})
    for args, words in ((["example:reacher"], "error: B: the opponent's genome file is missing"),
                        (["example:reacher", "example:worm", "--solo"], "error: --solo takes one genome"),
                        (["example:reacher", "--solo", "--gen", "2"], "error: --gen: is for a run directory"),
                        (["example:reacher", "--solo", "--seconds", "-1"], "error: --seconds: -1.0 is outside"),
                        (["example:worm", "example:reacher", "--task", "swim"], "error: --task swim takes one genome"),
                        (["example:worm", "--task", "fly"], "error: --task: 'fly' is not one of")):
        result = runner.invoke(app, ["watch", *args])
        assert result.exit_code == 2, (args, result.output)
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(words), (args, lines)


def test_a_creature_that_cannot_compete_is_one_line(tmp_path):
    from bestiary.genome.io import save
    from bestiary.genome.model import Connection, Genome, Node

    twin = Node(dimensions=(0.3, 0.1, 0.1))  # two rigid blocks grown into one place: not viable
    welded = Genome(nodes=(Node(dimensions=(0.3, 0.3, 0.3), connections=(
        Connection(child=1), Connection(child=1, orientation=(0.0, 0.0, 0.3)))), twin))
    save(welded, tmp_path / "welded.json")
    result = CliRunner(env={"DISPLAY": ":0"}).invoke(app, ["watch", str(tmp_path / "welded.json"), "--solo"])
    assert result.exit_code == 1
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cannot hold the contest: creature a: persistent")


def test_a_display_that_is_not_there_is_one_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "bestiary.cli", "watch", "example:reacher", "--solo"],
                          env=_env(":93"), capture_output=True, text=True, timeout=120)  # no X server at :93
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cannot open the viewer window"), lines
