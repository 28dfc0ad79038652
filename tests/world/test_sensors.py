"""Sensors against hand-placed scenes: photosensors, contact faces, joint angles, mirroring."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig
from bestiary.genome.model import (
    CONTACT_SENSOR_0,
    FACES,
    PHOTO_SENSOR_0,
    Connection,
    Genome,
    Input,
    JointType,  # fmt: skip
    Node,
    Source,
)
from bestiary.world.loop import ACTIVE, REPEL

SIZE = np.array([0.4, 0.3, 0.2])


def sense(world) -> list[np.ndarray]:
    """Run one physics step; the sensors the brains saw (those of the state before it)."""
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, 1)
    return [b.sensors.copy() for b in world.brains]


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def test_photosensors_point_at_the_cube_and_the_opponent_in_the_part_frame(kit):
    world = kit.scene(kit.box(tuple(SIZE)), kit.box((0.2, 0.2, 0.2)))
    q = kit.quat((0.3, -0.5, 0.8), 1.1)
    kit.set_root(world, 0, (-1.5, 0.7, 1.0), q)
    kit.set_root(world, 1, (2.0, -1.0, 0.4), kit.quat((0, 0, 1), 0.4))
    kit.set_cube(world, (0.3, 0.2, 0.25))
    a, b = sense(world)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, q)
    rot = rot.reshape(3, 3)
    np.testing.assert_allclose(a[0, PHOTO_SENSOR_0 : PHOTO_SENSOR_0 + 3], rot.T @ unit((1.8, -0.5, -0.75)), atol=1e-9)
    np.testing.assert_allclose(a[0, PHOTO_SENSOR_0 + 3 :], rot.T @ unit((3.5, -1.7, -0.6)), atol=1e-9)
    # and the opponent sees the first creature's centre of mass
    rot_b = np.zeros(9)
    mujoco.mju_quat2Mat(rot_b, kit.quat((0, 0, 1), 0.4))
    np.testing.assert_allclose(b[0, PHOTO_SENSOR_0 + 3 :], rot_b.reshape(3, 3).T @ unit((-3.5, 1.7, 0.6)), atol=1e-9)


def test_solo_opponent_photosensors_read_zero(kit):
    world = kit.scene(kit.box())
    kit.set_root(world, 0, (-1.5, 0.0, 1.0))
    (a,) = sense(world)
    assert np.all(a[:, PHOTO_SENSOR_0 + 3 :] == 0.0)
    assert np.linalg.norm(a[0, PHOTO_SENSOR_0 : PHOTO_SENSOR_0 + 3]) == pytest.approx(1.0)


# a rotation that brings each face of the box down (its outward normal to world -z)
_DOWN = {
    "+x": ((0, 1, 0), np.pi / 2),
    "-x": ((0, 1, 0), -np.pi / 2),
    "+y": ((1, 0, 0), -np.pi / 2),
    "-y": ((1, 0, 0), np.pi / 2),
    "+z": ((1, 0, 0), np.pi),
    "-z": ((1, 0, 0), 0.0),
}


@pytest.mark.parametrize("face", FACES)
def test_each_contact_sensor_fires_for_its_face_only(kit, face):
    world = kit.scene(kit.box(tuple(SIZE)))
    axis, angle = _DOWN[face]
    half_height = SIZE[FACES.index(face) // 2] / 2
    kit.set_root(world, 0, (-2.0, 0.0, half_height - 1e-3), kit.quat(axis, angle))
    (a,) = sense(world)
    expected = [1.0 if f == face else -1.0 for f in FACES]
    assert list(a[0, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6]) == expected


def test_no_contact_reads_minus_one(kit):
    world = kit.scene(kit.box())
    kit.set_root(world, 0, (-2.0, 0.0, 1.0))
    (a,) = sense(world)
    assert np.all(a[0, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6] == -1.0)


def test_joint_angle_sensors_read_the_dofs_and_zero_elsewhere(kit):
    world = kit.scene(kit.limb(joint=JointType.UNIVERSAL, limit=1.0))
    kit.set_root(world, 0, (-2.0, 0.0, 1.0))
    d = world.data
    q = world.creatures[0].angle_qpos
    d.qpos[q[1, :2]] = (0.3, -0.2)
    assert q[1, 2] == -1 and (q[0] == -1).all()
    (a,) = sense(world)
    assert list(a[0, :3]) == [0.0, 0.0, 0.0]  # the root has no joint
    assert a[1, 0] == pytest.approx(0.3) and a[1, 1] == pytest.approx(-0.2) and a[1, 2] == 0.0


def _mirrored_pair() -> Genome:
    fin = Node(dimensions=(0.3, 0.2, 0.05), joint=JointType.REVOLUTE, limits=(0.5,), effectors=(Input(Source.CONSTANT, 0.0),))
    root = Node(dimensions=(0.4, 0.3, 0.2),
                connections=(Connection(child=1, face=FACES.index("+y"), orientation=(0.3, 0.6, 0.4)),
                             Connection(child=1, face=FACES.index("+y"), orientation=(0.3, 0.6, 0.4), reflection=True)))  # fmt: skip
    return Genome(nodes=(root, fin))


def test_mirrored_limbs_sense_a_mirrored_world(kit):
    # the creature is symmetric about its y = 0 plane; so is the world, with the cube and the
    # opponent on that plane: a limb and its mirror image must read the same values
    world = kit.scene(_mirrored_pair(), kit.box((0.2, 0.2, 0.2)))
    parts = world.phenotypes[0].body.parts
    assert (parts[1].mirrored, parts[2].mirrored) == (False, True)
    kit.set_root(world, 0, (-1.5, 0.0, 1.0))
    kit.lower_onto_ground(world, 0)
    kit.set_root(world, 1, (1.5, 0.0, 2.0))
    kit.set_cube(world, (0.0, 0.0, 0.25))
    mujoco.mj_forward(world.model, world.data)
    (a, _) = sense(world)
    np.testing.assert_allclose(a[2, PHOTO_SENSOR_0:], a[1, PHOTO_SENSOR_0:], atol=1e-9)
    assert a[1, PHOTO_SENSOR_0 + 1] != pytest.approx(0.0, abs=1e-3)  # a real test of the y flip
    np.testing.assert_array_equal(a[2, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6], a[1, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6])
    assert (a[1, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6] == 1.0).any()  # the fins touch the ground


def test_sensors_of_the_second_creature_go_to_its_own_brain(kit):
    world = kit.scene(kit.box(), kit.box())
    kit.set_root(world, 0, (-2.0, 0.0, 1.0))
    kit.set_root(world, 1, (2.0, 0.0, 0.1 - 1e-3))
    a, b = sense(world)
    assert np.all(a[0, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6] == -1.0)
    assert b[0, CONTACT_SENSOR_0 + FACES.index("-z")] == 1.0


def test_sensing_does_not_change_the_physics(kit):
    # sensors and brains (ACTIVE) leave a passive world's trajectory exactly as the bare loop
    # (REPEL: step1, momentum projection, step2) computes it
    worlds = [kit.scene(kit.limb(limit=2.0), config=ContestConfig()) for _ in range(2)]
    for world in worlds:
        kit.set_root(world, 0, (-2.0, 0.0, 0.5))
        mujoco.mj_forward(world.model, world.data)
        world.ticker.start()
    worlds[0].ticker.advance(ACTIVE, 0, 200)
    worlds[1].ticker.advance(REPEL, 0, 200)
    assert worlds[0].data.qpos[2] < 0.45  # it fell
    np.testing.assert_array_equal(worlds[0].data.qpos, worlds[1].data.qpos)


def test_without_creatures_moving_the_loop_is_mujocos_step(kit):
    # a lone box in free fall: the projection has nothing to correct, so the loop is mj_step
    world = kit.scene(kit.box(), config=ContestConfig())
    kit.set_root(world, 0, (-2.0, 0.0, 3.0))
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    twin = mujoco.MjData(m)
    twin.qpos[:], twin.qvel[:] = d.qpos, d.qvel
    steps = round(0.6 / m.opt.timestep)  # 0.6 s: 1.8 m down, still falling
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, steps)
    for _ in range(steps):
        mujoco.mj_step(m, twin)
    np.testing.assert_allclose(d.qpos, twin.qpos, atol=1e-12)
    assert d.qpos[2] < 2.9


def test_a_mirrored_part_swaps_its_y_contact_faces(kit):
    fin = Node(dimensions=(0.3, 0.2, 0.05), joint=JointType.REVOLUTE, limits=(0.5,), effectors=(Input(Source.CONSTANT, 0.0),))
    root = Node(dimensions=(0.1, 0.1, 0.1), connections=(Connection(child=1, face=FACES.index("+x"), reflection=True),))
    world = kit.scene(Genome(nodes=(root, fin)))
    part = world.phenotypes[0].body.parts[1]
    assert part.mirrored
    # turn the creature so that the fin's local +y axis points straight down
    v = part.rotation @ np.array([0.0, 1.0, 0.0])
    axis = np.cross(v, (0.0, 0.0, -1.0))
    angle = np.arccos(np.clip(-v[2], -1, 1))
    kit.set_root(world, 0, (-2.0, 0.0, 1.0), kit.quat(axis, angle) if np.linalg.norm(axis) > 1e-9 else (1, 0, 0, 0))
    kit.lower_onto_ground(world, 0)
    (a,) = sense(world)
    expected = [1.0 if f == "-y" else -1.0 for f in FACES]  # its +y face, seen mirrored
    assert list(a[1, CONTACT_SENSOR_0 : CONTACT_SENSOR_0 + 6]) == expected
