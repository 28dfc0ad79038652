"""Jumping: one creature on flat ground, alone (after Sims' companion work on jumping).

Placement: as walking's, the lowest corner on the ground and the centre of mass above the origin
(tasks.travel.centre). Score: the height the creature's lowest point reaches above the ground
during the trial, m: the compiled loop follows its lowest box corner every step
(world.track.LOWEST), so only a creature wholly off the ground scores. Fitness: that height in
metres (>= 0).
"""

from __future__ import annotations

from bestiary.tasks import CREATURES
from bestiary.tasks.base import Measure, ScoreKind, World
from bestiary.tasks.travel import Alone
from bestiary.world import track
from bestiary.world.scene import GROUND


class Jump(Alone):
    """Height jumped: the highest the lowest point of the creature rose."""

    name = "jump"
    creatures = CREATURES["jump"]
    scene = GROUND
    score_kind = ScoreKind("height jumped", "m", lower_is_better=False)
    fitness_label = "fitness (height jumped, m)"
    tracks = track.LOWEST

    def measure(self, world: World) -> Measure:
        height = max(0.0, float(world.tracked()[0, 0]))
        return Measure((height,), (height,), (0.0,))
