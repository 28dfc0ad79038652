"""Travelling alone: the shared base of walking and swimming (tasks.walk, tasks.swim).

One creature, no cube, no opponent. Placement: the relaxed creature keeps its pose and is moved
so that its centre of mass is above the origin, its lowest corner on the ground or its centre of
mass at the task's `start_height` (a seed turns it about z and shifts it sideways, scene.jitter).
Score: how far its centre of mass travels from that start to the end of the trial, m, as the
task measures it (`travelled`). Fitness: that distance in metres (>= 0; a creature that stays
put has 0, as does a disqualified one), so offspring are apportioned by how far each went.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from bestiary.tasks.base import Measure, Task, World, com_travel
from bestiary.world.scene import jitter, transform_free


def centre(world: World, k: int, height: float | None, placement_seed: int | None) -> None:
    """Move creature k, turned by the seed's jitter, so that its centre of mass is above the
    origin (shifted sideways by the jitter), with its lowest corner at z = 0 (`height` None) or
    its centre of mass at z = height."""
    d, c = world.data, world.creatures[k]
    turn, shift = (0.0, 0.0) if placement_seed is None else jitter(placement_seed, k)
    c_ = np.array([[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0.0, 0.0, 1.0]])
    com = c_ @ d.subtree_com[c.root]
    lowest = float((world.corners(k).reshape(-1, 3) @ c_.T)[:, 2].min())
    dz = -lowest if height is None else height - com[2]
    start = c.qpos.start
    d.qpos[start : start + 7] = transform_free(d.qpos[start : start + 7], turn,
                                                     np.array([-com[0], shift - com[1], dz]))


class Alone(Task):
    """A task of one creature placed at the origin (`centre`) whose fitness is its score, >= 0:
    the base of travelling, jumping and following (tasks.jump, tasks.follow)."""

    start_height: ClassVar[float | None] = None  # m: the start's centre of mass; None: lowest corner on the ground

    def place(self, world: World, placement_seed: int | None) -> None:
        for k in range(len(world.creatures)):
            centre(world, k, self.start_height, placement_seed)

    def fitness(self, scores: Sequence[float]) -> tuple[float, float]:
        return max(0.0, float(scores[0])), 0.0


class Travel(Alone):
    """Distance travelled by the centre of mass, alone (module docstring)."""

    @staticmethod
    @abstractmethod
    def travelled(move: np.ndarray) -> float:
        """The score of a centre of mass that moved by `move` (dx, dy, dz), m."""

    def measure(self, world: World) -> Measure:
        dist = tuple(self.travelled(com_travel(world, k)) for k in range(len(world.creatures)))
        return Measure(dist, dist, (0.0,) * len(dist))
