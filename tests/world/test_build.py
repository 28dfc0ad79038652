"""Creature models: joints and their axes, motor strength, and the collision rules."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig
from bestiary.develop import develop
from bestiary.genome.model import Connection, Genome, Input, JointType, Node, Source
from bestiary.world import build
from bestiary.world.guards import ALL_BITS
from bestiary.world.loop import ACTIVE, PASSIVE


@pytest.mark.parametrize("joint", list(JointType))
def test_each_joint_type_has_its_dofs_about_its_axes(kit, joint):
    genome = kit.limb(joint=joint, orientation=(0.3, -0.4, 0.5))
    world = kit.scene(genome)
    m = world.model
    part = world.phenotypes[0].body.parts[1]
    child = world.creatures[0].bodies[1]
    joints = [j for j in range(m.njnt) if m.jnt_bodyid[j] == child]
    assert len(joints) == joint.dofs
    for k, j in enumerate(joints):
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(m.jnt_axis[j], part.joint_axes[k], atol=1e-12)
        np.testing.assert_allclose(m.jnt_pos[j], part.anchor, atol=1e-12)
        np.testing.assert_allclose(m.jnt_range[j], (-1.0, 1.0))
    if joint is JointType.RIGID:  # welded: one rigid body with its parent
        assert m.body_weldid[child] == m.body_weldid[world.creatures[0].bodies[0]]


def test_mirrored_parts_keep_their_reflected_axes(kit):
    limb = Node(dimensions=(0.3, 0.1, 0.1), joint=JointType.UNIVERSAL, limits=(1.0, 1.0),
                effectors=(Input(Source.CONSTANT, 0.0),) * 2)
    root = Node(dimensions=(0.4, 0.4, 0.2), connections=(Connection(child=1, face=2), Connection(child=1, face=2, reflection=True)))
    world = kit.scene(Genome(nodes=(root, limb)))
    parts = world.phenotypes[0].body.parts
    assert [p.mirrored for p in parts] == [False, False, True]
    m = world.model
    for i in (1, 2):
        joints = [j for j in range(m.njnt) if m.jnt_bodyid[j] == world.creatures[0].bodies[i]]
        np.testing.assert_allclose(m.jnt_axis[joints], parts[i].joint_axes, atol=1e-12)


def test_strength_doubles_with_the_cross_section(kit):
    gears = []
    for width in (0.5, 1.0):
        world = kit.scene(kit.limb(root=(0.2, 0.2, 0.2), child=(0.6, width, 0.3)))
        gears.append(world.model.actuator_gear[0, 0])
    assert gears[1] == pytest.approx(2 * gears[0])
    assert gears[0] == pytest.approx(build.STRENGTH_PER_AREA * 0.6 * 0.5)


def test_strength_comes_from_the_larger_part(kit):
    small = kit.scene(kit.limb(root=(0.8, 0.8, 0.2), child=(0.1, 0.1, 0.1))).model.actuator_gear[0, 0]
    assert small == pytest.approx(build.STRENGTH_PER_AREA * 0.8 * 0.8)


def _swing(kit, clip: bool) -> float:
    """Largest angle (rad) a full-strength hinge reaches folding its child back over the root."""
    genome = kit.limb(limit=3.1, root=(0.4, 0.4, 0.4), child=(0.5, 0.1, 0.1), effector=-10.0)
    world = kit.scene(genome, config=ContestConfig())
    m, d = world.model, world.data
    if not clip:  # the same world without the clipped proxy's contact pair
        m.pair_geom1[:] = m.pair_geom2[:] = world.creatures[0].geoms[1]
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    ground = m.geom("ground").id
    m.geom_contype[ground] = m.geom_conaffinity[ground] = 0
    kit.set_root(world, 0, (0.0, 0.0, 2.0))
    mujoco.mj_forward(m, d)
    q = m.jnt_qposadr[m.actuator_trnid[0, 0]]
    ticker = world.ticker
    ticker.start()
    worst = 0.0
    for chunk in range(40):
        ticker.advance(ACTIVE, 10 * chunk, 10)
        worst = max(worst, abs(d.qpos[q]))
    return worst


def test_clipped_proxy_keeps_joined_parts_from_rotating_through_each_other(kit):
    with_proxy, without = _swing(kit, clip=True), _swing(kit, clip=False)
    assert without > 2.9  # nothing else stops it: it folds right through the root
    assert with_proxy < 2.4  # its far half hits the root


def test_joined_parts_do_not_collide_near_the_joint(kit):
    # the child's near half overlaps the root where it is attached; no contact keeps them apart
    genome = kit.limb(root=(0.4, 0.4, 0.2), child=(0.3, 0.1, 0.1), orientation=(0.0, 0.0, 0.5))
    world = kit.scene(genome)
    root, child = world.phenotypes[0].body.parts
    assert build.box_overlap(root.position, root.rotation, root.size / 2, child.position, child.rotation, child.size / 2) > 0.01
    kit.set_root(world, 0, (0.0, 0.0, 2.0))
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    own = set(world.creatures[0].bodies)
    assert not [g for g in d.contact.geom[: d.ncon].ravel() if m.geom_bodyid[g] in own]


def test_parts_welded_to_a_neighbour_collide_with_non_adjacent_parts(kit):
    # root -hinge- arm -rigid- hand: the hand is not adjacent to the root, so they collide
    hand = Node(dimensions=(0.1, 0.3, 0.1))
    genome = kit.limb(limit=3.1, root=(0.4, 0.4, 0.1), child=(0.3, 0.1, 0.1), grandchild=hand)
    world = kit.scene(genome)
    m, d = world.model, world.data
    kit.set_root(world, 0, (0.0, 0.0, 2.0))
    q = m.jnt_qposadr[m.actuator_trnid[0, 0]]
    names = set()
    for angle in np.linspace(-3.1, 3.1, 63):
        d.qpos[q] = angle
        mujoco.mj_forward(m, d)
        names |= {tuple(sorted((m.geom(g1).name, m.geom(g2).name))) for g1, g2 in d.contact.geom[: d.ncon]}
    assert ("a/0", "a/2") in names


def test_a_limb_at_full_strength_shoves_the_cube(kit):
    # a 0.6 m arm on a 0.5 m body sweeps sideways (vertical hinge) into the 30 kg cube
    genome = kit.limb(limit=2.0, root=(0.5, 0.5, 0.3), child=(0.6, 0.1, 0.1), effector=10.0,
                      orientation=(np.pi / 2, 0.0, 0.0))  # fmt: skip
    world = kit.scene(genome)
    m, d = world.model, world.data
    kit.set_root(world, 0, (-0.85, 0.0, 0.15))
    kit.set_cube(world, (-0.3, 0.45, 0.25))
    mujoco.mj_forward(m, d)
    cube0 = d.xpos[world.cube_body].copy()
    world.ticker.start()
    result, _ = world.ticker.advance(ACTIVE, 0, 500)
    assert result & ALL_BITS == 0
    assert np.linalg.norm(d.xpos[world.cube_body][:2] - cube0[:2]) > 0.1


def test_a_limb_at_full_strength_lifts_itself(kit):
    # a 1 m arm of 0.1 m section, hanging from a hinge with a horizontal axis, is raised past level
    genome = kit.limb(limit=2.5, root=(0.3, 0.3, 0.3), child=(1.0, 0.1, 0.1), effector=10.0, face="-z")
    world = kit.scene(genome)
    m, d = world.model, world.data
    root = world.creatures[0].root
    m.body_gravcomp[root] = 1.0  # hold the root up and still: only the arm works against gravity
    m.body_inertia[root] *= 1e4 / m.body_mass[root]
    m.body_mass[root] = 1e4
    mujoco.mj_setConst(m, d)
    kit.set_root(world, 0, (-3.0, 0.0, 1.5))
    mujoco.mj_forward(m, d)
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, round(1.0 / m.opt.timestep))  # 1 s (later the root, turned by the arm, tips it)
    mujoco.mj_forward(m, d)
    arm = world.creatures[0].bodies[1]
    assert d.xpos[arm][2] > d.xpos[root][2]  # the arm's centre rose above the joint


def test_a_passive_box_does_not_move_on_flat_ground(kit):
    world = kit.scene(kit.box((0.4, 0.3, 0.2)))
    m, d = world.model, world.data
    kit.set_root(world, 0, (-2.0, 0.5, 0.1 - 1e-4))
    mujoco.mj_forward(m, d)
    start = d.xpos[world.creatures[0].root].copy()
    world.ticker.start()
    result, done = world.ticker.advance(PASSIVE, 0, 1000)
    assert result & ALL_BITS == 0 and done == 1000
    assert np.abs(d.xpos[world.creatures[0].root] - start).max() < 1e-3


def test_a_tiny_part_on_a_big_one_stays_numerically_sane(kit):
    # a motor sized for the big part drives a 2 cm part: armature keeps MuJoCo's accelerations sane
    genome = kit.limb(joint=JointType.SPHERICAL, limit=3.0, root=(1.0, 1.0, 0.3), child=(0.02, 0.02, 0.02), effector=10.0)
    world = kit.scene(genome)
    kit.set_root(world, 0, (-3.0, 0.0, 0.15))
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    result, done = world.ticker.advance(ACTIVE, 0, 1000, final=True)
    assert result & ~(1 << 17) == 0 and done == 1000
    assert not world.data.warning.number.any()


def test_developed_pose_is_the_model_rest_pose(kit):
    genome = kit.limb(joint=JointType.TWIST_BEND, orientation=(0.5, 0.2, -0.7))
    p = develop(genome)
    world = kit.scene(p)
    d = world.data
    for i, part in enumerate(p.body.parts):
        b = world.creatures[0].bodies[i]
        np.testing.assert_allclose(d.xpos[b], part.position, atol=1e-12)
        np.testing.assert_allclose(d.xmat[b].reshape(3, 3), part.rotation, atol=1e-12)


def _snake(parts: int) -> Genome:
    """A root and a chain of parts - 1 spherical segments (3 DOFs each), by recursion."""
    segment = Node(dimensions=(0.2, 0.1, 0.1), joint=JointType.SPHERICAL, limits=(1.0,) * 3, recursive_limit=parts - 1,
                   effectors=(Input(Source.CONSTANT, 0.0),) * 3, connections=(Connection(child=1, face=0),))
    return Genome(nodes=(Node(dimensions=(0.3, 0.3, 0.3), connections=(Connection(child=1, face=0),)), segment))


@pytest.mark.parametrize("parts, form", [(2, mujoco.mjtJacobian.mjJAC_DENSE), (39, mujoco.mjtJacobian.mjJAC_DENSE),
                                         (40, mujoco.mjtJacobian.mjJAC_SPARSE)])
def test_the_constraint_jacobian_is_dense_up_to_its_dof_bound_and_sparse_beyond(kit, parts, form):
    """build.DENSE_MAX_DOFS (128): the cube's 6 DOFs, the root's 6 and 3 per segment; dense is the
    cheaper form below it, sparse above (benchmarks/PHYSICS.md)."""
    world = kit.scene(_snake(parts))
    assert world.model.nv == 12 + 3 * (parts - 1)
    assert (world.model.nv <= build.DENSE_MAX_DOFS) == (form == mujoco.mjtJacobian.mjJAC_DENSE)
    assert world.model.opt.jacobian == form
