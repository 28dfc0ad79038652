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
