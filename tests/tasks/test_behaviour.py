"""What a creature did in a contest for the cube (issue 27 item 1): the loop's accounts
(world.track.DESCRIBE) on staged scenes, the descriptors of real contests, and run.db keeping them."""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from pathlib import Path

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary.genome import io
from bestiary.genome.model import Genome, Node
from bestiary.trial import Behaviour, ContestResult
from bestiary.world.loop import ACTIVE

BOX = Genome(nodes=(Node(dimensions=(0.3, 0.3, 0.2)),))
FIRST, FALLING, ZMIN, OPP, PUSH, COVER = range(6)  # the columns of Ticker.described()


def _staged(place) -> C.World:  # type: ignore[no-untyped-def]
    """Two boxes in the cube's arena, moved by `place(world)` before the loop starts."""
    world = C.build_world(BOX, BOX, C.ContestConfig(), visual=False)
    place(world)
    world.data.qvel[:] = 0.0
    mujoco.mj_forward(world.model, world.data)
    world.ticker.start()
    return world


def _move(world: C.World, k: int, xyz: tuple[float, float, float]) -> None:
    q = world.creatures[k].qpos.start
    world.data.qpos[q : q + 3] = xyz
    world.data.qpos[q + 3 : q + 7] = (1.0, 0.0, 0.0, 0.0)


def test_a_box_dropped_onto_the_cube_touches_it_falling_and_covers_it():
    def place(world: C.World) -> None:
        _move(world, 0, (0.0, 0.0, 0.5 + 0.1 + 0.4))  # 0.4 m above the cube's top
        _move(world, 1, (3.0, 0.0, 0.1))  # the other far away, on the ground

    world = _staged(place)
    z0 = world.data.subtree_com[world.creatures[0].root][2]
    world.ticker.advance(ACTIVE, 0, 250)  # 1 s: fallen onto the cube
    first, falling, zmin, opp, push, cover = world.ticker.described()[0]
    fall_time = float(np.sqrt(2 * 0.4 / 9.81))  # s, to the cube's top
    assert first * world.model.opt.timestep == pytest.approx(fall_time, abs=0.02)
    assert falling == 1.0 and z0 - zmin == pytest.approx(0.4, abs=0.02)
    assert cover > 150 and opp == 0.0
    assert world.ticker.described()[1][FIRST] == 0.0  # the far box never touched it


def test_two_boxes_side_by_side_touch_each_other_and_count_the_steps():
    def place(world: C.World) -> None:
        _move(world, 0, (-2.0, 0.0, 0.1))
        _move(world, 1, (-2.0 + 0.3 - 0.002, 0.0, 0.1))  # 2 mm into the first: in contact

    world = _staged(place)
    world.ticker.advance(ACTIVE, 0, 50)
    a, b = world.ticker.described()
    assert a[OPP] > 0 and a[OPP] == b[OPP]  # touching is mutual
    assert a[PUSH] > 0.0  # the contact pushed them apart a little: the opponent moved meanwhile
    assert a[FIRST] == 0.0 and b[FIRST] == 0.0 and a[COVER] == 0.0


def test_a_contest_reports_each_creatures_behaviour():
    pusher, tree = io.load("example:legs_many"), io.load("example:tree")
    r = C.contest(pusher, tree, C.ContestConfig())
    a, b = r.behaviour
    assert a.first_touch is not None and 0.0 < a.first_touch < r.sim_time and a.falling_at_touch is False
    assert a.travel > 0.5 and a.cube_moved > 0.05 and 0.0 < a.cover < 1.0
    assert b.first_touch is None and b.falling_at_touch is None and b.cover == 0.0 and b.travel < 0.1
    assert a.cube_moved == b.cube_moved
    still = C.contest(io.load("example:still"), io.load("example:still"), C.ContestConfig(seconds=2.0))
    for x in still.behaviour:
        assert x.first_touch is None and x.travel < 0.01 and x.fall < 0.01 and x.opponent_contact == 0.0


def test_other_tasks_and_unscored_contests_describe_nothing():
    assert C.solo(BOX, C.ContestConfig(task="walk", seconds=1.0)).behaviour == ()
    cut = C.contest(BOX, BOX, C.ContestConfig(seconds=1.0, max_cost=10))
    assert cut.ended == "cut" and cut.behaviour == ()


def test_the_behaviour_survives_to_dict_and_back():
    r = C.contest(io.load("example:legs_many"), io.load("example:tree"), C.ContestConfig(seconds=2.0))
    again = ContestResult(**json.loads(json.dumps(r.to_dict())) | {"distance": r.distance, "reach": r.reach})
    assert again.behaviour == r.behaviour and all(isinstance(b, Behaviour) for b in again.behaviour)


def test_run_db_keeps_each_sides_behaviour(tmp_path: Path):
    from bestiary.evolution.config import RunConfig
    from bestiary.evolution.run import evolve

    config = RunConfig(population=4, generations=1, workers=1, seed=2,
                       contest=dataclasses.replace(C.ContestConfig(), seconds=1.0))
    evolve(config, tmp_path / "run")
    with sqlite3.connect(tmp_path / "run" / "run.db") as db:
        rows = db.execute("SELECT ended, behaviour_a, behaviour_b FROM contests").fetchall()
    scored = [r for r in rows if r[0] in ("time", "still")]
    assert scored
    for _, a, b in scored:
        for text in (a, b):
            assert set(json.loads(text)) == {f.name for f in dataclasses.fields(Behaviour)}
