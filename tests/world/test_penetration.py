"""The held-interpenetration guard: a part kept deeper than max_penetration in the ground or the
cube is disqualified; impacts (a few steps deep) and resting loads are not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bestiary.contest import ContestConfig, run_contest
from bestiary.genome import io
from bestiary.world import guards
from bestiary.world.guards import GuardConfig

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "genomes"
HELD = guards.reason(guards.TOO_DEEP)


def _pair():
    return io.load(EXAMPLES / "still.json"), io.load(EXAMPLES / "worm.json")


class _SoftGround:
    """From the first step on, a ground that gives way (what a hole in the contact model would
    allow a creature to exploit); records the deepest part-ground contact of each step."""

    def __init__(self) -> None:
        self.depth: list[float] = []

    def __call__(self, m, d, step: int) -> None:
        ground = m.geom("ground").id
        if step == 1:
            m.geom_solref[ground] = (0.3, 1.0)
            m.geom_solimp[ground] = (0.5, 0.6, 0.001, 0.5, 2.0)
        n = d.ncon
        on_ground = (d.contact.geom[:n] == ground).any(axis=1)
        self.depth.append(float(-d.contact.dist[:n][on_ground].min()) if on_ground.any() else 0.0)


def test_a_creature_sunk_into_the_ground_is_disqualified_for_held_interpenetration():
    a, b = _pair()
    unguarded = _SoftGround()
    free = run_contest(a, b, ContestConfig(seconds=2.0, guard=GuardConfig(max_penetration=10.0)), on_step=unguarded)
    assert free.disqualified == (None, None)
    held = np.array(unguarded.depth) > 0.02
    assert held.sum() * free.sim_time / free.steps > 0.5  # deeper than 2 cm for over half a second

    guarded = _SoftGround()
    caught = run_contest(a, b, ContestConfig(seconds=2.0), on_step=guarded)
    assert caught.ended == "disqualified" and HELD in caught.disqualified  # the one that sank deeper first
    # caught at the second slow check past 2 cm: within two guard intervals of first going that deep
    first = int(np.argmax(np.array(guarded.depth) > 0.02))
    interval = GuardConfig().interval
    assert first < caught.steps <= first + 2 * interval + 1


def test_resting_and_honest_contacts_are_not_caught():
    a, b = _pair()
    result = run_contest(a, b, ContestConfig(seconds=2.0))
    assert result.disqualified == (None, None) and result.ended.scored


@pytest.mark.parametrize("depth", [-0.1, 11.0])
def test_max_penetration_is_bounded(depth):
    with pytest.raises(ValueError, match="max_penetration"):
        GuardConfig(max_penetration=depth)


class _PartDepths:
    """Records, after every step, each part's deepest contact with the ground or the cube."""

    def __init__(self) -> None:
        self.depths: list[dict[str, float]] = []

    def __call__(self, m, d, step: int) -> None:
        world = {m.geom("ground").id, m.geom("cube").id}
        deepest: dict[str, float] = {}
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            if (g1 in world) != (g2 in world):
                part = m.body(m.geom_bodyid[g2 if g1 in world else g1]).name
                deepest[part] = max(deepest.get(part, 0.0), -float(d.contact.dist[i]))
        self.depths.append(deepest)


def test_two_parts_in_passing_impacts_at_two_checks_are_not_held(kit):
    # An 8-part creature of a v8 full run (generation 65) that pounds the ground: at 7.0 s one
    # part is 22 mm deep at a slow check, and 100 ms later another part 27 mm at the next. The
    # guard of physics version 8 took the creature's deepest part at each check and disqualified
    # it; neither part stayed that deep.
    a, b = kit.stored_pair("pounder")
    config = ContestConfig()
    seen = _PartDepths()
    result = run_contest(a, b, config, on_step=seen)
    assert HELD not in result.disqualified

    interval = config.guard.interval
    limit = config.guard.max_penetration
    # the premise: at two slow checks in a row, some part deeper than the limit, but never the same
    deep_at = [{p for p, x in seen.depths[s - 1].items() if x > limit}
               for s in range(interval, len(seen.depths) + 1, interval)]  # fmt: skip
    passing = [k for k in range(1, len(deep_at)) if deep_at[k] and deep_at[k - 1]]
    assert passing and all(not (deep_at[k] & deep_at[k - 1]) for k in passing)
