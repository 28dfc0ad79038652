"""The constraint audit (world.guards): contacts and joint limits may not do net positive work.

Soft contacts and limits give back at most what they took, but a first-order step lets a motor
that reverses at every brain update pump energy in through them: the energy balance credits
constraints as honest, so it is the audit's to catch. The activation (world.activation) takes
the chatter away; the audit stays for whatever else would pump.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary.genome.model import FACES, Connection, Genome, Input, JointType, Neuron, NeuronFn, Node, Source
from bestiary.world import guards
from bestiary.world.loop import ACTIVE, Ticker

PUMPED = guards.reason(guards.PUMPED)


def chatterer() -> Genome:
    """A slab on four legs, each motor commanded against its own joint's rate, bang-bang: the
    rate (its differentiated angle) flips sign at every brain update, and so does the command."""
    rate = Neuron(NeuronFn.DIFFERENTIATE, (Input(Source.SENSOR, weight=1.0, index=0),))
    leg = Node(dimensions=(0.25, 0.06, 0.06), joint=JointType.REVOLUTE, limits=(0.8,), neurons=(rate,),
               effectors=(Input(Source.NEURON, weight=-1000.0, index=0),))
    corners = ((-0.8, -0.8), (0.8, -0.8), (-0.8, 0.8), (0.8, 0.8))
    legs = tuple(Connection(child=1, face=FACES.index("-z"), position=p, orientation=(0.0, 1.2, 0.0)) for p in corners)
    return Genome(nodes=(Node(dimensions=(0.4, 0.3, 0.1), connections=legs), leg))


def _walk(activation: float, seconds: float = 8.0, timestep: float = 0.004):
    """(result, ticker) of the chatterer's walk trial with this activation time constant."""
    config = C.ContestConfig(task="walk", timestep=timestep)
    world = C.build_world(chatterer(), None, config)
    ticker = Ticker(world.model, world.data, world.creatures, world.brains, world.cube_body, config.guard,
                    substeps=config.substeps, activation_timeconst=activation)  # fmt: skip
    for brain in world.brains:
        brain.reset()
    ticker.start()
    result, steps = ticker.advance(ACTIVE, 0, round(seconds / config.timestep), final=True)
    return result, steps * config.timestep, ticker, world.creatures[0].mass


def test_a_creature_chattering_against_the_ground_pumps_energy_in_and_the_audit_catches_it():
    # without the activation its motors chatter at the brain's rate: the contacts and limits do
    # net positive work on it, and the audit stops it within a few seconds
    result, seconds, ticker, _ = _walk(activation=0.0)
    assert guards.reason(Ticker.bits(result, 0)) == PUMPED
    assert seconds <= 4.0
    assert ticker.pump_peak() > C.ContestConfig().guard.constraint_tolerance


def test_the_same_creature_with_its_motors_activated_pumps_nothing():
    result, seconds, ticker, mass = _walk(activation=C.build.ACTIVATION_TIMECONST)
    assert Ticker.bits(result, 0) == 0 and seconds == pytest.approx(8.0)
    assert ticker.constraint_work()[0] < 0.0  # they took energy out, as contacts and limits do
    assert ticker.pump_peak() < 0.5 * C.ContestConfig().guard.constraint_tolerance


def test_refined_the_chatter_pumps_nothing_either():
    # the pump is the coarse step's: at a quarter of it the same commands take energy out
    result, _, ticker, mass = _walk(activation=0.0, seconds=4.0, timestep=0.001)
    assert Ticker.bits(result, 0) == 0 and ticker.constraint_work()[0] < 0.0


def test_a_shove_from_the_opponent_is_no_pump(kit):
    # a creature pushed by its opponent gains through their contact what the opponent loses
    # through it: the world's total keeps the exchange honest (a lone creature shoved hard
    # gains more than the tolerance)
    shover = kit.limb(limit=2.0, root=(0.5, 0.5, 0.3), child=(0.6, 0.1, 0.1), effector=10.0,
                      orientation=(np.pi / 2, 0.0, 0.0))  # fmt: skip
    world = kit.scene(shover, kit.box((0.06, 0.06, 0.3)))
    kit.set_root(world, 0, (-2.6, 0.0, 0.15))
    kit.set_root(world, 1, (-2.05, 0.45, 0.15))
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    result, _ = world.ticker.advance(ACTIVE, 0, 250)
    work = world.ticker.constraint_work()
    assert result & guards.ALL_BITS == 0
    assert work[1] / world.creatures[1].mass > C.ContestConfig().guard.constraint_tolerance  # the box gained
    assert work.sum() < 0.0  # the pair lost


def test_a_light_limb_hammering_its_joint_limit_pumped_energy_before_the_joints_response_floor(kit, monkeypatch):
    """A walker evolved with the joints of physics version 13 (20 rad/s, rotors for 1e4 rad/s^2:
    a light limb on a strong motor responded in 2 ms, under the 4 ms step), whose soft joint
    limits did net positive work on it, about 100 J/kg in 8 s (tests/data/limit-pumper.json).
    The audit catches it there; with version 14's 8 ms response floor it pumps nothing."""
    genome = kit.stored("limit-pumper")
    walk = C.ContestConfig(task="walk")
    honest = C.solo(genome, walk)
    assert honest.disqualified == (None, None) and honest.constraint_work[0] < 0.0
    monkeypatch.setattr(C.build, "MAX_JOINT_SPEED", 20.0)
    monkeypatch.setattr(C.build, "MAX_JOINT_ACCEL", 1e4)
    pumping = C.solo(genome, walk)  # prepared afresh, with the version-13 joints
    assert pumping.disqualified[0] == PUMPED


def test_an_evolved_heap_pumping_energy_through_its_constraints_at_4_ms_is_caught_and_honest_at_2_ms(kit):
    """A 651 kg creature of an evolved v14 run (outcome benchmark, seed 1) whose contacts and limits
    do steadily more net positive work on it at the 4 ms step, about 67 J/kg over the contest,
    and take energy out at 2 and 1 ms (tests/data/pumper.json, and the opponent it met): the one
    the audit caught among 2,722 evolved creatures (benchmarks/PHYSICS.md, "Convergence")."""
    a, b = kit.stored_pair("pumper")
    caught = C.contest(a, b, C.ContestConfig())
    assert caught.disqualified == (PUMPED, None)
    refined = C.contest(a, b, C.ContestConfig(timestep=0.002))
    assert refined.disqualified == (None, None) and refined.constraint_work[0] < 0.0
