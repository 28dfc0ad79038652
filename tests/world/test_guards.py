"""Guards: passive creatures never gain energy, and every kind of cheat or blow-up is caught."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary.contest import ContestConfig, run_contest
from bestiary.develop import develop
from bestiary.develop.phenotype import Body, Phenotype
from bestiary.genome.model import JointType
from bestiary.world import guards, tables
from bestiary.world.guards import GuardConfig
from bestiary.world.loop import PASSIVE, REST, Ticker

SHORT = ContestConfig(seconds=1.0, relax_seconds=1.0)


def test_a_dropped_passive_creature_comes_to_rest_without_gaining_energy(kit):
    world = kit.scene(kit.limb(joint=JointType.SPHERICAL, limit=2.0, child=(0.5, 0.15, 0.1)))
    m, d = world.model, world.data
    kit.set_root(world, 0, (-3.0, 0.0, 1.0), kit.quat((1, 1, 0), 0.7))
    kit.lower_onto_ground(world, 0, depth=-0.3)  # 30 cm above the ground
    mujoco.mj_forward(m, d)
    ticker = world.ticker
    _, kin0, pot0 = ticker.energies()
    own0 = kin0[0] + pot0[0]
    mass = world.creatures[0].mass
    ticker.start()
    gains, kinetic = [], []
    for chunk in range(150):  # 3 s
        result, _ = ticker.advance(PASSIVE, 5 * chunk, 5)
        assert result & guards.ALL_BITS == 0
        mujoco.mj_forward(m, d)
        _, kin, pot = ticker.energies()
        gains.append((kin[0] + pot[0] - own0) / mass)
        kinetic.append(kin[0] / mass)
    assert max(gains) <= ContestConfig().guard.passive_tolerance
    assert kinetic[-1] < ContestConfig().relax_rest  # at rest
    assert min(kinetic) < max(kinetic)  # it did fall


def test_the_passive_energy_guard_catches_a_leak(kit):
    world = kit.scene(kit.box())
    m, d = world.model, world.data
    kit.set_root(world, 0, (-3.0, 0.0, 0.1 - 1e-4))
    mujoco.mj_forward(m, d)
    ticker = world.ticker
    ticker.start()
    c = world.creatures[0]
    d.xfrc_applied[c.root, 2] = 1.05 * c.mass * 9.81  # an invisible hand lifts it (no honest force)
    result, _ = ticker.advance(PASSIVE, 0, 1000, stop=REST)
    assert guards.reason(Ticker.bits(result, 0)) == "energy leak (passive creature gained energy)"


def test_a_start_pose_pressing_on_soft_constraints_is_not_a_passive_leak(kit):
    """A genome of a full run (tests/data/spring-start.json) whose start pose presses on soft
    constraints: relaxing, it gains more mechanical energy than the tolerance, all of it given back
    by its contacts and joint limits. Before physics version 10 the passive guard disqualified it."""
    genome = kit.stored("spring-start")
    config = ContestConfig(repel_seconds=0.8)  # its parts take longer to part since physics version 14
    world = C.World.of((develop(genome),), config)
    world.park()
    assert world.repel(config, C._Budget(None)) == [None]
    world.lower()  # as relaxation starts
    m, d = world.model, world.data
    ticker, mass = world.ticker, world.creatures[0].mass
    _, kin0, pot0 = ticker.energies()
    ticker.start()
    gains = []
    for chunk in range(40):
        result, _ = ticker.advance(PASSIVE, 25 * chunk, 25, stop=REST)
        mujoco.mj_forward(m, d)
        _, kin, pot = ticker.energies()
        gains.append((kin[0] + pot[0] - kin0[0] - pot0[0]) / mass)
        if result:
            break
    assert max(gains) > 2 * config.guard.passive_tolerance  # the premise: it gains energy
    assert result == REST  # at rest, no guard tripped
    assert ticker.balance_peak() < config.guard.passive_tolerance / 2
    assert C.prepare(genome, config).reason is None


def _contest_with(kit, creature: int, change, config=SHORT):
    """A contest of an arm against a box in which, from step 10 on, `change(data, c)` tampers with
    one creature (c: its CreatureIndex) after every step."""
    return _tampered(develop(kit.limb(effector=0.3)), develop(kit.box()), creature, change, config, start=10)


def _tampered(a, b, creature: int, change, config, start: int = 1, worlds: list | None = None):
    """The contest of a and b in which, from step `start` on, `change(data, c)` tampers with
    one creature (c: its CreatureIndex) after every step; `worlds` collects the arenas made."""
    worlds = [] if worlds is None else worlds
    saved = C.World.of

    def of(phenotypes, cfg, *more):
        worlds.append(saved(phenotypes, cfg, *more))
        return worlds[-1]

    def on_step(model, data, step):
        if step >= start:
            change(data, worlds[-1].creatures[creature])

    C.World.of = of
    try:
        return run_contest(a, b, config, on_step=on_step)
    finally:
        C.World.of = saved


def _lift(data, c):
    # an invisible hand: an upward force of 1.05 x the creature's weight at its root
    data.xfrc_applied[c.root, 2] = 1.05 * c.mass * 9.81


def _fling(data, c):
    data.xfrc_applied[c.root, 0] = 2000.0 * c.mass  # 2000 m/s^2


def _spin(data, c):
    data.xfrc_applied[c.root, 5] = 1e5


def _poison(data, c):
    data.qvel[c.dofs.start] = np.nan


def _leak(data, c):
    # energy from nowhere inside the creature: its joints sped up after every step
    data.qvel[c.dofs.start + 6 : c.dofs.stop] += 2.0


@pytest.mark.parametrize(
    ("creature", "change", "reasons"),
    [
        (0, _lift, ("energy leak (gained more energy than its motors supplied)",)),
        (1, _lift, ("energy leak (gained more energy than its motors supplied)",)),
        (0, _fling, ("absurd speed",)),
        (1, _spin, ("absurd angular speed", "absurd speed")),  # its corners pass 50 m/s first
        (1, _poison, ("non-finite state", "MuJoCo warning mjWARN_BADQVEL")),
        (0, _leak, ("energy leak (gained more energy than its motors supplied)",)),
    ],
)
def test_a_cheat_or_blow_up_disqualifies_the_culprit(kit, creature, change, reasons):
    r = _contest_with(kit, creature, change)
    assert r.ended == "disqualified"
    assert r.disqualified[creature] in reasons
    assert r.disqualified[1 - creature] is None
    assert r.fitness[creature] == 0.0 and r.fitness[1 - creature] == 2.0


def test_kinetic_energy_per_unit_mass_is_bounded(kit):
    r = _contest_with(kit, 0, _lift, config=dataclasses.replace(SHORT, guard=GuardConfig(max_kinetic=0.01, balance_tolerance=1e6)))
    assert r.disqualified == ("absurd kinetic energy", None)


def _needle(kit) -> Phenotype:
    """A 1 mm root carrying a 30 m needle on a spherical joint at full strength."""
    p = develop(kit.limb(joint=JointType.SPHERICAL, limit=3.0, effector=10.0))
    root, child = p.body.parts
    root = dataclasses.replace(root, size=np.array([1e-3, 1e-3, 1e-3]))
    child = dataclasses.replace(child, size=np.array([30.0, 1e-3, 1e-3]), position=np.array([15.0005, 0.0, 0.0]))
    return Phenotype(body=Body(parts=(root, child), over_limit=False), wiring=p.wiring)


def test_an_exploding_body_is_disqualified_not_rewarded(kit):
    r = run_contest(_needle(kit), develop(kit.box()), ContestConfig(seconds=2.0))
    assert r.disqualified[0] is not None and r.disqualified[1] is None
    assert r.fitness == (0.0, 2.0)


def test_a_body_mujoco_cannot_build_is_disqualified(kit):
    p = develop(kit.limb())
    root, child = p.body.parts
    broken = Phenotype(body=Body(parts=(root, dataclasses.replace(child, size=np.array([0.0, 0.1, 0.1]))), over_limit=False),
                       wiring=p.wiring)  # fmt: skip
    r = run_contest(develop(kit.box()), broken, SHORT)
    assert r.ended == "not-viable"
    assert r.disqualified[0] is None and r.disqualified[1].startswith("cannot simulate")
    assert r.fitness == (2.0, 0.0)


def test_the_guards_energy_is_mujocos(kit):
    # the compiled energy bookkeeping (bodies from cvel, motor rotors) against mj_energyPos/Vel
    world = kit.scene(kit.limb(joint=JointType.SPHERICAL, limit=2.0), kit.limb(joint=JointType.UNIVERSAL))
    m, d = world.model, world.data
    kit.set_root(world, 0, (-2.0, 0.5, 1.0), kit.quat((1, 2, 3), 0.4))
    kit.set_root(world, 1, (2.0, 0.0, 0.7))
    rng = np.random.default_rng(3)
    d.qvel[:] = rng.uniform(-3, 3, m.nv)
    cube = world.cube_body
    d.qvel[m.body_dofadr[cube] : m.body_dofadr[cube] + 6] = 0.0  # the cube rests: all else is theirs
    mujoco.mj_forward(m, d)
    total, kin, pot = world.ticker.energies()
    mujoco.mj_energyPos(m, d)
    mujoco.mj_energyVel(m, d)
    assert total == pytest.approx(d.energy[0] + d.energy[1], rel=1e-12)
    cube_potential = m.body_mass[cube] * 9.81 * d.xipos[cube, 2]
    assert kin.sum() + pot.sum() + cube_potential == pytest.approx(total, rel=1e-12)
    assert (kin > 0).all()


def test_a_part_faster_than_the_speed_guard_is_caught_even_when_its_root_is_slow(kit):
    # a 2 m arm swung at 60 rad/s: its tip moves at about 100 m/s (it would tunnel through the
    # cube), while the heavy root barely moves and every joint rate stays far below max_spin
    genome = kit.limb(root=(0.8, 0.8, 0.8), child=(2.0, 0.1, 0.1), limit=3.0)
    world = kit.scene(genome)
    kit.set_root(world, 0, (-4.0, 0.0, 3.0))
    c = world.creatures[0]
    world.data.qvel[c.dofs.start + 6] = 60.0
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    result, steps = world.ticker.advance(PASSIVE, 0, 10)
    assert guards.reason(Ticker.bits(result, 0)) == "absurd speed" and steps == 0
    assert np.linalg.norm(world.data.qvel[c.dofs.start : c.dofs.start + 3]) < 50.0


def test_a_part_below_the_speed_guard_is_not_caught(kit):
    genome = kit.limb(root=(0.8, 0.8, 0.8), child=(2.0, 0.1, 0.1), limit=3.0)
    world = kit.scene(genome)
    kit.set_root(world, 0, (-4.0, 0.0, 3.0))
    world.data.qvel[world.creatures[0].dofs.start + 6] = 15.0  # tip about 30 m/s
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    result, steps = world.ticker.advance(PASSIVE, 0, 10)
    assert Ticker.bits(result, 0) == 0 and steps == 10


# --- the chattering joint (benchmarks/PHYSICS.md, section 2) ---


def _chatterer_pair(kit):
    """The random creature whose chattering joint hid a lift of 1.05 x its weight from the
    balance when every DOF was credited at its new velocity (it flew to 29 m), and the opponent
    it met then (honesty.py's random pair 17)."""
    return kit.stored_pair("chatterer")


def test_a_lift_hidden_by_a_chattering_joint_is_caught_within_a_second(kit):
    a, b = _chatterer_pair(kit)
    honest = run_contest(a, b, ContestConfig())
    assert honest.disqualified == (None, None) and honest.ended.scored
    height = [0.0]

    def lift(data, c):
        _lift(data, c)
        height[0] = max(height[0], float(data.xpos[c.root, 2]))

    lifted = _tampered(a, b, 0, lift, ContestConfig())
    assert lifted.disqualified[0] == guards.reason(guards.ENERGY_LEAK)
    assert lifted.sim_time <= 1.0 and height[0] < 2.0


def test_the_balance_credits_each_step_with_exactly_the_work_it_did(kit):
    # the semi-implicit step changes 1/2 v.M v (M the step's mass matrix) by the work of every
    # force at the step's mean velocity; the honest ones are credited, so the credit is that
    # change plus the bias forces' work, step by step: no slack (crediting at the new velocity
    # gained 1/2 dv.M dv a step, the most on the chatterer's joints)
    a, b = _chatterer_pair(kit)
    worlds: list = []
    gaps = {0: [], 1: []}
    booked = {}

    def watch(data, _c):
        world = worlds[-1]
        m, ticker = world.model, world.ticker
        u, v = ticker._vel, data.qvel  # the velocities at the step's start and end
        def kinetic(vel, s):
            """1/2 x.M x, x: one creature's velocities in `vel` (zero elsewhere)."""
            x, mx = np.zeros(m.nv), np.zeros(m.nv)
            x[s] = vel[s]
            mujoco.mj_mulM(m, data, mx, x)
            return 0.5 * x @ mx

        for k, c in enumerate(world.creatures):
            s = slice(c.dofs.start, c.dofs.stop)
            bias = m.opt.timestep * data.qfrc_bias[s] @ (0.5 * (u[s] + v[s]))
            work = ticker.S[ticker.I[tables._S_WORK] + k]
            if k in booked:
                gaps[k].append((work - booked[k], kinetic(v, s) - kinetic(u, s) + bias))
            booked[k] = work

    honest = _tampered(a, b, 0, watch, ContestConfig(seconds=1.0), worlds=worlds)
    assert honest.disqualified == (None, None)
    for k in (0, 1):
        credit, change = np.array(gaps[k]).T
        assert len(credit) >= round(1.0 / ContestConfig().timestep) - 10  # nearly every step of the 1 s contest
        assert np.abs(credit - change).sum() <= 1e-9 * np.abs(credit).sum()


def _slack_pair(kit):
    """A random creature whose lift of 1.05 x its weight hid for 2.2 s in the slack of a balance
    crediting each force at its DOF's new velocity (it rose 3 m), and its opponent then
    (honesty.py's random pair 213 of 500)."""
    return kit.stored_pair("slack")


def test_a_lift_is_caught_within_a_second_with_no_slack_to_hide_in(kit):
    a, b = _slack_pair(kit)
    honest = run_contest(a, b, ContestConfig())
    assert honest.disqualified == (None, None) and honest.ended.scored
    lifted = _tampered(a, b, 0, _lift, ContestConfig())
    assert lifted.disqualified[0] == guards.reason(guards.ENERGY_LEAK)
    assert lifted.sim_time <= 1.0


# --- the guards as records ---


def test_the_guards_bits_reasons_and_thresholds_come_from_one_table():
    from bestiary.genome import io
    from bestiary.world import guard_config, guards, tables

    table = guard_config.GUARDS
    assert [guards.bit(g.name) for g in table] == [1 << k for k in range(len(table))]
    assert [guards.reason(guards.bit(g.name)) for g in table] == [g.reason for g in table]
    assert guards.reason(guards.bit("TOO_DEEP") | guards.bit("PUMPED")) == table[6].reason  # the first set bit
    config = GuardConfig(max_speed=41.0, constraint_tolerance=3.5, max_penetration=0.03)
    world = C.build_world(io.load("example:worm"), None, C.ContestConfig(guard=config), visual=False)
    for guard in table:  # every threshold a guard names reaches the compiled loop's float table
        for name in guard.thresholds:
            assert world.ticker.F[tables.threshold(name)] == getattr(config, name), name


def test_a_guard_past_the_bit_budget_or_with_an_unknown_threshold_is_refused_when_built():
    from bestiary.world.guard_config import GUARDS, Guard, guard_bits

    with pytest.raises(ValueError, match="9 guards, but a loop result holds 8 bits a creature .* NINTH does not fit"):
        guard_bits((*GUARDS, Guard("NINTH", "one too many")))
    with pytest.raises(ValueError, match=r"GUARDS\[0\] \(SLOW\): max_slowness is no GuardConfig field"):
        guard_bits((Guard("SLOW", "too slow", ("max_slowness",)),))
    with pytest.raises(ValueError, match="the name NON_FINITE is given twice"):
        guard_bits((GUARDS[0], GUARDS[0]))
