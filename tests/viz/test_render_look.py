"""Videos lit and framed like the viewer (issue 28 item 5): the world's sun lights a video as it
lights `bestiary watch` (a video used to show the ground by the headlight alone, three times
darker), and the camera puts the cube and the creatures in the middle of the frame, filling it."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig, Recording, run_contest
from bestiary.genome.io import load
from bestiary.viz import render
from bestiary.viz.render import FILL, Framing, Scene, VideoOptions

BARE = dict(legend=False, overlay=False)


@pytest.fixture(scope="module")
def record() -> Recording:
    """The contest of `bestiary contest example:legs_many example:worm --seconds 2 --video x.mp4`."""
    record = Recording(fps=30)
    run_contest(load("example:legs_many"), load("example:worm"), ContestConfig(seconds=2.0), record=record)
    return record


def _first(record: Recording, options: VideoOptions) -> np.ndarray:
    """The first frame of the video, its still camera framing the whole recording."""
    return next(render.render_frames(record.model, record.qpos, options, record.times))


def test_a_frame_is_lit_by_the_sun(record):
    image = _first(record, VideoOptions(**BARE)).astype(float)
    assert image.mean() > 90, image.mean()  # the headlight alone: about 36
    ground = image[int(0.85 * image.shape[0]):, :]  # the near ground, below everything
    assert ground.mean() > 90, ground.mean()
    assert ground.std() > 5  # its checkers show


def test_posing_a_frame_points_the_lights(record):
    model, data = record.model, mujoco.MjData(record.model)
    render.pose(model, data, record.qpos[0])
    assert model.nlight >= 1
    assert np.linalg.norm(data.light_xdir, axis=1) == pytest.approx(1.0)  # mj_kinematics alone leaves them 0


def _projected(model: mujoco.MjModel, points: np.ndarray, lookat: np.ndarray, distance: float,
               aspect: float) -> np.ndarray:
    """(n, 2) the points in the frame as MuJoCo's own camera sees them (its GL camera after
    mjv_updateScene), from -1 to 1 left to right and bottom to top."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    camera = mujoco.MjvCamera()
    Framing(Scene.of(model)).apply(camera, lookat, distance)
    scene = mujoco.MjvScene(model, maxgeom=1000)
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
    gl = scene.camera[0]  # the left eye: a mono frame is drawn from between the two eyes
    forward, up = np.array(gl.forward), np.array(gl.up)
    right = np.cross(forward, up)
    rel = points - (np.array(scene.camera[0].pos) + np.array(scene.camera[1].pos)) / 2
    depth = rel @ forward
    tan_y = (gl.frustum_top - gl.frustum_bottom) / 2 / gl.frustum_near
    assert math.degrees(2 * math.atan(tan_y)) == pytest.approx(model.vis.global_.fovy)
    return np.stack([(rel @ right) / depth / (tan_y * aspect), (rel @ up) / depth / tan_y], axis=1)


@pytest.mark.parametrize("width, height", [(640, 480), (1280, 720), (320, 240)])
def test_the_still_camera_centres_the_scene_and_fills_the_frame(record, width, height):
    model, data = record.model, mujoco.MjData(record.model)
    scene = Scene.of(model)
    points = np.concatenate([render._at(model, data, q, scene) for q in record.qpos])
    lookat, distance = Framing(scene, width / height, float(model.vis.global_.fovy)).box(points)
    xy = _projected(model, points, lookat, distance, width / height)
    low, high = xy.min(axis=0), xy.max(axis=0)
    assert np.abs((low + high) / 2).max() < 0.02, (low, high)  # centred in the frame
    assert (high - low).max() == pytest.approx(2 * FILL, abs=0.02)  # filling 80 % of its width or height
    assert np.all(np.abs(xy) <= FILL + 0.01)  # nothing framed outside it


def _hue(image: np.ndarray, rgb, tolerance: float = 0.12) -> np.ndarray:
    """Where the image shows a shade of `rgb` (lit or in shadow)."""
    shade = image.astype(float) / np.maximum(image.max(axis=-1, keepdims=True), 1)
    hue = np.asarray(rgb[:3], float)
    return (np.abs(shade - hue / hue.max()).max(axis=-1) < tolerance) & (image.max(axis=-1) > 40)


def test_the_creatures_and_the_cube_sit_in_the_middle_of_the_video(record):
    """In the pixels themselves: the bounding box of the red and blue creatures and the yellow
    cube is centred and spans most of the frame (it used to fill 60 % of the width and leave
    the bottom third of the frame empty ground)."""
    from bestiary.palette import CREATURE_RGBA

    model = record.model
    image = _first(record, VideoOptions(**BARE))
    cube = model.geom_rgba[Scene.of(model).cube_geom]
    mask = _hue(image, cube) | _hue(image, CREATURE_RGBA[0]) | _hue(image, CREATURE_RGBA[1])
    rows, columns = np.nonzero(mask)
    assert len(rows) > 2000
    height, width = mask.shape
    top, bottom, left, right = (np.percentile(rows, 0.5), np.percentile(rows, 99.5), np.percentile(columns, 0.5),
                                np.percentile(columns, 99.5))
    assert abs((left + right) / 2 - width / 2) < 0.06 * width, (left, right)
    assert abs((top + bottom) / 2 - height / 2) < 0.08 * height, (top, bottom)
    assert (right - left) / width > 0.7, (left, right)
    assert bottom > 0.6 * height  # the bottom 40 % is not empty ground


def test_the_viewer_frames_as_the_video_does(record):
    """`bestiary watch` frames with the same Framing: its window's 4:3 and MuJoCo's field of view."""
    model, data = record.model, mujoco.MjData(record.model)
    render.pose(model, data, record.qpos[0])
    scene = Scene.of(model)
    viewer = Framing(scene).target(model, data)
    video = Framing(scene, 640 / 480, float(model.vis.global_.fovy)).target(model, data)
    assert np.allclose(viewer[0], video[0]) and viewer[1] == pytest.approx(video[1])
