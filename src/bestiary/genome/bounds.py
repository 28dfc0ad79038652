"""Legal bounds of every numeric genome field, in one place.

Mutation clamps to these bounds; loading a genome file outside them is an error that names the
field. Units: metres for lengths, radians for angles; the rest are plain numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """A closed interval [low, high] of legal values."""

    low: float
    high: float

    def contains(self, value: float) -> bool:
        return self.low <= value <= self.high

    def clamp(self, value: float) -> float:
        return min(max(value, self.low), self.high)

    def __str__(self) -> str:
        return f"[{self.low:g}, {self.high:g}]"


# Morphology node
DIMENSION = Range(0.05, 1.0)  # box edge length before scaling, metres
JOINT_LIMIT = Range(0.05, math.pi)  # half-range of a DOF: the joint moves freely in [-l, +l], radians
RECURSIVE_LIMIT = Range(1, 6)  # parts a node may generate along one path of the tree

# Connection
FACE_POSITION = Range(-1.0, 1.0)  # (u, v) on the parent's face, in units of its half-extents
ORIENTATION = Range(-math.pi, math.pi)  # roll, pitch, yaw of the child about the attachment, radians
SCALE = Range(0.2, 5.0)  # relative size of the child; multiplies down the tree

# Neural
WEIGHT = Range(-10.0, 10.0)  # weight of a neuron or effector input (the value itself for constants)

# Sizes of the graphs
MAX_NODES = 24
MAX_CONNECTIONS = 6  # per node
MAX_NEURONS = 8  # per node
MAX_GLOBAL_NEURONS = 8
MAX_INSTANCE = 63  # a global neuron's part-instance index

# Development
MAX_PARTS = 40  # more parts than this and the phenotype is over the bound (not viable)
PART_SIZE = Range(0.01, 2.0)  # a developed part's edge length after accumulated scale, metres (clamped; a part under it in every edge is not grown)
