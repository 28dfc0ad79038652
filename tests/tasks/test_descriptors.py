"""How a body moved and met the others in a contest for the cube (bestiary.trial.Behaviour's
opponent_impulse, ground_share, roll, roll_net): the loop's accounts (world.track.DESCRIBE) on
staged scenes against what mechanics says they must be, and the rules that tell crawl, roll and
walk apart (bestiary.analysis.strategy) on hand-made descriptors."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary.analysis.strategy import ROLL, STAY, WALK, strategies
from bestiary.genome.model import FACES, Connection, Genome, Node
from bestiary.trial import Behaviour, ContestResult
from bestiary.world import mjdata, track
from bestiary.world.loop import ACTIVE
from bestiary.world.tables import _C_DIM, _C_EFC

BOX = Genome(nodes=(Node(dimensions=(0.3, 0.3, 0.2)),))  # 0.2 m high: its centre 0.1 m up on the ground
# a small box (the root) on a broad slab: the slab below, the root never reaches the ground
TEE = Genome(nodes=(Node(dimensions=(0.1, 0.1, 0.1), connections=(Connection(child=1, face=FACES.index("-z")),)),
                    Node(dimensions=(0.1, 0.6, 0.6))))  # fmt: skip  (a child's x runs along its connection)
IMPULSE, GROUND, ROLL_SUM, NET_X, NET_Y = range(5)  # the columns of Ticker.described_body()
QUARTER_X = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # turned 90 degrees about x: body z along -y
UPRIGHT = (1.0, 0.0, 0.0, 0.0)


def _staged(place, a: Genome = BOX, b: Genome = BOX) -> C.World:  # type: ignore[no-untyped-def]
    """Two creatures in the cube's arena, at rest, then moved (and set moving) by `place(world)`
    before the loop starts."""
    world = C.build_world(a, b, C.ContestConfig(), visual=False)
    world.data.qvel[:] = 0.0
    place(world)
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    return world


def _move(world: C.World, k: int, xyz, quat=UPRIGHT, spin=(0.0, 0.0, 0.0)) -> None:  # type: ignore[no-untyped-def]
    """Creature k's root at `xyz` turned by `quat`, spinning at `spin` (rad/s, in its own frame)."""
    c = world.creatures[k]
    world.data.qpos[c.qpos.start : c.qpos.start + 7] = (*xyz, *quat)
    world.data.qvel[c.dofs.start + 3 : c.dofs.start + 6] = spin


def _far(world: C.World) -> None:
    _move(world, 1, (3.0, 0.0, 0.1))  # the other box, on the ground out of the way


def _stacked(world: C.World) -> None:
    _move(world, 0, (-2.0, 0.0, 0.1 - 0.001))  # on the ground, 1 mm into it
    _move(world, 1, (-2.0, 0.0, 0.3 - 0.002))  # on top of the first, 1 mm into it


# --- opponent_impulse ------------------------------------------------------------------------


def test_a_box_resting_on_the_other_exchanges_its_weight_times_the_time():
    world = _staged(_stacked)
    m, d = world.model, world.data
    steps = 500  # 2 s
    world.ticker.advance(ACTIVE, 0, steps)
    a, b = world.ticker.described_body()
    top = world.creatures[1]
    mass, vz = float(m.body_subtreemass[top.root]), float(d.qvel[top.dofs.start + 2])
    # the top box's momentum: sum of (N - m g) dt = m (v_end - 0), the normal forces all it gets upward
    expected = mass * (-float(m.opt.gravity[2]) * steps * m.opt.timestep + vz)
    assert a[IMPULSE] == b[IMPULSE]  # exchanged: the same for both
    assert a[IMPULSE] == pytest.approx(expected, rel=1e-3)
    assert abs(vz) < 0.01  # at rest on the lower box by then: the impulse is the weight times the time


def test_the_loop_reads_mjdata_efc_force_where_the_bindings_see_it():
    world = _staged(_stacked)
    efc = world.ticker._struct[2]  # the view of mjData.efc_force, the pointer (world.mjdata.struct_views)
    for step in range(3):
        world.ticker.advance(ACTIVE, step, 1)
        assert world.data.nefc > 0 and int(efc[0]) == mjdata.address(world.data.efc_force)


def test_a_steps_impulse_is_mj_contact_forces_normal_between_the_two_times_the_timestep():
    # the accounts are taken after mj_step2, whose constraint forces belong to the step's contacts:
    # taken before it (with the step's position stage), they read the last step's forces instead
    world = _staged(_stacked)
    m, d, ticker = world.model, world.data, world.ticker
    ticker.advance(ACTIVE, 0, 100)
    before = ticker.described_body()[0, IMPULSE]
    ticker.advance(ACTIVE, 100, 1)  # d now holds that step's contacts and constraint forces
    owner = {int(g): k for k, c in enumerate(world.creatures) for g in np.flatnonzero(np.isin(m.geom_bodyid, c.bodies))}
    force, between = np.zeros(6), 0.0
    pairs = 0
    for i in range(d.ncon):
        con = d.contact[i]
        sides = owner.get(int(con.geom[0])), owner.get(int(con.geom[1]))
        if con.exclude == 0 and None not in sides and sides[0] != sides[1]:
            mujoco.mj_contactForce(m, d, i, force)
            between += force[0]
            pairs += 1
            assert ticker.ci[i, ticker.I[_C_DIM]] == con.dim == 3 and ticker.ci[i, ticker.I[_C_EFC]] == con.efc_address
    assert pairs >= 4 and between > 0.0  # the corners of the top box's face
    assert ticker.described_body()[0, IMPULSE] - before == pytest.approx(between * m.opt.timestep, rel=1e-12, abs=1e-12)


def test_boxes_apart_exchange_nothing_and_a_contest_reports_the_impulse():
    world = _staged(lambda w: (_move(w, 0, (-2.0, 0.0, 0.1)), _far(w)))
    world.ticker.advance(ACTIVE, 0, 100)
    assert (world.ticker.described_body()[:, IMPULSE] == 0.0).all()
    r = C.contest(BOX, BOX, C.ContestConfig(seconds=1.0))  # each in its zone: they never meet
    assert [x.opponent_impulse for x in r.behaviour] == [0.0, 0.0]


# --- ground_share ----------------------------------------------------------------------------


def test_the_root_on_the_ground_counts_every_step_and_on_the_opponent_none():
    world = _staged(_stacked)
    world.ticker.advance(ACTIVE, 0, 200)
    a, b = world.ticker.described_body()
    assert a[GROUND] == 200  # the lower box: on the ground throughout
    assert b[GROUND] == 0  # the upper box touches the lower one, never the ground


def test_a_box_held_up_then_dropped_touches_the_ground_only_once_landed():
    world = _staged(lambda w: (_move(w, 0, (-2.0, 0.0, 0.1 + 0.5)), _far(w)))  # 0.5 m up
    fall = math.sqrt(2 * 0.5 / 9.81) / world.model.opt.timestep  # steps to the ground: 80
    world.ticker.advance(ACTIVE, 0, 70)  # still falling
    assert world.ticker.described_body()[0, GROUND] == 0
    world.ticker.advance(ACTIVE, 70, 180)
    grounded = world.ticker.described_body()[0, GROUND]
    assert 250 - fall - 15 < grounded <= 250 - fall + 1  # from its landing on (but for a bounce or two)


def _on_the_ground(world: C.World, k: int, quat) -> None:  # type: ignore[no-untyped-def]
    """Creature k turned by `quat` at x = -2, its lowest corner 1 mm into the ground."""
    _move(world, k, (-2.0, 0.0, 1.0), quat)
    mujoco.mj_kinematics(world.model, world.data)
    world.data.qpos[world.creatures[k].qpos.start + 2] -= world.corners(k)[..., 2].min() + 0.001


def test_only_the_root_part_counts():
    probe = _staged(lambda w: (_move(w, 0, (-2.0, 0.0, 1.0)), _far(w)), a=TEE)
    root, slab = probe.creatures[0].bodies
    below = probe.data.xpos[slab] - probe.data.xpos[root]
    assert below == pytest.approx([0.0, 0.0, -0.1], abs=1e-9)  # upright, the slab is under the root, face to face
    on_slab = _staged(lambda w: (_on_the_ground(w, 0, UPRIGHT), _far(w)), a=TEE)
    on_root = _staged(lambda w: (_on_the_ground(w, 0, (0.0, 1.0, 0.0, 0.0)), _far(w)), a=TEE)  # upside down
    for world in (on_slab, on_root):
        world.ticker.advance(ACTIVE, 0, 50)
    assert on_slab.ticker.described_body()[0, GROUND] == 0  # its body lies on the ground, its root does not
    assert on_root.ticker.described_body()[0, GROUND] == 50


def test_a_contest_reports_the_share_of_its_steps():
    r = C.contest(BOX, BOX, C.ContestConfig(seconds=1.0))
    assert r.ended in ("time", "still")
    for x in r.behaviour:  # a box resting on the ground (placed with its face at z = 0, it settles in a step)
        assert x.ground_share is not None and 0.99 <= x.ground_share <= 1.0


# --- roll ------------------------------------------------------------------------------------


def _spinning(quat, spin) -> C.World:  # type: ignore[no-untyped-def]
    """Creature a flying 3 m up, turned by `quat` and spinning at `spin` (its own frame)."""
    return _staged(lambda w: (_move(w, 0, (-2.0, 0.0, 3.0), quat, spin), _far(w)))


STEPS = 125  # 0.5 s of free fall: 1.2 m, far from the ground
W = 4.0  # rad/s


def test_a_box_turned_over_about_a_horizontal_axis_rolls_the_angle_it_turned():
    world = _spinning(UPRIGHT, (W, 0.0, 0.0))  # about x: horizontal
    world.ticker.advance(ACTIVE, 0, STEPS)
    row = world.ticker.described_body()[0]
    turned = W * (STEPS - 1) * world.model.opt.timestep  # between the kinematics of the first and the last step
    assert row[ROLL_SUM] == pytest.approx(turned, rel=1e-6)
    assert row[NET_X] == pytest.approx(turned, rel=1e-6) and abs(row[NET_Y]) < 1e-9  # about +x
    assert world.ticker.described_body()[1, ROLL_SUM] < 1e-5  # the other box rested


def test_a_box_lying_on_its_side_rolls_about_its_own_z_axis():
    # its z axis horizontal (along -y), spun about it: the body's z axis stays where it is, the box rolls
    world = _spinning(QUARTER_X, (0.0, 0.0, W))
    world.ticker.advance(ACTIVE, 0, STEPS)
    row = world.ticker.described_body()[0]
    turned = W * (STEPS - 1) * world.model.opt.timestep
    assert row[ROLL_SUM] == pytest.approx(turned, rel=1e-6)
    assert abs(row[NET_X]) < 1e-9 and row[NET_Y] == pytest.approx(-turned, rel=1e-6)  # about -y


def test_spinning_about_the_vertical_adds_nothing_whichever_way_the_box_lies():
    for quat, spin in ((UPRIGHT, (0.0, 0.0, W)), (QUARTER_X, (0.0, W, 0.0))):  # its own y is vertical once turned
        world = _spinning(quat, spin)
        world.ticker.advance(ACTIVE, 0, STEPS)
        assert abs(world.ticker.described_body()[0, ROLL_SUM]) < 1e-6
        assert np.linalg.norm(world.data.qvel[world.creatures[0].dofs.start + 3 :][:3]) == pytest.approx(W)  # spun on


def _turned_by_hand(world: C.World, angles) -> np.ndarray:  # type: ignore[no-untyped-def]
    """described_body() after the loop's accounts (world.track.follow) of steps in which creature
    a's root is turned, by hand, to each of `angles` about the world's x axis in turn."""
    ticker, d = world.ticker, world.data
    root = world.creatures[0].root
    ticker.start()
    for step, angle in enumerate(angles):
        c, s = math.cos(angle), math.sin(angle)
        d.xmat[root] = (1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
        track.follow(ticker.buf, ticker.cf, ticker.ci, 0, ticker.I, ticker.F, ticker.S, step)
    return ticker.described_body()[0]


def test_rocking_adds_to_the_roll_and_cancels_in_the_net_roll():
    world = _staged(lambda w: (_move(w, 0, (-2.0, 0.0, 0.1)), _far(w)))
    rocked = _turned_by_hand(world, [0.3 * (-1) ** k for k in range(21)])  # 20 swings of 0.6 rad
    assert rocked[ROLL_SUM] == pytest.approx(20 * 0.6, rel=1e-12)
    assert abs(rocked[NET_X]) < 1e-12 and abs(rocked[NET_Y]) < 1e-12
    rolled = _turned_by_hand(world, [0.3 * k for k in range(21)])  # on over the same 12 rad: two whole turns
    assert rolled[ROLL_SUM] == pytest.approx(20 * 0.3, rel=1e-12)
    assert rolled[NET_X] == pytest.approx(20 * 0.3, rel=1e-12) and abs(rolled[NET_Y]) < 1e-12


def test_a_resting_contest_rolls_nothing():
    r = C.contest(BOX, BOX, C.ContestConfig(seconds=1.0))
    for x in r.behaviour:
        assert x.roll is not None and x.roll_net is not None and 0.0 <= x.roll_net <= x.roll < 1e-3


# --- old records -----------------------------------------------------------------------------


OLD = {"first_touch": 2.0, "falling_at_touch": False, "fall": 0.0, "travel": 1.0, "reach": 0.3, "cube_moved": 0.0,
       "opponent_contact": 0.0, "opponent_pushed": 0.0, "cover": 0.0}  # fmt: skip


def test_a_record_without_the_new_descriptors_still_reads_and_is_named_as_before():
    old = Behaviour(**OLD)
    assert old.opponent_impulse is None and old.ground_share is None and old.roll is None and old.roll_net is None
    result = ContestResult(fitness=(1.0, 1.0), distance=(1.0, 1.0), disqualified=(None, None), sim_time=8.0,
                           steps=2000, ended="time", cost=0, behaviour=(OLD, OLD))  # fmt: skip
    assert result.behaviour == (old, old)
    assert strategies(old, 0.3) == ("crawl, roll or walk",)


# --- the rules -------------------------------------------------------------------------------


TRAVELLER = Behaviour(**OLD, opponent_impulse=0.0, ground_share=0.5, roll=1.0, roll_net=0.5)


def _gaits(b: Behaviour) -> tuple[str, ...]:
    return tuple(n for n in strategies(b, 1.0) if n in ("roll", "walk", "crawl", "crawl, roll or walk"))


def test_roll_is_a_whole_turn_over_net_of_rocking():
    assert _gaits(dataclasses.replace(TRAVELLER, roll=ROLL, roll_net=ROLL)) == ("roll",)
    assert _gaits(dataclasses.replace(TRAVELLER, roll=ROLL, roll_net=ROLL, ground_share=0.0)) == ("roll",)  # not walk
    assert "roll" not in _gaits(dataclasses.replace(TRAVELLER, roll=50.0, roll_net=ROLL * 0.9))  # rocking: roll sums, net does not
    assert "roll" not in _gaits(dataclasses.replace(TRAVELLER, roll_net=ROLL, travel=STAY / 2))  # rolled in place: not there


def test_walk_is_a_root_mostly_off_the_ground():
    assert _gaits(dataclasses.replace(TRAVELLER, ground_share=WALK * 0.9)) == ("walk",)
    assert _gaits(dataclasses.replace(TRAVELLER, ground_share=WALK)) == ("crawl",)
    assert _gaits(dataclasses.replace(TRAVELLER, ground_share=0.0, falling_at_touch=True)) == ()  # fell onto the cube


def test_crawl_is_neither():
    assert _gaits(TRAVELLER) == ("crawl",)
    assert _gaits(dataclasses.replace(TRAVELLER, ground_share=1.0, roll_net=ROLL * 0.99)) == ("crawl",)
    assert _gaits(dataclasses.replace(TRAVELLER, first_touch=None)) == ()  # never got to the cube


# --- cube_carried, cube_loose ----------------------------------------------------------------


def _cube(world: C.World) -> slice:
    m = world.model
    at = m.jnt_qposadr[m.body_jntadr[world.target_body]]
    return slice(at, at + 7)


def _cube_speed(world: C.World, vx: float) -> None:
    m = world.model
    world.data.qvel[m.jnt_dofadr[m.body_jntadr[world.target_body]]] = vx


def _riding(world: C.World) -> None:
    _move(world, 0, (0.0, 0.0, 0.5 + 0.1 - 0.001))  # on top of the cube, 1 mm into it
    _far(world)
    _cube_speed(world, 3.0)  # the cube slides along x (0.46 m before friction stops it), the box riding on it


def _batted(world: C.World) -> None:
    _move(world, 0, (-0.25 - 0.15 + 0.001, 0.0, 0.1))  # against the cube's -x face, 1 mm into it
    _far(world)
    _cube_speed(world, 3.0)  # the cube slides away from the box


def _cube_travel(place) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """(the loop's accounts, the same accounts kept here from each step's contacts and target
    position, which a step leaves in mjData: its position stage's), over 1 s."""
    world = _staged(place)
    m, d = world.model, world.data
    cube_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == world.target_body}
    mine = [set(int(g) for g in range(m.ngeom) if m.geom_bodyid[g] in set(c.bodies)) for c in world.creatures]
    kept = np.zeros((2, 2))
    touched, last = [False, False], None
    for step in range(250):
        world.ticker.advance(ACTIVE, step, 1)
        now = d.xpos[world.target_body, :2].copy()
        touching = [any(con.exclude == 0 and ({int(con.geom[0]), int(con.geom[1])} & cube_geoms)
                        and ({int(con.geom[0]), int(con.geom[1])} & mine[k]) for con in d.contact[: d.ncon])
                    for k in (0, 1)] if d.ncon else [False, False]
        for k in (0, 1):
            touched[k] = touched[k] or touching[k]
            if last is not None:
                moved = float(np.hypot(*(now - last)))
                if touching[k]:
                    kept[k, 0] += moved
                elif not touching[1 - k] and touched[k]:
                    kept[k, 1] += moved
        last = now
    return world.ticker.described_target(), kept


def test_a_cube_sliding_with_a_box_on_it_is_carried_not_loose():
    loop, kept = _cube_travel(_riding)
    assert loop == pytest.approx(kept, abs=1e-12)
    (carried, loose), (other_carried, other_loose) = loop
    assert carried > 0.05  # the box rode the cube a while before sliding off its front
    assert other_carried == other_loose == 0.0  # the far box never touched it


def test_a_cube_sliding_away_from_the_box_that_touched_it_is_loose():
    loop, kept = _cube_travel(_batted)
    assert loop == pytest.approx(kept, abs=1e-12)
    carried, loose = loop[0]
    assert loose > 0.2 and carried < 0.05  # touched only at the start, then the cube slid away on its own


def test_walking_away_with_the_cube_and_batting_and_catching_it_are_named():
    from bestiary.analysis.strategy import CARRIED, LOOSE, WITH_IT

    base = Behaviour(first_touch=0.5, falling_at_touch=False, fall=0.0, travel=1.0, reach=0.3, cube_moved=0.8,
                     opponent_contact=0.0, opponent_pushed=0.0, cover=0.5, cube_carried=CARRIED * 2, cube_loose=0.0)
    assert "walk away with the cube" in strategies(base, 0.3)
    assert "walk away with the cube" not in strategies(dataclasses.replace(base, cube_carried=CARRIED / 2), 0.3)
    assert "walk away with the cube" not in strategies(dataclasses.replace(base, travel=CARRIED / 2), 0.3)
    batter = dataclasses.replace(base, cube_carried=0.1, cube_loose=LOOSE * 2)
    assert "bat and catch" in strategies(batter, WITH_IT / 2)
    assert "bat and catch" not in strategies(batter, WITH_IT * 2)  # batted away, not caught
    assert "bat and catch" not in strategies(dataclasses.replace(batter, cube_loose=None), WITH_IT / 2)  # old record
