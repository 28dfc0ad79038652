"""Contacts evolution cannot cheat (issue 7 item 3; evidence in benchmarks/PHYSICS.md, section 5).

Static friction holds below the Coulomb limit (no creep), a part pressed as hard as a motor can
press it does not sink, and nothing thrown as fast as the guards allow passes through the cube
or stays under the ground. Each test fails with MuJoCo's default contact settings (what main
used before) and passes with build.CONTACTS, at 1, 2 and 4 ms (the default, and the refinements
benchmarks/convergence.py compares it with).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig
from bestiary.tasks import cube as cubes
from bestiary.world import build

TIMESTEPS = tuple(sorted({0.001, 0.002, ContestConfig().timestep, 0.004}))  # the default, and 1, 2 and 4 ms
# The hardest a motor presses a part: its armature alone limits a joint to MAX_JOINT_ACCEL
# (rad/s^2), i.e. this many m/s^2 half a metre from the joint.
MOTOR_PRESS = 0.5 * build.MAX_JOINT_ACCEL


def _box_world(kit, edge: float, dt: float, position) -> tuple:
    world = kit.scene(kit.box((edge, edge, edge)), config=ContestConfig(timestep=dt))
    kit.set_root(world, 0, position)
    mujoco.mj_forward(world.model, world.data)
    return world, world.model, world.data, world.creatures[0]


def _slide_speed(kit, dt: float, push, seconds: float = 2.0, window: float = 1.0, height: float = 0.3) -> float:
    """Mean speed (m/s) over the last `window` s of a box (0.3 x 0.3 x `height` m: 27 kg by
    default) on the ground, pushed horizontally through its centre, away from the cube, by
    push(t) x its Coulomb limit for `seconds`."""
    world = kit.scene(kit.box((0.3, 0.3, height)), config=ContestConfig(timestep=dt))
    kit.set_root(world, 0, (-2.0, 0.0, 0.5 * height))
    m, d, box = world.model, world.data, world.creatures[0]
    mujoco.mj_forward(m, d)
    for _ in range(round(0.3 / dt)):  # settle
        mujoco.mj_step(m, d)
    limit = build.FRICTION * box.mass * build.GRAVITY
    steps, start = round(seconds / dt), round((seconds - window) / dt)
    for i in range(steps):
        if i == start:
            x0 = d.xpos[box.root, 0]
        d.xfrc_applied[box.root, 0] = -push(i * dt) * limit
        mujoco.mj_step(m, d)
    return abs(d.xpos[box.root, 0] - x0) / window


@pytest.mark.parametrize("dt", TIMESTEPS)
def test_static_friction_holds_a_box_pushed_at_nine_tenths_of_its_coulomb_limit(kit, dt):
    assert _slide_speed(kit, dt, lambda t: 0.9) <= 1e-3  # m/s (MuJoCo's defaults: 4.2 mm/s)


@pytest.mark.parametrize("dt", TIMESTEPS)
def test_a_lopsided_zero_mean_push_does_not_ratchet_a_box_along(kit, dt):
    def lopsided(t: float) -> float:  # +0.99 for a quarter second, -0.33 for three quarters
        return 0.99 if t % 1.0 < 0.25 else -0.33

    assert _slide_speed(kit, dt, lopsided, seconds=3.0, window=2.0) <= 3e-4  # MuJoCo defaults: 0.6 mm/s; pyramidal cones 0.18


@pytest.mark.parametrize("dt", TIMESTEPS)
def test_a_box_pushed_beyond_its_coulomb_limit_still_slides(kit, dt):
    # stiffer friction must not be more friction: at 1.1 x the limit it accelerates at 0.1 g,
    # a mean speed of 1.5 s x 0.1 g over the last second of two (a flat box: a cube pushed
    # through its centre that hard tips over at mu = 1)
    speed = _slide_speed(kit, dt, lambda t: 1.1, height=0.1)
    assert speed == pytest.approx(1.5 * 0.1 * build.GRAVITY, rel=0.1)


@pytest.mark.parametrize("dt", TIMESTEPS)
def test_a_skidding_part_stops_where_coulomb_says_and_barely_hops(kit, dt):
    # MuJoCo's convex contacts turn some sliding into normal motion, the more so the stiffer
    # the contact is against the timestep (a world time constant of 4 ms: a 5 cm hop)
    speed = 2.0
    world = kit.scene(kit.box((0.3, 0.3, 0.1)), config=ContestConfig(timestep=dt))
    kit.set_root(world, 0, (-2.0, 0.0, 0.05))
    m, d, box = world.model, world.data, world.creatures[0]
    mujoco.mj_forward(m, d)
    for _ in range(round(0.2 / dt)):
        mujoco.mj_step(m, d)
    d.qvel[box.dofs.start] = -speed
    x0, z0, hop = d.xpos[box.root, 0], d.xpos[box.root, 2], 0.0
    for _ in range(round(0.7 / dt)):
        mujoco.mj_step(m, d)
        hop = max(hop, d.xpos[box.root, 2] - z0)
    coulomb = speed**2 / (2 * build.FRICTION * build.GRAVITY)
    assert abs(d.xpos[box.root, 0] - x0) == pytest.approx(coulomb, rel=0.05)
    assert hop < 0.04  # m


@pytest.mark.parametrize("dt", TIMESTEPS)
@pytest.mark.parametrize("onto", ["ground", cubes.CUBE])
def test_a_part_pressed_as_hard_as_a_motor_can_sinks_less_than_2_cm(kit, dt, onto):
    position = (-2.0, 0.0, 0.05) if onto == "ground" else (0.0, 0.0, cubes.CUBE_EDGE + 0.05)
    world, m, d, part = _box_world(kit, 0.1, dt, position)
    d.xfrc_applied[part.root, 2] = -part.mass * MOTOR_PRESS
    surface = m.geom(onto).id
    held = []
    for _ in range(round(0.3 / dt)):
        mujoco.mj_step(m, d)
        n = d.ncon
        mine = [i for i in range(n) if {int(g) for g in d.contact.geom[i]} == {int(part.geoms[0]), surface}]
        held.append(max([-float(d.contact.dist[i]) for i in mine], default=0.0))
    assert min(held[-round(0.1 / dt):]) > 0.0  # it is pressed on the surface all along
    assert max(held[-round(0.1 / dt):]) <= 0.02  # m (MuJoCo's defaults: 25 mm)


def _throw(kit, dt: float, speed: float, target: str, gap: float) -> tuple[float, float]:
    """A 5 cm box thrown at `speed` at the cube's -x face through its centre, or straight down
    at the ground, from `gap` metres away (no gravity). Returns (how far its centre got
    beyond the cube's centre plane or under the ground (m, > 0: through), deepest overlap m)."""
    half = 0.025
    cube_half = 0.5 * cubes.CUBE_EDGE
    if target == "cube":
        position, velocity = (-cube_half - half - gap, 0.0, cube_half), (speed, 0.0, 0.0)
    else:
        position, velocity = (-2.0, 0.0, half + gap), (0.0, 0.0, -speed)
    world, m, d, box = _box_world(kit, 2 * half, dt, position)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY
    d.qvel[box.dofs.start : box.dofs.start + 3] = velocity
    cube = world.cube_body
    beyond, deepest = -math.inf, 0.0
    for _ in range(round(0.2 / dt)):
        mujoco.mj_step(m, d)
        p = d.xpos[box.root]
        if target == "cube":
            beyond = max(beyond, float(p[0] - d.xpos[cube, 0]))
            depth = build.box_overlap(p, d.xmat[box.root].reshape(3, 3), np.full(3, half), d.xpos[cube],
                                      d.xmat[cube].reshape(3, 3), np.full(3, cube_half))  # fmt: skip
        else:
            beyond = -float(p[2])  # at the end
            depth = max(0.0, half - float(p[2]))
        deepest = max(deepest, depth)
    return beyond, deepest


@pytest.mark.parametrize("dt", TIMESTEPS)
def test_nothing_thrown_at_the_root_speed_limit_passes_through_the_cube(kit, dt):
    speed = ContestConfig().guard.max_speed  # the guard's limit: 50 m/s
    for phase in (0.0, 0.25, 0.5, 0.75):  # where in a step the box reaches the face
        beyond, depth = _throw(kit, dt, speed, "cube", gap=0.01 + phase * speed * dt)
        assert beyond < 0.0, f"through the cube from phase {phase}"  # MuJoCo's defaults: through
        assert depth < 0.5 * cubes.CUBE_EDGE  # deeper, the contact could push it out the far side


@pytest.mark.parametrize("dt", TIMESTEPS)
def test_the_ground_stops_at_the_root_speed_limit_what_the_cube_stops(kit, dt):
    speed = ContestConfig().guard.max_speed
    for phase in (0.0, 0.5):
        beyond, depth = _throw(kit, dt, speed, "ground", gap=0.01 + phase * speed * dt)
        assert beyond < 0.0  # it does not stay under the ground
        assert depth < 0.5 * cubes.CUBE_EDGE  # MuJoCo's defaults: 0.35 m deep
