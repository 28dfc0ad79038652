"""The held-interpenetration guard: a part kept deeper than max_penetration in the ground or the
cube is disqualified; impacts (a few steps deep) and resting loads are not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bestiary.contest import ContestConfig, run_contest
from bestiary.genome import io
from bestiary.genome.model import JointType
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


class _GivingWay(_PartDepths):
    """Within its window of contest steps, a part's contacts give way (softer than the ground,
    and taking priority over it), so that it sinks; after the window it is pushed back out."""

    def __init__(self, windows: dict[str, tuple[int, int]]) -> None:
        super().__init__()
        self.windows = windows
        self.saved: dict[str, tuple] = {}

    def __call__(self, m, d, step: int) -> None:
        for name, (first, last) in self.windows.items():
            g = m.geom(name).id
            if name not in self.saved:
                self.saved[name] = (m.geom_solref[g].copy(), m.geom_solimp[g].copy(), int(m.geom_priority[g]))
            if first <= step <= last:
                m.geom_solref[g], m.geom_solimp[g], m.geom_priority[g] = (0.3, 1.0), (0.5, 0.6, 0.001, 0.5, 2.0), 5
            else:
                m.geom_solref[g], m.geom_solimp[g], m.geom_priority[g] = self.saved[name]
        super().__call__(m, d, step)


def _deep_at_checks(seen: _PartDepths, config: ContestConfig) -> list[set[str]]:
    """At each slow check, the parts deeper than max_penetration (as the last step left them)."""
    interval, limit = config.guard.interval, config.guard.max_penetration
    return [{p for p, x in seen.depths[s - 1].items() if x > limit} for s in range(interval, len(seen.depths) + 1, interval)]


def test_two_parts_in_passing_impacts_at_two_checks_are_not_held(kit):
    """One part deep at a slow check and another at the next, each back out in between, holds
    nothing (physics version 9; version 8 took the creature's deepest part at each check and
    disqualified, as it did a pounding 8-part creature of a v8 full run). The same part deep at
    both checks is held."""
    creature = kit.limb(joint=JointType.REVOLUTE, limit=0.3, root=(0.4, 0.4, 0.2), child=(0.4, 0.4, 0.2))
    config = ContestConfig(seconds=1.5)
    # the root's contacts give way from step 100 to the check of step 200, the child's from 140 to 225
    passing = _GivingWay({"a/0": (100, 200), "a/1": (140, 225)})
    result = run_contest(creature, kit.box(), config, on_step=passing)
    deep = _deep_at_checks(passing, config)
    assert deep[6:10] == [set(), {"a/0"}, {"a/1"}, set()]  # the premise: checks at steps 175 to 250
    assert result.disqualified == (None, None) and result.ended == "time"

    held = _GivingWay({"a/0": (100, 225)})
    result = run_contest(creature, kit.box(), config, on_step=held)
    assert _deep_at_checks(held, config)[7:9] == [{"a/0"}, {"a/0"}]
    assert result.disqualified[0] == HELD and result.steps == 225
