"""The genetic language (paper §4, §5): a directed graph of morphology nodes, each holding a
graph of neurons, plus global neurons copied once per creature.

Everything here is a frozen dataclass of plain values, so genomes hash, compare, cross process
boundaries and serialise (see `io.py`) without ceremony. Legal ranges live in `bounds.py`;
validation lives at the file boundary (`validate.py`, called by `io.py`), not here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, TypeVar

FORMAT_VERSION = 1


class JointType(StrEnum):
    """How a part moves relative to its parent. Axes are in the child's frame (see DOF_AXES)."""

    RIGID = "rigid"
    REVOLUTE = "revolute"
    TWIST = "twist"
    UNIVERSAL = "universal"
    BEND_TWIST = "bend-twist"
    TWIST_BEND = "twist-bend"
    SPHERICAL = "spherical"

    @property
    def dofs(self) -> int:
        return len(DOF_AXES[self])


# The child's local x axis points away from the parent, along the attachment normal: "twist" is
# rotation about x, "bend" about y, the second bend about z.
DOF_AXES: dict[JointType, tuple[str, ...]] = {
    JointType.RIGID: (),
    JointType.REVOLUTE: ("y",),
    JointType.TWIST: ("x",),
    JointType.UNIVERSAL: ("y", "z"),
    JointType.BEND_TWIST: ("y", "x"),
    JointType.TWIST_BEND: ("x", "y"),
    JointType.SPHERICAL: ("x", "y", "z"),
}


class NeuronFn(StrEnum):
    """The 23 neuron functions of §5.2; semantics are documented in `bestiary.brain`."""

    SUM = "sum"
    PRODUCT = "product"
    DIVIDE = "divide"
    SUM_THRESHOLD = "sum-threshold"
    GREATER_THAN = "greater-than"
    SIGN_OF = "sign-of"
    MIN = "min"
    MAX = "max"
    ABS = "abs"
    IF = "if"
    INTERPOLATE = "interpolate"
    SIN = "sin"
    COS = "cos"
    ATAN = "atan"
    LOG = "log"
    EXPT = "expt"
    SIGMOID = "sigmoid"
    INTEGRATE = "integrate"
    DIFFERENTIATE = "differentiate"
    SMOOTH = "smooth"
    MEMORY = "memory"
    OSCILLATE_WAVE = "oscillate-wave"
    OSCILLATE_SAW = "oscillate-saw"

    @property
    def arity(self) -> int:
        return ARITY[self]

    @property
    def code(self) -> int:
        """The integer the compiled brain uses for this function (its position in the enum)."""
        return _CODES[self]


ARITY: dict[NeuronFn, int] = {
    NeuronFn.SUM: 2,
    NeuronFn.PRODUCT: 2,
    NeuronFn.DIVIDE: 2,
    NeuronFn.SUM_THRESHOLD: 3,
    NeuronFn.GREATER_THAN: 2,
    NeuronFn.SIGN_OF: 1,
    NeuronFn.MIN: 2,
    NeuronFn.MAX: 2,
    NeuronFn.ABS: 1,
    NeuronFn.IF: 3,
    NeuronFn.INTERPOLATE: 3,
    NeuronFn.SIN: 1,
    NeuronFn.COS: 1,
    NeuronFn.ATAN: 1,
    NeuronFn.LOG: 1,
    NeuronFn.EXPT: 1,
    NeuronFn.SIGMOID: 1,
    NeuronFn.INTEGRATE: 2,
    NeuronFn.DIFFERENTIATE: 1,
    NeuronFn.SMOOTH: 2,
    NeuronFn.MEMORY: 2,
    NeuronFn.OSCILLATE_WAVE: 2,
    NeuronFn.OSCILLATE_SAW: 2,
}
_CODES = {fn: i for i, fn in enumerate(NeuronFn)}

# Sensors of every part, in this order (§5.1). Joint-angle slots beyond the part's DOFs read 0.
JOINT_ANGLE_SENSORS = 3  # radians, one per DOF of the joint to the parent
FACES = ("+x", "-x", "+y", "-y", "+z", "-z")  # contact sensors: +1 touching, -1 not
PHOTO_SENSORS = 6  # (target x, y, z), (opponent x, y, z): unit directions in the part's frame; the target is the task's (the cube; none, reading 0, for walk and swim)
SENSORS_PER_PART = JOINT_ANGLE_SENSORS + len(FACES) + PHOTO_SENSORS
CONTACT_SENSOR_0 = JOINT_ANGLE_SENSORS
PHOTO_SENSOR_0 = JOINT_ANGLE_SENSORS + len(FACES)


class Source(StrEnum):
    """What a neural input reads."""

    CONSTANT = "constant"  # the weight itself
    SENSOR = "sensor"  # a sensor of a part (see `Where`)
    NEURON = "neuron"  # a neuron of a part (see `Where`)
    GLOBAL = "global"  # a global neuron, by index


class Where(StrEnum):
    """Which part a sensor or neuron input belongs to, seen from the reading element."""

    SELF = "self"  # the part the reading neuron or effector is in
    PARENT = "parent"  # its parent in the developed tree
    CHILD = "child"  # the child grown by one of its node's connections
    NODE = "node"  # a specific instance of a node (for global neurons only)


@dataclass(frozen=True)
class Input:
    """One weighted input of a neuron or effector.

    The fields that matter depend on `source` and `where`: `index` is the sensor, neuron or
    global-neuron index; `connection` picks the child for Where.CHILD; `node` and `instance` pick
    a part instance (the instance-th part grown from that node, in development order) for
    Where.NODE. For Source.CONSTANT the input's value is `weight`. The others are left at 0.
    A reference whose target was not grown (no parent, a child cut by a recursive limit) reads 0.
    """

    source: Source
    weight: float = 1.0
    where: Where = Where.SELF
    index: int = 0
    connection: int = 0
    node: int = 0
    instance: int = 0


@dataclass(frozen=True)
class Neuron:
    """A neural node: its function and exactly `function.arity` inputs."""

    function: NeuronFn
    inputs: tuple[Input, ...]


@dataclass(frozen=True)
class Connection:
    """A directed edge of the morphology graph: where and how a child part attaches.

    The attachment point is on face `face` of the parent (an index into FACES) at `position`
    (u, v) in [-1, 1]^2, the face's two tangent coordinates in units of the parent's half-extents.
    `orientation` (roll, pitch, yaw, radians) turns the child about that point; `scale`
    multiplies the child's size and accumulates down the tree; `reflection` mirrors the child's
    subtree through the parent's y = 0 plane; a `terminal_only` connection applies only where
    the parent's recursive limit has been reached.
    """

    child: int
    face: int = 0
    position: tuple[float, float] = (0.0, 0.0)
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0
    reflection: bool = False
    terminal_only: bool = False


@dataclass(frozen=True)
class Node:
    """A morphology node: one box-shaped part and its local control circuit.

    `limits` and `effectors` have one entry per DOF of `joint` (the joint to the parent).
    """

    dimensions: tuple[float, float, float]  # box edge lengths x, y, z, metres
    joint: JointType = JointType.RIGID
    limits: tuple[float, ...] = ()  # per-DOF half-range, radians
    recursive_limit: int = 1
    neurons: tuple[Neuron, ...] = ()
    effectors: tuple[Input, ...] = ()
    connections: tuple[Connection, ...] = ()


@dataclass(frozen=True)
class Genome:
    """A whole creature: morphology nodes (the root is nodes[0]) and global neurons."""

    nodes: tuple[Node, ...]
    global_neurons: tuple[Neuron, ...] = field(default=())

    @property
    def root(self) -> Node:
        return self.nodes[0]


_D = TypeVar("_D", Input, Neuron, Connection, Node, Genome)


def replace(obj: _D, **changes: Any) -> _D:
    """`dataclasses.replace` for the classes above, at about a quarter of its cost (the genetic
    operators call it tens of thousands of times a generation).

    The same result: these classes have no __post_init__, no init=False fields and no slots, so
    the field values with `changes` applied are exactly what their __init__ would store (no
    field is converted or checked there). An unknown field is a TypeError, as in
    dataclasses.replace. `tests/evolution/test_model_replace.py` holds the classes to that.
    """
    fields = obj.__dict__
    if not fields.keys() >= changes.keys():
        raise TypeError(f"{type(obj).__name__} has no field {sorted(changes.keys() - fields.keys())[0]!r}")
    new = object.__new__(type(obj))
    new.__dict__.update(fields)
    new.__dict__.update(changes)
    return new
