"""Swimming: one creature in water, no ground, no gravity (neutral buoyancy), no cube (a
tasks.travel.Travel).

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

import numpy as np

from bestiary.tasks import CREATURES
from bestiary.tasks.base import ScoreKind
from bestiary.tasks.travel import Travel
from bestiary.world.scene import Scene

WATER_DENSITY = 1000.0  # kg/m^3
WATER_VISCOSITY = 0.0009  # Pa s, water at 25 degrees C
SWIM_DEPTH = 1.0  # m: height of the start's centre of mass (there is no ground: for the camera)


class Swim(Travel):
    """Distance swum in water."""

    name = "swim"
    creatures = CREATURES["swim"]
    scene = Scene(ground=False, gravity=0.0, density=WATER_DENSITY, viscosity=WATER_VISCOSITY)
    score_kind = ScoreKind("distance swum", "m", lower_is_better=False)
    fitness_label = "fitness (distance swum, m)"
    start_height = SWIM_DEPTH

    @staticmethod
    def travelled(move: np.ndarray) -> float:
        """Distance in any direction."""
        return float(math.sqrt((move**2).sum()))
