"""Videos worth watching: size, legend, time and distances on screen, framing, montage."""

from __future__ import annotations

import math

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from bestiary import checks
from bestiary.cli import app
from bestiary.contest import ContestConfig, Recording, run_contest
from bestiary.genome.io import load
from bestiary.palette import CREATURE_RGBA
from bestiary.viz import render
from bestiary.viz.render import MAX_DISTANCE, MIN_DISTANCE, Framing, Scene, VideoOptions

SWATCH = [tuple(int(255 * c) for c in rgba[:3]) for rgba in CREATURE_RGBA]  # the legend's exact colours


@pytest.fixture(scope="module")
def record() -> Recording:
    record = Recording(fps=15)
    run_contest(load("example:reacher"), load("example:worm"), ContestConfig(seconds=1.0), record=record)
    return record


def _frames(path) -> list[np.ndarray]:
    with imageio.get_reader(path) as reader:
        return [np.asarray(f)[..., :3] for f in reader]


def _first(record: Recording, options: VideoOptions) -> np.ndarray:
    return next(render.render_frames(record.model, record.qpos[:1], options, record.times[:1]))


def _has(region: np.ndarray, rgb: tuple[int, int, int]) -> bool:
    return bool((np.abs(region.astype(int) - rgb).max(axis=-1) <= 2).any())


def test_mp4_and_gif_have_the_size_asked_for(record, tmp_path):
    mp4 = render.render_recording(record, tmp_path / "c.mp4", VideoOptions(width=320, height=240))
    frames = _frames(mp4)
    assert len(frames) == len(record.frames)
    assert frames[0].shape == (240, 320, 3)
    gif = render.render_recording(record, tmp_path / "c.gif", VideoOptions(width=200, height=150))
    assert Image.open(gif).size == (200, 150)


def test_larger_than_mujocos_offscreen_buffer_renders_at_that_size(record):
    assert record.model.vis.global_.offwidth < 800
    image = _first(record, VideoOptions(width=800, height=600))
    assert image.shape == (600, 800, 3)
    assert record.model.vis.global_.offwidth < 800  # the recording's model is left as it was


def test_the_legend_shows_each_creatures_colour_and_goes_with_the_flag(record):
    on = _first(record, VideoOptions(labels=("reacher", "worm")))
    off = _first(record, VideoOptions(legend=False, overlay=False))
    corner = (slice(0, 60), slice(0, 40))
    assert _has(on[corner], SWATCH[0]) and _has(on[corner], SWATCH[1])
    assert not _has(off[corner], SWATCH[0]) and not _has(off[corner], SWATCH[1])


def test_a_solo_legend_has_one_creature(record):
    solo = Recording(fps=15)
    run_contest(load("example:reacher"), None, ContestConfig(seconds=0.2), record=solo)
    image = _first(solo, VideoOptions())
    corner = (slice(0, 60), slice(0, 40))
    assert _has(image[corner], SWATCH[0]) and not _has(image[corner], SWATCH[1])


def test_a_longer_label_makes_a_wider_legend(record):
    def panel_width(image: np.ndarray) -> int:
        row = image[4, :, :].astype(int)  # inside the legend's dark panel, above the text
        plain = _first(record, VideoOptions(legend=False, overlay=False))[4, :, :].astype(int)
        changed = np.nonzero(np.abs(row - plain).max(axis=1) > 8)[0]
        return int(changed.max()) if len(changed) else 0

    short = panel_width(_first(record, VideoOptions(labels=("x", "y"), overlay=False)))
    long = panel_width(_first(record, VideoOptions(labels=("a creature with a long name", "y"), overlay=False)))
    assert 0 < short < long


def test_the_overlay_writes_the_time_and_the_distances(record):
    with_time = _first(record, VideoOptions(overlay=True))
    without = _first(record, VideoOptions(overlay=False))
    top_right = (slice(0, 24), slice(560, 640))
    white = (with_time[top_right] > 235).all(axis=-1)
    assert white.sum() > 20  # text
    assert not (without[top_right] > 235).all(axis=-1).any()
    # the distances lengthen the legend's lines
    assert (np.abs(with_time[:40, 60:200].astype(int) - without[:40, 60:200]).max(axis=-1) > 30).sum() > 50


def test_distances_are_those_the_contest_scores():
    last = {}

    def keep(model, data, step):
        last.update(model=model, qpos=data.qpos.copy())

    result = run_contest(load("example:reacher"), load("example:worm"), ContestConfig(seconds=0.5), on_step=keep)
    model = last["model"]
    data = mujoco.MjData(model)
    data.qpos[:] = last["qpos"]
    mujoco.mj_kinematics(model, data)
    assert Scene.of(model).distances(model, data) == pytest.approx(result.reach, abs=1e-5)


def test_the_camera_keeps_the_cube_and_the_nearer_creature_when_one_wanders_off(record):
    model, data = record.model, mujoco.MjData(record.model)
    data.qpos[:] = record.qpos[0]
    mujoco.mj_kinematics(model, data)
    scene = Scene.of(model)
    near_lookat, near_distance = Framing(scene).target(model, data)
    b_root = model.jnt_qposadr[model.joint("b/root").id]
    data.qpos[b_root] += 40.0  # b crawls 40 m away
    mujoco.mj_kinematics(model, data)
    points = scene.focus(model, data)
    assert np.abs(points[:, 0]).max() < 5.0  # b's boxes are no longer framed
    lookat, distance = Framing(scene).target(model, data)
    assert MIN_DISTANCE <= distance <= near_distance <= MAX_DISTANCE
    assert np.linalg.norm(lookat - scene.cube_centre(data)) < 2.0


def test_framing_distance_is_clamped(record):
    framing = Framing(Scene.of(record.model))
    assert framing.box(np.array([[0.0, 0, 0], [100.0, 0, 0]]))[1] == MAX_DISTANCE
    assert framing.box(np.array([[0.0, 0, 0], [0.01, 0, 0]]))[1] == MIN_DISTANCE


def test_a_follow_camera_moves_with_the_scene_and_a_still_one_does_not(record):
    model = record.model
    frames = record.qpos[[0, 0]].copy()
    frames[1, model.jnt_qposadr[model.joint("cube").id] + 1] += 1.0  # the cube pushed 1 m sideways
    for camera, moves in (("still", False), ("follow", True)):
        images = list(render.render_frames(model, frames, VideoOptions(camera=camera, legend=False,
                                                                                   overlay=False), times=[0.0, 5.0]))
        # the far corner is ground in both frames: it shifts only if the camera does
        corner = (slice(440, 480), slice(600, 640))
        moved = np.abs(images[0][corner].astype(int) - images[1][corner]).mean() > 1.0
        assert moved == moves, camera


def test_montage_tiles_contests_and_lasts_as_long_as_the_longest(record, tmp_path):
    short = Recording(fps=15)
    run_contest(load("example:reacher"), None, ContestConfig(seconds=0.4), record=short)
    clip = render.render_recording(short, tmp_path / "short.mp4", VideoOptions(width=160, height=120))
    out = render.montage([record, short, clip], tmp_path / "m.mp4", columns=3, titles=("one", "two", "three"),
                         tile=VideoOptions(width=160, height=120))
    frames = _frames(out)
    assert frames[0].shape == (120, 480, 3)
    assert len(frames) == math.floor(record.times[-1] * 30) + 1  # at 30 per second, from 15 per second
    tiles = [frames[-1][:, k * 160:(k + 1) * 160].astype(float) for k in range(3)]
    assert all(t.std() > 5 for t in tiles)  # each tile shows a scene
    assert np.abs(tiles[1] - tiles[2]).mean() < 12  # the same solo, rendered and read back from its file


def test_bad_sizes_and_options_say_what_is_wrong():
    assert render.parse_size("640x480") == (640, 480)
    for text, words in (("640", "not WIDTHxHEIGHT"), ("641x480", "width 641 is not an even number"),
                        ("16x480", "width 16"), ("640x9999", "height 9999")):
        with pytest.raises(ValueError, match=words):
            render.parse_size(text)
    with pytest.raises(checks.Invalid) as e:
        VideoOptions(camera="zoom", width=641)
    assert e.value.problems == [("width", "641 is not an even number in [32, 3840]"),
                                ("camera", "'zoom' is not one of still, follow")]


def test_contest_command_video_size_and_flags(tmp_path):
    out = tmp_path / "c.mp4"
    result = CliRunner().invoke(app, ["contest", "example:reacher", "example:worm", "--seconds", "0.3",
                                      "--video", str(out), "--size", "320x240", "--no-overlay"])
    assert result.exit_code == 0, result.output
    assert _frames(out)[0].shape == (240, 320, 3)
    bad = CliRunner().invoke(app, ["contest", "example:reacher", "example:worm", "--video", str(out),
                                   "--size", "320x241"])
    assert bad.exit_code == 2
    assert bad.output.strip().splitlines()[-1].startswith("error: --size: '320x241': height 241")
    assert len(bad.output.strip().splitlines()) == 1


def test_a_task_without_a_cube_frames_the_creature_and_shows_no_distance():
    swim = Recording(fps=15)
    run_contest(load("example:worm"), None, ContestConfig(seconds=0.3, task="swim"), record=swim)
    model = swim.model
    scene = Scene.of(model)
    assert scene.cube_geom < 0
    data = mujoco.MjData(model)
    data.qpos[:] = swim.qpos[-1]
    mujoco.mj_kinematics(model, data)
    assert scene.distances(model, data) == []
    lookat, _ = Framing(scene).target(model, data)
    assert np.linalg.norm(lookat - data.geom_xpos[scene.creatures[0]].mean(axis=0)) < 0.5
    with_overlay = _first(swim, VideoOptions(labels=("worm",)))
    legend_only = _first(swim, VideoOptions(labels=("worm",), overlay=False))
    rows = (slice(0, 30), slice(0, 200))  # the legend is the same: no distance to write
    assert np.array_equal(with_overlay[rows], legend_only[rows])
    assert _has(with_overlay[:60, :40], SWATCH[0])
