"""Walking: one creature on flat ground, no cube, no opponent.

Placement: the relaxed creature keeps its pose and is moved so that its centre of mass is above
the origin and its lowest corner on the ground (a seed turns it about z and shifts it sideways,
arena.jitter). Score: the horizontal distance its centre of mass travels from that start to the
end of the trial, m. Fitness: that distance in metres (>= 0; a creature that stays put has 0,
as does a disqualified one), so offspring are apportioned by how far each walked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from bestiary.tasks.base import Measure, ScoreKind, Task, World, com_travel
from bestiary.world import arena


def centre(world: World, k: int, height: float | None, placement_seed: int | None) -> None:
    """Move creature k, turned by the seed's jitter, so that its centre of mass is above the
    origin (shifted sideways by the jitter), with its lowest corner at z = 0 (`height` None) or
    its centre of mass at z = height."""
    d, c = world.data, world.creatures[k]
    turn, shift = (0.0, 0.0) if placement_seed is None else arena.jitter(placement_seed, k)
    c_ = np.array([[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0.0, 0.0, 1.0]])
    com = c_ @ d.subtree_com[c.root]
    lowest = float((world.corners(k).reshape(-1, 3) @ c_.T)[:, 2].min())
    dz = -lowest if height is None else height - com[2]
    start = c.qpos.start
    d.qpos[start : start + 7] = arena.transform_free(d.qpos[start : start + 7], turn,
                                                     np.array([-com[0], shift - com[1], dz]))


class Walk(Task):
    """Distance walked on flat ground."""

    name = "walk"
    scene = arena.Scene(ground=True, cube=False)
    creatures = (1,)
    score_kind = ScoreKind("distance walked", "m", lower_is_better=False)
    fitness_label = "fitness (distance walked, m)"

    def place(self, world: World, placement_seed: int | None) -> None:
        for k in range(len(world.creatures)):
            centre(world, k, None, placement_seed)

    def measure(self, world: World) -> Measure:
        dist = tuple(float(math.hypot(*com_travel(world, k)[:2])) for k in range(len(world.creatures)))
        return Measure(dist, dist, (0.0,) * len(dist))

    def fitness(self, scores: Sequence[float]) -> tuple[float, float]:
        return max(0.0, float(scores[0])), 0.0
