"""The two tasks that came through the seam, each one file and one registry line: jump (the
height the lowest point reaches, followed by the compiled loop every step) and follow (a light
the loop moves along the task's path; the mean speed toward it)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary import tasks
from bestiary.genome.model import Genome, Node
from bestiary.tasks import follow
from bestiary.world import track
from bestiary.world.loop import ACTIVE

BOX = Genome(nodes=(Node(dimensions=(0.4, 0.3, 0.2)),))


def test_jump_scores_the_highest_its_lowest_corner_rose():
    world = C.build_world(BOX, None, C.ContestConfig(task="jump"), visual=False)
    m, d = world.model, world.data
    c = world.creatures[0]
    d.qpos[c.qpos.start + 2] += 0.4  # held 0.4 m up, turned: it falls, lands and rests
    d.qpos[c.qpos.start + 3 : c.qpos.start + 7] = [np.cos(0.3), np.sin(0.3), 0.0, 0.0]
    mujoco.mj_forward(m, d)
    lowest = float(world.corners(0)[..., 2].min())
    assert lowest > 0.3
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, 1)
    assert world.tracked()[0, 0] == pytest.approx(lowest, abs=1e-12)  # the lowest corner of the turned box
    world.ticker.advance(ACTIVE, 1, 400)  # 1.6 s: fallen and landed
    assert world.corners(0)[..., 2].min() < 0.01
    assert world.tracked()[0, 0] == pytest.approx(lowest, abs=1e-12)  # the highest it was, kept


def test_a_box_at_rest_jumps_nothing():
    result = C.solo(BOX, C.ContestConfig(task="jump", seconds=2.0))
    assert result.disqualified == (None, None) and 0.0 <= result.distance[0] < 1e-3


def test_the_loop_moves_the_light_along_the_path_and_the_photosensors_see_it():
    config = C.ContestConfig(task="follow", seconds=1.0)
    world = C.build_world(BOX, None, config, visual=False)
    light = world.target_body
    assert world.model.body(light).name == follow.LIGHT and world.model.body_mocapid[light] >= 0
    path = tasks.get("follow").path(config)
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, 101)
    assert np.allclose(world.data.mocap_pos[world.model.body_mocapid[light]], path[100], atol=1e-12)
    sensed = world.brains[0].sensors[0, 9:12]  # the first colour: the unit direction to the light, part frame
    rot = world.data.xmat[world.creatures[0].root].reshape(3, 3)
    toward = world.data.xpos[light] - world.data.xpos[world.creatures[0].root]
    assert np.allclose(rot @ sensed, toward / np.linalg.norm(toward), atol=0.02)  # sensed at the last brain update


def test_the_travel_toward_the_light_is_summed_step_by_step():
    world = C.build_world(BOX, None, C.ContestConfig(task="follow", seconds=1.0), visual=False)
    ticker, d = world.ticker, world.data
    root = world.creatures[0].root
    target = d.xpos[world.target_body].copy()
    start = d.subtree_com[root].copy()
    ticker.start()
    expected = 0.0
    previous = start.copy()
    for step, com in enumerate([start, start + [0.1, 0.0, 0.0], start + [0.1, 0.2, 0.0], start + [0.0, 0.2, 0.0]]):
        d.subtree_com[root] = com  # the centre of mass moved by hand, the kinematics otherwise as they are
        track.follow(ticker.buf, ticker.cf, ticker.ci, 0, ticker.I, ticker.F, ticker.S, step)
        if step:
            u = (target - previous) / np.linalg.norm(target - previous)
            expected += float((com - previous) @ u)
        previous = com.copy()
    assert world.tracked()[0, 1] == pytest.approx(expected, abs=1e-12)
    assert expected != 0.0


def test_a_creature_that_stays_put_goes_nowhere_toward_the_light():
    result = C.solo(BOX, C.ContestConfig(task="follow", seconds=2.0))
    assert result.disqualified == (None, None) and abs(result.distance[0]) < 1e-3 and result.fitness[0] < 1e-3
