"""Walking: one creature on flat ground, no cube, no opponent (a tasks.travel.Travel).

Placement: the lowest corner on the ground, the centre of mass above the origin. Score: the
horizontal distance its centre of mass travels from that start to the end of the trial, m;
fitness: that distance in metres (>= 0), so offspring are apportioned by how far each walked.
"""

from __future__ import annotations

import math

import numpy as np

from bestiary.tasks import CREATURES
from bestiary.tasks.base import ScoreKind
from bestiary.tasks.travel import Travel
from bestiary.world.scene import GROUND


class Walk(Travel):
    """Distance walked on flat ground."""

    name = "walk"
    creatures = CREATURES["walk"]
    scene = GROUND
    score_kind = ScoreKind("distance walked", "m", lower_is_better=False)
    fitness_label = "fitness (distance walked, m)"

    @staticmethod
    def travelled(move: np.ndarray) -> float:
        """Horizontal distance: the ground plane's."""
        return float(math.hypot(*move[:2]))
