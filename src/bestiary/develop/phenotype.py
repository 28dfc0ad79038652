"""What development produces: a tree of box parts and a flat, wired brain.

These are the contract between `develop` (which fills them) and `world`/`brain` (which consume
them). They hold plain numbers and numpy arrays only, so they cross process boundaries freely.
All poses are in the creature frame: metres, right-handed, z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bestiary.genome.model import SENSORS_PER_PART, JointType

# Slots of the brain's signal vector that never change: inputs that read nothing point at ZERO;
# constants point at ONE with the constant as their weight.
ZERO_SLOT = 0
ONE_SLOT = 1
FIRST_SENSOR_SLOT = 2


def sensor_slot(part: int, sensor: int) -> int:
    """The signal slot of sensor `sensor` of part `part`."""
    return FIRST_SENSOR_SLOT + part * SENSORS_PER_PART + sensor


def neuron_slot0(n_parts: int) -> int:
    """The signal slot of the first neuron of a brain of `n_parts` parts (after all sensors)."""
    return sensor_slot(n_parts, 0)


@dataclass(frozen=True, eq=False)
class PartInstance:
    """One developed part: a box, its pose, and its joint to the parent.

    The part's frame has its origin at the box centre; its local +x axis points away from the
    parent, and the joint anchor is the centre of its -x face, the attachment point on the
    parent's surface. `rotation` is a proper rotation (det +1) from part frame to creature
    frame; for a part in a mirrored subtree `mirrored` is True and its joint axes are already
    reflected so that equal effector values give mirror-image motion.
    """

    node: int  # the genome node it grew from
    parent: int  # index of the parent part, -1 for the root
    connection: int  # index of the parent node's connection that grew it, -1 for the root
    depth: int  # 0 for the root
    size: np.ndarray  # (3,) box edge lengths after accumulated scale, metres
    position: np.ndarray  # (3,) centre in the creature frame, metres
    rotation: np.ndarray  # (3, 3) part frame -> creature frame
    mirrored: bool
    joint: JointType  # the joint to the parent (RIGID for the root, which is free)
    joint_axes: np.ndarray  # (dofs, 3) unit axes in the part frame, one per DOF
    limits: tuple[float, ...]  # per-DOF half-range, radians

    @property
    def anchor(self) -> np.ndarray:
        """The joint anchor in the part frame: the centre of the -x face."""
        return np.array([-0.5 * self.size[0], 0.0, 0.0])

    @property
    def dofs(self) -> int:
        return len(self.limits)


@dataclass(frozen=True, eq=False)
class Body:
    """The developed parts tree; parts[0] is the root and parents precede their children."""

    parts: tuple[PartInstance, ...]
    over_limit: bool  # development stopped at bounds.MAX_PARTS: the creature is not viable

    @property
    def dofs(self) -> int:
        return sum(p.dofs for p in self.parts)


@dataclass(frozen=True, eq=False)
class Wiring:
    """The brain as flat arrays that a compiled runtime steps without per-neuron Python work.

    The signal vector is [0, 1, sensors of part 0, sensors of part 1, ..., neuron outputs]; part
    p's sensors start at FIRST_SENSOR_SLOT + p * SENSORS_PER_PART. Neuron i's output lives at
    slot `neuron_slot0 + i`. Every neuron has 3 input slots; unused ones point at ZERO_SLOT with
    weight 0. Effectors come in body order: part by part, each part's DOFs in order.
    """

    functions: np.ndarray  # (n,) int8: NeuronFn.code
    sources: np.ndarray  # (n, 3) int32: signal slot of each input
    weights: np.ndarray  # (n, 3) float64
    effector_sources: np.ndarray  # (dofs,) int32: signal slot read by each effector
    effector_weights: np.ndarray  # (dofs,) float64
    neuron_part: np.ndarray  # (n,) int32: the part a neuron belongs to, -1 for global neurons
    n_parts: int

    @property
    def n_neurons(self) -> int:
        return len(self.functions)

    @property
    def neuron_slot0(self) -> int:
        return neuron_slot0(self.n_parts)

    @property
    def n_signals(self) -> int:
        return self.neuron_slot0 + self.n_neurons


@dataclass(frozen=True, eq=False)
class Phenotype:
    """A developed creature: body and brain."""

    body: Body
    wiring: Wiring
