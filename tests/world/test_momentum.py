"""Momentum honesty: internal forces never move a creature's centre of mass (issue 7).

MuJoCo's first-order integrator does not conserve momentum: a free-floating creature whose motors
reverse at full strength drifts, its centre of mass moving by centimetres per second. The compiled
loop projects every creature's momenta back onto what the external forces allow (world.momentum,
`conserve`), so no drive can propel a creature through space. These tests drive creatures with
saturated square-wave motors in space (no gravity, no ground) and in the air.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig, World
from bestiary.develop import develop
from bestiary.genome.drive import oscillating
from bestiary.genome.model import JointType
from bestiary.world import guards, momentum
from bestiary.world.loop import ACTIVE, Ticker


def _flail(world: World, seconds: float, conserve: bool = True) -> tuple[float, float, float]:
    """Run creature 0 for `seconds`; (largest centre-of-mass velocity change m/s, largest spin
    change rad/s, centre-of-mass displacement beyond its initial velocity's, m)."""
    m, d = world.model, world.data
    # with the projections every guard holds, the energy balance too (the integrator's own energy
    # error, several J/kg in 8 s under these drives, is removed: world.drift); without the
    # momentum projection the balance is left out, to show what momentum alone does
    guard = ContestConfig().guard if conserve else dataclasses.replace(ContestConfig().guard, balance_tolerance=1e6)
    ticker = Ticker(m, d, world.creatures, world.brains, world.cube_body, guard, conserve_momentum=conserve)
    c = world.creatures[0]
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    v0, com0 = d.subtree_linvel[c.root].copy(), d.subtree_com[c.root].copy()
    inertia = guards.inertia(m, d, c)
    l0 = d.subtree_angmom[c.root].copy()
    ticker.start()
    worst_v = worst_w = 0.0
    steps, chunk = round(seconds / m.opt.timestep), 25
    for k in range(0, steps, chunk):
        result, _ = ticker.advance(ACTIVE, k, chunk, final=True)
        assert result & guards.ALL_BITS == 0
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        worst_v = max(worst_v, float(np.linalg.norm(d.subtree_linvel[c.root] - v0)))
        spin = np.linalg.solve(inertia, d.subtree_angmom[c.root] - l0)
        worst_w = max(worst_w, float(np.linalg.norm(spin)))
    moved = float(np.linalg.norm(d.subtree_com[c.root] - com0 - v0 * steps * m.opt.timestep))
    return worst_v, worst_w, moved


def test_without_the_projection_a_flailing_creature_propels_itself(kit):
    # the cheat the projection exists for: the integrator alone lets internal forces move it
    world = kit.flailer()
    kit.in_space(world)
    worst_v, _, moved = _flail(world, 4.0, conserve=False)
    assert worst_v > 0.01 or moved > 0.02


@pytest.mark.parametrize("frequency", [1.0, 3.0, 7.0])
def test_internal_forces_cannot_move_a_centre_of_mass_in_space(kit, frequency):
    genome = kit.limb(joint=JointType.SPHERICAL, limit=2.0, root=(0.3, 0.3, 0.3), child=(0.8, 0.15, 0.1))
    world = kit.scene(develop(oscillating(genome, frequency=frequency)))
    kit.set_root(world, 0, (-3.0, 0.0, 2.0))
    kit.in_space(world)
    worst_v, worst_w, moved = _flail(world, 8.0)
    assert worst_v <= 0.01  # m/s, issue 7's bound
    assert worst_w <= 0.01  # rad/s
    assert moved <= 1e-3  # m


def test_a_creature_in_free_fall_keeps_the_momentum_gravity_gives_it(kit):
    # airborne with gravity: the centre of mass falls exactly as g says, whatever the motors do
    world = kit.flailer()
    world.model.geom_contype[world.model.geom("ground").id] = 0
    world.model.geom_conaffinity[world.model.geom("ground").id] = 0
    m, d = world.model, world.data
    config = ContestConfig()
    ticker = Ticker(m, d, world.creatures, world.brains, world.cube_body, config.guard)
    c = world.creatures[0]
    mujoco.mj_forward(m, d)
    com0 = d.subtree_com[c.root].copy()
    ticker.start()
    steps = 500  # 1 s
    result, _ = ticker.advance(ACTIVE, 0, steps, final=True)
    assert result & guards.ALL_BITS == 0
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    dt = m.opt.timestep
    assert d.subtree_linvel[c.root] == pytest.approx([0.0, 0.0, -9.81 * steps * dt], abs=1e-9)
    # semi-implicit Euler, as MuJoCo moves a free body: z drops by g dt^2 n (n + 1) / 2
    drop = 9.81 * dt * dt * steps * (steps + 1) / 2
    assert d.subtree_com[c.root] - com0 == pytest.approx([0.0, 0.0, -drop], abs=1e-9)


def test_the_projection_corrects_the_bodies_velocities_as_mujoco_would_compute_them(kit):
    # world.drift reads the bodies' velocities (cvel) right after the projection: the projection
    # moves them by its rigid increment instead of a second mj_comVel, to the same values
    world = kit.flailer()
    kit.in_space(world)
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    world.ticker.start()
    world.ticker.advance(ACTIVE, 0, 100)
    mujoco.mj_fwdPosition(m, d)
    root = slice(world.creatures[0].dofs.start, world.creatures[0].dofs.start + 6)
    d.qvel[root] += (0.3, -0.2, 0.1, 0.5, 0.4, -0.3)  # a momentum error for the projection to take out
    mujoco.mj_comVel(m, d)
    before = d.qvel.copy()
    ticker = world.ticker
    momentum.conserve(ticker.buf, ticker.I, ticker.F, ticker.S, 5, ticker._tmp)
    assert np.abs(d.qvel[root] - before[root]).max() > 0.05  # it did correct the root
    ours = d.cvel.copy()
    mujoco.mj_comVel(m, d)
    assert np.abs(ours - d.cvel).max() <= 1e-12 * np.abs(d.cvel).max()
