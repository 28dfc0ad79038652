"""Swimming: one creature in water, no ground, no gravity (neutral buoyancy), no cube.

The medium is MuJoCo's inertia-box fluid model with the density and viscosity of water
(WATER_DENSITY kg/m^3, WATER_VISCOSITY Pa s): each body feels the drag and viscous forces of
the box with its inertia (MuJoCo's manual, "Fluid forces"). Internal forces cannot move a centre
of mass (the loop's momentum projection), but fluid forces are external (they are in
qfrc_passive's root rows), so a creature swims only by pushing water.

Relaxation runs in the water too (no ground, no gravity: the creature settles as the water damps
it). Placement: the centre of mass at SWIM_DEPTH above the origin (a seed turns it about z and
shifts it sideways). Score: the distance its centre of mass travels from that start, in any
direction, m; fitness: that distance in metres (>= 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from bestiary.tasks.base import Measure, ScoreKind, Task, World, com_travel
from bestiary.tasks.walk import centre
from bestiary.world import arena

WATER_DENSITY = 1000.0  # kg/m^3
WATER_VISCOSITY = 0.0009  # Pa s, water at 25 degrees C
SWIM_DEPTH = 1.0  # m: height of the start's centre of mass (there is no ground: for the camera)


class Swim(Task):
    """Distance swum in water."""

    name = "swim"
    scene = arena.Scene(ground=False, cube=False, gravity=0.0, density=WATER_DENSITY, viscosity=WATER_VISCOSITY)
    creatures = (1,)
    score_kind = ScoreKind("distance swum", "m", lower_is_better=False)
    fitness_label = "fitness (distance swum, m)"

    def place(self, world: World, placement_seed: int | None) -> None:
        for k in range(len(world.creatures)):
            centre(world, k, SWIM_DEPTH, placement_seed)

    def measure(self, world: World) -> Measure:
        dist = tuple(float(math.sqrt((com_travel(world, k) ** 2).sum())) for k in range(len(world.creatures)))
        return Measure(dist, dist, (0.0,) * len(dist))

    def fitness(self, scores: Sequence[float]) -> tuple[float, float]:
        return max(0.0, float(scores[0])), 0.0
