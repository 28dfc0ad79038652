"""Starting zones and placement (paper §2), and the point-to-box distance used for scoring."""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig, build_world
from bestiary.genome.model import JointType
from bestiary.tasks import cube as cubes
from bestiary.world.scene import JITTER_SHIFT, box_corners, box_distance

FAST = ContestConfig(relax_seconds=1.0)


def _lowest(world, k: int) -> float:
    return float(world.corners(k)[..., 2].min())


@pytest.fixture(scope="module")
def placed(kit):
    # a flat box and a tall tower: the tower must start further back
    tall = kit.limb(joint=JointType.RIGID, root=(0.3, 0.3, 0.3), child=(0.9, 0.25, 0.25), face="+z")
    return build_world(kit.box((0.5, 0.4, 0.2)), tall, FAST)


def test_every_creature_starts_on_the_ground_against_its_plane(placed):
    for k in range(2):
        corners = placed.corners(k)
        assert _lowest(placed, k) == pytest.approx(0.0, abs=1e-9)
        assert cubes.plane_clearance(corners, k) == pytest.approx(0.0, abs=1e-9)
        # behind the plane means every corner, not just the foremost
        toward = 1.0 if k == 0 else -1.0
        normal = np.array([toward * math.sin(cubes.PLANE_ANGLE), 0.0, math.cos(cubes.PLANE_ANGLE)])
        assert (corners.reshape(-1, 3) @ normal + cubes.PLANE_DISTANCE * math.sin(cubes.PLANE_ANGLE) <= 1e-9).all()


def test_creatures_start_on_opposite_sides_centred_on_the_axis(placed):
    d = placed.data
    com = [d.subtree_com[c.root] for c in placed.creatures]
    assert com[0][0] < -cubes.PLANE_DISTANCE and com[1][0] > cubes.PLANE_DISTANCE
    assert com[0][1] == pytest.approx(0.0, abs=1e-9) and com[1][1] == pytest.approx(0.0, abs=1e-9)


def test_the_taller_creature_starts_further_back(placed):
    nearest = [np.abs(placed.corners(k)[..., 0]).min() for k in range(2)]
    heights = [placed.corners(k)[..., 2].max() for k in range(2)]
    assert heights[1] > heights[0] + 0.5
    assert nearest[1] > nearest[0] + 0.3


def test_the_second_creature_is_turned_half_round(kit):
    world = build_world(kit.box((0.5, 0.4, 0.2)), kit.box((0.5, 0.4, 0.2)), FAST)
    rot = [world.data.xmat[c.root].reshape(3, 3) for c in world.creatures]
    # same relaxed creature: the second's frame is the first's turned by 180 degrees about z
    half_turn = np.diag([-1.0, -1.0, 1.0])
    np.testing.assert_allclose(rot[1], half_turn @ rot[0], atol=1e-9)
    # so both see the cube in the same direction in their own frames
    cube = world.data.xpos[world.cube_body]
    seen = [r.T @ (cube - world.data.xpos[c.root]) for r, c in zip(rot, world.creatures)]
    np.testing.assert_allclose(seen[0], seen[1], atol=1e-9)


def test_a_placement_seed_jitters_the_start_and_keeps_it_wedged(kit):
    creatures = (kit.box((0.5, 0.4, 0.2)), kit.box((0.3, 0.3, 0.3)))
    exact = build_world(*creatures, FAST)
    seeded = [build_world(*creatures, replace(FAST, placement_seed=s)) for s in (7, 7, 8)]
    starts = [w.data.qpos.copy() for w in (exact, *seeded)]
    assert not np.allclose(starts[0], starts[1])  # jittered
    np.testing.assert_array_equal(starts[1], starts[2])  # reproducibly
    assert not np.allclose(starts[1], starts[3])  # per seed
    for world in seeded:
        for k in range(2):
            com = world.data.subtree_com[world.creatures[k].root]
            assert 0 < abs(com[1]) <= JITTER_SHIFT
            assert _lowest(world, k) == pytest.approx(0.0, abs=1e-9)
            assert cubes.plane_clearance(world.corners(k), k) == pytest.approx(0.0, abs=1e-9)


def test_placement_is_exact_for_a_tilted_box():
    # analytic wedge: a unit cube turned 45 degrees about y sits on an edge, its top corner
    # (x + z largest) touches the 45 degree plane
    half = np.array([[0.5, 0.5, 0.5]])
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]).reshape(1, 9)
    corners = box_corners(np.zeros((1, 3)), rot, half)
    yaw, offset = cubes.placement(corners, np.zeros(3), 0)
    placed = corners.reshape(-1, 3) + offset
    assert yaw == 0.0
    assert placed[:, 2].min() == pytest.approx(0.0)
    assert cubes.plane_clearance(placed, 0) == pytest.approx(0.0, abs=1e-12)
    # the front corner rises to sqrt(2) and sits at x = -D - sqrt(2); the box's centre half that
    assert offset[0] == pytest.approx(-cubes.PLANE_DISTANCE - math.sqrt(2.0) / 2 - math.sqrt(2.0) / 2)


def test_box_distance_is_the_exact_point_to_surface_distance():
    rng = np.random.default_rng(0)
    for _ in range(20):
        centre = rng.normal(size=3)
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, q)
        half = rng.uniform(0.05, 0.5, 3)
        point = rng.normal(size=3) * 2
        d = box_distance(point, centre[None], rot[None], half[None])
        # brute force: the nearest of many points on the box surface
        u = rng.uniform(-1, 1, (60000, 3))
        axis = rng.integers(0, 3, 60000)
        u[np.arange(60000), axis] = np.sign(u[np.arange(60000), axis])
        surface = centre + (u * half) @ rot.reshape(3, 3).T
        local = rot.reshape(3, 3).T @ (point - centre)
        inside = (np.abs(local) <= half).all()
        if inside:
            assert d == 0.0
        else:
            brute = np.linalg.norm(surface - point, axis=1).min()
            assert brute >= d - 1e-12
            assert brute == pytest.approx(d, abs=0.02)


def test_the_old_names_of_the_world_still_import() -> None:
    """bestiary.world.arena, contest.Arena, contest.build_arena and export.arena_xml are the new
    objects under their old names for one release (CHANGELOG.md)."""
    from bestiary import contest, export
    from bestiary.world import arena, scene

    assert arena.trial_spec is scene.trial_spec and arena.arena_spec is scene.trial_spec
    assert arena.Scene is scene.Scene and arena.GROUND is scene.GROUND and arena.jitter is scene.jitter
    assert contest.Arena is contest.World and contest.build_arena is contest.build_world
    assert export.arena_xml is export.world_xml
