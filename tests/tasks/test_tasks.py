"""The task seam (issue 9): the registry, walk and swim trials, the fluid model against a hand
calculation, and the momentum projection letting water (and only water) move a swimmer."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary import tasks
from bestiary.genome import io
from bestiary.genome.model import PHOTO_SENSOR_0, Genome, Node
from bestiary.tasks import cube as cubes
from bestiary.tasks.base import Measure, ScoreKind
from bestiary.tasks.swim import SWIM_DEPTH, WATER_DENSITY, WATER_VISCOSITY, Swim
from bestiary.world import build
from bestiary.world.loop import ACTIVE
from bestiary.world.scene import Scene, jitter, world_spec

WALK = C.ContestConfig(seconds=3.0, task="walk")
SWIM = C.ContestConfig(seconds=3.0, task="swim")


def example(name: str) -> Genome:
    return io.load(f"example:{name}")


# --- the registry ------------------------------------------------------------------------


def test_the_three_tasks_are_registered_by_name():
    assert tasks.NAMES == ("cube", "walk", "swim", "jump", "follow")
    for name in tasks.NAMES:
        assert tasks.get(name).name == name
    assert tasks.get("walk").creatures == (1,) and tasks.get("cube").creatures == (1, 2)


def test_an_unknown_task_is_one_line_naming_the_allowed_ones():
    with pytest.raises(ValueError, match=r"^task: 'fly' is not one of cube, walk, swim, jump, follow$"):
        tasks.get("fly")
    with pytest.raises(ValueError, match=r"task: 'fly' is not one of"):
        C.solo(example("still"), C.ContestConfig(task="fly"))


def test_walk_and_swim_take_one_creature():
    with pytest.raises(ValueError, match=r"task: 'walk' takes 1 creature, not 2"):
        C.contest(example("worm"), example("still"), WALK)


def test_score_kinds_label_each_task():
    assert tasks.get("cube").score_kind.title == "distance to the cube (m)"
    assert tasks.get("walk").score_kind.title == "distance walked (m)"
    assert tasks.get("swim").score_kind.title == "distance swum (m)"
    assert ScoreKind("x", "m", lower_is_better=True).best([3.0, 1.0]) == 1.0
    assert ScoreKind("x", "m", lower_is_better=False).best([3.0, 1.0]) == 3.0
    assert ScoreKind("x", "m", lower_is_better=False).best([]) is None


# --- scenes and placement ----------------------------------------------------------------


def test_swim_has_water_and_neither_ground_nor_gravity_walk_has_ground_and_no_cube():
    swim = C.build_world(example("worm"), None, SWIM)
    m = swim.model
    assert tuple(m.opt.gravity) == (0.0, 0.0, 0.0)
    assert (m.opt.density, m.opt.viscosity) == (WATER_DENSITY, WATER_VISCOSITY)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ground") == -1
    assert swim.cube_body == -1 and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, cubes.CUBE) == -1
    walk = C.build_world(example("worm"), None, WALK)
    assert walk.cube_body == -1 and walk.model.opt.gravity[2] == pytest.approx(-build.GRAVITY)
    assert walk.model.opt.density == 0.0 and walk.model.geom("ground").id >= 0


def test_walk_starts_above_the_origin_on_the_ground_and_swim_at_depth():
    walk = C.build_world(example("legs_many"), None, WALK)
    com = walk.data.subtree_com[walk.creatures[0].root]
    assert np.allclose(com[:2], 0.0, atol=1e-12)
    assert walk.corners(0)[..., 2].min() == pytest.approx(0.0, abs=1e-12)
    assert np.array_equal(walk.start_com[0], com)
    swim = C.build_world(example("legs_many"), None, SWIM)
    assert np.allclose(swim.data.subtree_com[swim.creatures[0].root], (0.0, 0.0, SWIM_DEPTH), atol=1e-12)


def test_a_seeded_walk_start_is_turned_and_shifted_but_stays_on_the_ground():
    seeded = C.build_world(example("legs_many"), None, C.ContestConfig(task="walk", placement_seed=3))
    turn, shift = jitter(3, 0)
    com = seeded.data.subtree_com[seeded.creatures[0].root]
    assert com[0] == pytest.approx(0.0, abs=1e-12) and com[1] == pytest.approx(shift, abs=1e-12)
    assert seeded.corners(0)[..., 2].min() == pytest.approx(0.0, abs=1e-12)


def test_preparation_is_kept_per_task():
    from bestiary.compute import Preparations

    kept = Preparations()
    g = example("legs_many")
    cube, walk, swim = (kept.get(g, C.ContestConfig(task=t)) for t in ("cube", "walk", "swim"))
    assert kept.get(g, C.ContestConfig(task="swim", seconds=2.0)) is swim  # kept: the same preparation
    assert swim is not cube and walk is not cube
    assert np.array_equal(C.prepare(g, C.ContestConfig(task="swim")).qpos, swim.qpos)  # what it keeps is prepare's
    # in water without gravity the creature does not sag onto a ground: another relaxed pose
    assert not np.allclose(swim.qpos[7:], cube.qpos[7:], atol=1e-5)


@pytest.mark.parametrize("task, expect_zero", [("walk", True), ("swim", True), ("cube", False)])
def test_the_first_photosensor_reads_zeros_without_a_cube(task, expect_zero):
    world = C.build_world(example("worm"), None, C.ContestConfig(task=task))
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, 3)
    photo = world.brains[0].sensors[:, PHOTO_SENSOR_0 : PHOTO_SENSOR_0 + 3]
    assert np.all(photo == 0.0) == expect_zero
    if not expect_zero:
        assert np.allclose(np.linalg.norm(photo, axis=1), 1.0)


# --- trials ------------------------------------------------------------------------------


def test_a_still_box_walks_nowhere_and_a_worm_walks():
    still = C.solo(Genome(nodes=(Node(dimensions=(0.4, 0.3, 0.2)),)), WALK)
    assert still.ended == "still" and still.distance[0] < 1e-4 and still.fitness == (still.distance[0], 0.0)
    worm = C.solo(example("worm"), WALK)
    assert worm.disqualified == (None, None) and worm.ended == "time"
    assert worm.distance[0] > 0.3 and worm.fitness[0] == worm.distance[0]
    assert worm.task == "walk" and worm.solo and worm.distance[1] == math.inf


def test_walk_scores_horizontal_travel_only():
    world = C.build_world(example("worm"), None, WALK)
    d = world.data
    d.qpos[world.creatures[0].qpos.start : world.creatures[0].qpos.start + 3] += (0.3, 0.4, 2.0)
    mujoco.mj_forward(world.model, d)
    assert tasks.get("walk").measure(world) == Measure((pytest.approx(0.5),), (pytest.approx(0.5),), (0.0,))
    assert tasks.get("swim").measure(world).score[0] == pytest.approx(math.sqrt(0.25 + 4.0))


def test_fitness_of_walk_and_swim_is_the_distance_and_never_negative():
    for name in ("walk", "swim"):
        assert tasks.get(name).fitness([1.25]) == (1.25, 0.0)
        assert tasks.get(name).fitness([-0.0]) == (0.0, 0.0)


# --- the fluid model ---------------------------------------------------------------------

PLATE = np.array([0.2, 0.15, 0.01])  # half-sizes, m


def _plate_in_water() -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = world_spec(0.003, Swim.scene)
    body = spec.worldbody.add_body(name="plate", pos=(0.0, 0.0, 1.0))
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=PLATE, density=1000.0)
    m = spec.compile()
    return m, mujoco.MjData(m)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("speed", [0.5, -1.5])
def test_fluid_force_on_a_moving_plate_matches_the_inertia_box_formula(axis, speed):
    """MuJoCo's manual, "Fluid forces", inertia model: f_i = -2 rho r_j r_k |v_i| v_i
    - 6 beta pi r_eq v_i, with r the half-sizes of the equivalent inertia box (a solid box's
    own) and r_eq their mean."""
    m, d = _plate_in_water()
    d.qvel[axis] = speed
    mujoco.mj_forward(m, d)
    j, k = [i for i in range(3) if i != axis]
    rho, beta, r_eq = WATER_DENSITY, WATER_VISCOSITY, PLATE.mean()
    expected = -2.0 * rho * PLATE[j] * PLATE[k] * abs(speed) * speed - 6.0 * beta * math.pi * r_eq * speed
    assert d.qfrc_fluid[axis] == pytest.approx(expected, rel=1e-9)
    assert np.allclose(np.delete(d.qfrc_fluid, axis), 0.0, atol=1e-12)
    assert np.array_equal(d.qfrc_fluid, d.qfrc_passive)  # the loop sees it in qfrc_passive


def test_face_on_drag_exceeds_edge_on_drag_by_the_area_ratio():
    forces = []
    for axis in (0, 2):
        m, d = _plate_in_water()
        d.qvel[axis] = 1.0
        mujoco.mj_forward(m, d)
        forces.append(-d.qfrc_fluid[axis])
    assert forces[1] / forces[0] == pytest.approx(PLATE[0] / PLATE[2], rel=0.01)  # (rx ry) / (ry rz)


def test_fluid_torque_on_a_spinning_plate_matches_the_formula():
    m, d = _plate_in_water()
    omega = 2.0
    d.qvel[5] = omega  # about the plate's z axis (free joint: local frame)
    mujoco.mj_forward(m, d)
    rx, ry, rz = PLATE
    r_eq = PLATE.mean()
    expected = (-0.5 * WATER_DENSITY * rz * (rx**4 + ry**4) * abs(omega) * omega
                - 8.0 * WATER_VISCOSITY * math.pi * r_eq**3 * omega)  # fmt: skip
    assert d.qfrc_fluid[5] == pytest.approx(expected, rel=1e-9)


# --- swimming and the momentum projection ------------------------------------------------


class _Vacuum(Swim):
    """Swim's scene without the water: nothing outside the creature can move its mass."""

    name = "vacuum"
    scene = Scene(ground=False, gravity=0.0)


def test_water_moves_a_flailing_creature_and_vacuum_does_not(monkeypatch):
    monkeypatch.setitem(tasks._REGISTRY, "vacuum", f"{__name__}:_Vacuum")
    monkeypatch.setattr(tasks, "_TASKS", dict(tasks._TASKS))
    worm = example("worm")
    water = C.solo(worm, SWIM)
    vacuum = C.solo(worm, C.ContestConfig(seconds=3.0, task="vacuum"))
    for r in (water, vacuum):
        assert r.disqualified == (None, None)
        assert r.ended == "time"  # it kept moving its parts for the whole trial, in both
    assert water.distance[0] > 0.05
    assert vacuum.distance[0] < 1e-6  # internal forces alone: the projection holds the centre of mass
