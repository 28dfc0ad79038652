"""Random genomes (the initial population, §7) and the random building blocks mutation reuses.

Everything draws from a caller-supplied `numpy.random.Generator` in a fixed order, so the same
generator state always gives the same genome. Every function returns valid pieces: a genome
from `random_genome` always passes `validate`.

`random_genome` builds in two stages, because the neural references a node may hold depend on
the morphology: which connections it has (CHILD inputs) and how many neurons its children,
possible parents and the other nodes have.

1. Morphology: the node count, then per node its dimensions, joint, limits, recursive limit
   and connections (children drawn from all nodes), then the number and functions of every
   node's neurons and of the global neurons.
2. Neural: the inputs of every node's neurons, its effectors, then the inputs of the global
   neurons, each drawn against the complete skeleton from stage 1.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from bestiary import checks
from bestiary.checks import bounded
from bestiary.genome import bounds
from bestiary.genome.bounds import Range
from bestiary.genome.model import (
    FACES,
    SENSORS_PER_PART,
    Connection,
    Genome,
    Input,
    JointType,
    Neuron,
    NeuronFn,
    Node,
    Source,
    Where,
    replace,
)

# Sub-ranges that random values are drawn from, inside the legal bounds: moderate weights so
# brains are not saturated at birth, and child scales that keep bodies from exploding or
# vanishing down a chain. Mutation may draw outside them, up to the bounds.
WEIGHT_DRAW = Range(-2.0, 2.0)
SCALE_DRAW = Range(0.4, 1.1)  # drawn log-uniformly: limbs mostly smaller than what they hang from
# Pitch and yaw of a new connection (radians; roll is drawn over all of ORIENTATION): children
# start pointing roughly away from their parent. Uniform over all of ORIENTATION, three in four
# random creatures interpenetrate and are not viable; with this tilt about one in three.
TILT_DRAW = Range(-0.5, 0.5)
REFLECTION_P = 0.25
TERMINAL_ONLY_P = 0.15
MAX_DRAWN_INSTANCE = 2  # global neurons read one of the first few instances of a node

_JOINTS = tuple(JointType)
_FUNCTIONS = tuple(NeuronFn)


@dataclass(frozen=True)
class RandomSize:
    """Inclusive (min, max) ranges for the sizes of a random genome's graphs.

    `connections` and `neurons` are per node; `recursive_limit` is the range each node's
    recursive limit is drawn from (kept low by default so recursive bodies stay within
    bounds.MAX_PARTS more often).
    """

    nodes: tuple[int, int] = bounded((1, 4), 1, bounds.MAX_NODES, integer=True, pair=True)
    connections: tuple[int, int] = bounded((0, 3), 0, bounds.MAX_CONNECTIONS, integer=True, pair=True)
    neurons: tuple[int, int] = bounded((0, 3), 0, bounds.MAX_NEURONS, integer=True, pair=True)
    global_neurons: tuple[int, int] = bounded((0, 2), 0, bounds.MAX_GLOBAL_NEURONS, integer=True, pair=True)
    recursive_limit: tuple[int, int] = bounded((1, 3), bounds.RECURSIVE_LIMIT.low, bounds.RECURSIVE_LIMIT.high,
                                               integer=True, pair=True)

    def __post_init__(self) -> None:
        checks.enforce(self)
        checks.normalise_pairs(self)


def random_genome(rng: np.random.Generator, size: RandomSize = RandomSize()) -> Genome:
    """A valid random genome (see the module docstring for the order things are drawn in).

    The root always gets a connection that grows a part (unless size allows no connections),
    so that random creatures are rarely single boxes.
    """
    n_nodes = _between(rng, size.nodes)
    morphology = [_random_morphology(rng, n_nodes, size, root=i == 0) for i in range(n_nodes)]
    n_global = _between(rng, size.global_neurons)
    skeleton = tuple(_with_placeholder_neurons(rng, node, size.neurons) for node in morphology)
    global_functions = [_random_function(rng) for _ in range(n_global)]

    nodes = tuple(_complete(rng, node, _node_scope(skeleton, i, n_global)) for i, node in enumerate(skeleton))
    scope = _global_scope(skeleton, n_global)
    global_neurons = tuple(_fill(rng, fn, scope) for fn in global_functions)
    return Genome(nodes=nodes, global_neurons=global_neurons)


def random_node(rng: np.random.Generator, n_nodes: int, size: RandomSize = RandomSize(),
                n_global: int = 0) -> Node:
    """A valid random node for a genome of `n_nodes` nodes and at least `n_global` global neurons.

    Its connections point into range(n_nodes). Because it knows nothing of the other nodes, its
    neurons and effectors read only its own sensors and neurons, sensors of its parent and
    children, global neurons (index < n_global) and constants, so it stays valid wherever it is
    inserted. (Mutation's "add a random node" step.)
    """
    if n_nodes < 1:
        raise ValueError(f"n_nodes: {n_nodes} must be at least 1")
    node = _with_placeholder_neurons(rng, _random_morphology(rng, n_nodes, size, root=False), size.neurons)
    scope = _Scope(own_neurons=len(node.neurons), child_neurons=(None,) * len(node.connections),
                   parent_neurons=(), n_global=n_global)
    return _complete(rng, node, scope)


def _complete(rng: np.random.Generator, node: Node, scope: _Scope) -> Node:
    """`node` with the inputs of its placeholder neurons drawn, and one effector per DOF."""
    neurons = tuple(_fill(rng, n.function, scope) for n in node.neurons)
    effectors = tuple(_draw_effector(rng, scope) for _ in range(node.joint.dofs))
    return replace(node, neurons=neurons, effectors=effectors)


def random_connection(rng: np.random.Generator, n_nodes: int) -> Connection:
    """A random connection to one of `n_nodes` nodes: any face and position, any roll with
    pitch and yaw in TILT_DRAW, a log-uniform scale in SCALE_DRAW, occasionally reflected or
    terminal-only. (Mutation explores all of ORIENTATION and SCALE.)"""
    return Connection(
        child=int(rng.integers(n_nodes)),
        face=int(rng.integers(len(FACES))),
        position=(_uniform(rng, bounds.FACE_POSITION), _uniform(rng, bounds.FACE_POSITION)),
        orientation=(_uniform(rng, bounds.ORIENTATION), _uniform(rng, TILT_DRAW), _uniform(rng, TILT_DRAW)),
        scale=_log_uniform(rng, SCALE_DRAW),
        reflection=bool(rng.random() < REFLECTION_P),
        terminal_only=bool(rng.random() < TERMINAL_ONLY_P),
    )


def random_input(rng: np.random.Generator, nodes: Sequence[Node], node_index: int | None,
                 n_global: int) -> Input:
    """A valid random input for a neuron of nodes[node_index] (node_index None: a global neuron).

    Sources are drawn among those that exist: constants, sensors and neurons of this part, its
    parent (neuron indices from the nodes that connect to this one) and children, globals;
    for a global neuron, sensors and neurons of any node's instances.
    """
    return _draw_input(rng, _scope(nodes, node_index, n_global))


def random_neuron(rng: np.random.Generator, nodes: Sequence[Node], node_index: int | None,
                  n_global: int) -> Neuron:
    """A valid random neuron for nodes[node_index] (None: a global neuron): a uniformly drawn
    function with `random_input` inputs, which may read the node's existing neurons."""
    return _fill(rng, _random_function(rng), _scope(nodes, node_index, n_global))


def random_effectors(rng: np.random.Generator, nodes: Sequence[Node], node_index: int,
                     n_global: int, joint: JointType | None = None) -> tuple[Input, ...]:
    """Valid random effectors for nodes[node_index], one per DOF of `joint` (default: its joint).

    They mostly read neurons (of this part, its parent or children) or sensors, rarely a
    constant, so random creatures move.
    """
    dofs = (nodes[node_index].joint if joint is None else joint).dofs
    scope = _node_scope(nodes, node_index, n_global)
    return tuple(_draw_effector(rng, scope) for _ in range(dofs))


def random_effector(rng: np.random.Generator, nodes: Sequence[Node], node_index: int,
                    n_global: int) -> Input:
    """One valid random effector input for nodes[node_index], drawn as `random_effectors`
    draws each of them (for a new DOF, or to re-draw an effector's source)."""
    return _draw_effector(rng, _node_scope(nodes, node_index, n_global))


def random_limits(rng: np.random.Generator, joint: JointType) -> tuple[float, ...]:
    """Random per-DOF joint limits (half-ranges, radians), uniform in bounds.JOINT_LIMIT."""
    return tuple(_uniform(rng, bounds.JOINT_LIMIT) for _ in range(joint.dofs))


def random_weight(rng: np.random.Generator) -> float:
    """A random input weight, uniform in WEIGHT_DRAW."""
    return _uniform(rng, WEIGHT_DRAW)


def random_dimensions(rng: np.random.Generator) -> tuple[float, float, float]:
    """Random box edge lengths (metres), each log-uniform in bounds.DIMENSION."""
    return (_log_uniform(rng, bounds.DIMENSION), _log_uniform(rng, bounds.DIMENSION),
            _log_uniform(rng, bounds.DIMENSION))


# --- internals ---


class _Scope(NamedTuple):
    """What an input may refer to, seen from the element that reads it.

    own_neurons: neurons of the reading node (None for a global neuron).
    child_neurons: per connection of the reading node, the neuron count of its child node
        (None: unknown, so only the child's sensors are read).
    parent_neurons: neuron counts of the nodes that may be the reading part's parent.
    node_neurons: for a global neuron, the neuron count of every node.
    """

    own_neurons: int | None
    child_neurons: tuple[int | None, ...]
    parent_neurons: tuple[int, ...]
    n_global: int
    node_neurons: tuple[int, ...] = ()


def _scope(nodes: Sequence[Node], node_index: int | None, n_global: int) -> _Scope:
    return _global_scope(nodes, n_global) if node_index is None else _node_scope(nodes, node_index, n_global)


def _node_scope(nodes: Sequence[Node], node_index: int, n_global: int) -> _Scope:
    node = nodes[node_index]
    parents = tuple(len(p.neurons) for p in nodes if node_index in [c.child for c in p.connections])
    return _Scope(own_neurons=len(node.neurons),
                  child_neurons=tuple(len(nodes[c.child].neurons) for c in node.connections),
                  parent_neurons=parents, n_global=n_global)


def _global_scope(nodes: Sequence[Node], n_global: int) -> _Scope:
    return _Scope(own_neurons=None, child_neurons=(), parent_neurons=(), n_global=n_global,
                  node_neurons=tuple(len(n.neurons) for n in nodes))


def _draw_input(rng: np.random.Generator, scope: _Scope, effector: bool = False) -> Input:
    """One input drawn from the sources that exist in `scope`.

    Neuron and effector inputs: constant 0.15, sensor 0.35, neuron 0.4, global 0.1; effectors
    favour neurons and rarely read constants. Unavailable sources drop out of the draw.
    """
    weight = random_weight(rng)
    neuron_targets: list[Any]  # (node, count) for a global neuron, else (where, connection, count)
    if scope.own_neurons is None:
        neuron_targets = [(n, k) for n, k in enumerate(scope.node_neurons) if k > 0]
    else:
        neuron_targets = _neuron_targets(scope)
    source = _pick(rng, _source_chances(effector, bool(neuron_targets), bool(scope.n_global)))
    if source is Source.CONSTANT:
        return Input(Source.CONSTANT, weight=weight)
    if source is Source.GLOBAL:
        return Input(Source.GLOBAL, weight=weight, index=int(rng.integers(scope.n_global)))
    if scope.own_neurons is None:  # a global neuron reads a node instance
        if source is Source.SENSOR:
            node, index = int(rng.integers(len(scope.node_neurons))), int(rng.integers(SENSORS_PER_PART))
        else:
            target = neuron_targets[int(rng.integers(len(neuron_targets)))]
            node, index = int(target[0]), int(rng.integers(target[1]))
        return Input(source, weight=weight, where=Where.NODE, node=node,
                     instance=int(rng.integers(MAX_DRAWN_INSTANCE + 1)), index=index)
    if source is Source.SENSOR:
        sensed = _pick(rng, _sensed_chances(bool(scope.child_neurons)))
        index = int(rng.integers(SENSORS_PER_PART))
        connection = int(rng.integers(len(scope.child_neurons))) if sensed is Where.CHILD else 0
        return Input(Source.SENSOR, weight=weight, where=sensed, index=index, connection=connection)
    where, connection, count = neuron_targets[int(rng.integers(len(neuron_targets)))]
    return Input(Source.NEURON, weight=weight, where=where, connection=connection,
                 index=int(rng.integers(count)))


@functools.cache
def _source_chances(effector: bool, neurons: bool, globals_: bool) -> _Table:
    """The distribution of an input's source (see `_draw_input`), given whether there are
    neurons and global neurons to read."""
    return _cdf(tuple({
        Source.CONSTANT: 0.05 if effector else 0.15,
        Source.SENSOR: 0.3 if effector else 0.35,
        Source.NEURON: (0.6 if effector else 0.4) if neurons else 0.0,
        Source.GLOBAL: (0.05 if effector else 0.1) if globals_ else 0.0,
    }.items()))


@functools.cache
def _sensed_chances(children: bool) -> _Table:
    """The distribution of the part a node's sensor input reads, given whether it has children."""
    return _cdf(((Where.SELF, 0.6), (Where.PARENT, 0.2), (Where.CHILD, 0.2 if children else 0.0)))


def _neuron_targets(scope: _Scope) -> list[tuple[Where, int, int]]:
    """(where, connection, neuron count) of every neuron group a node's element may read."""
    targets: list[tuple[Where, int, int]] = []
    if scope.own_neurons:
        targets.append((Where.SELF, 0, scope.own_neurons))
    parent = max(scope.parent_neurons, default=0)
    if parent:
        targets.append((Where.PARENT, 0, parent))
    targets += [(Where.CHILD, c, k) for c, k in enumerate(scope.child_neurons) if k]
    return targets


def _draw_effector(rng: np.random.Generator, scope: _Scope) -> Input:
    return _draw_input(rng, scope, effector=True)


def _fill(rng: np.random.Generator, function: NeuronFn, scope: _Scope) -> Neuron:
    return Neuron(function, tuple(_draw_input(rng, scope) for _ in range(function.arity)))


def _random_morphology(rng: np.random.Generator, n_nodes: int, size: RandomSize, root: bool) -> Node:
    """A node's morphology: dimensions, joint, limits, recursive limit and connections; no
    neurons or effectors yet.

    The root's first connection (it always has one when size allows) is made to grow a part:
    it is not terminal-only and leads to another node; in a one-node genome it is a
    self-connection and the root's recursive limit is at least 2, so the root recurses.
    """
    lo, hi = size.connections
    if root:
        lo = max(lo, min(1, hi))
    joint = _JOINTS[int(rng.integers(len(_JOINTS)))]
    recursive_limit = _between(rng, size.recursive_limit)
    connections = [random_connection(rng, n_nodes) for _ in range(_between(rng, (lo, hi)))]
    if root and connections:
        child = int(rng.integers(1, n_nodes)) if n_nodes > 1 else 0
        connections[0] = replace(connections[0], child=child, terminal_only=False)
        if n_nodes == 1:
            recursive_limit = max(recursive_limit, min(2, size.recursive_limit[1]))
    return Node(
        dimensions=random_dimensions(rng),
        joint=joint,
        limits=random_limits(rng, joint),
        recursive_limit=recursive_limit,
        connections=tuple(connections),
    )


def _with_placeholder_neurons(rng: np.random.Generator, node: Node, count: tuple[int, int]) -> Node:
    """The node with its neuron functions drawn and inputs still empty (filled by `_fill`)."""
    neurons = tuple(Neuron(_random_function(rng), ()) for _ in range(_between(rng, count)))
    return replace(node, neurons=neurons)


def _random_function(rng: np.random.Generator) -> NeuronFn:
    return _FUNCTIONS[int(rng.integers(len(_FUNCTIONS)))]


def _between(rng: np.random.Generator, span: tuple[int, int]) -> int:
    return int(rng.integers(span[0], span[1] + 1))


def _uniform(rng: np.random.Generator, r: Range) -> float:
    return r.clamp(float(rng.uniform(r.low, r.high)))


def _log_uniform(rng: np.random.Generator, r: Range) -> float:
    return r.clamp(math.exp(float(rng.uniform(math.log(r.low), math.log(r.high)))))


# Keys of positive chance and their cumulative distribution (see `_cdf`).
_Table = tuple[tuple[Any, ...], tuple[float, ...]]


def _pick(rng: np.random.Generator, table: _Table) -> Any:
    """One key of a `_cdf` table: one uniform draw, as Generator.choice draws it."""
    keys, cdf = table
    return keys[bisect.bisect_right(cdf, rng.random())]


def _cdf(chances: tuple[tuple[Any, float], ...]) -> _Table:
    """The keys of positive chance and their cumulative distribution (computed once per
    distribution by the cached callers), as `Generator.choice` computes it from p = weights / weights.sum() (p.cumsum(), divided by
    its last element), so that bisecting it with a uniform draw picks what choice picks."""
    keys = tuple(k for k, p in chances if p > 0)
    weights = np.array([p for _, p in chances if p > 0])
    cdf = (weights / weights.sum()).cumsum()
    cdf /= cdf[-1]
    return keys, tuple(float(c) for c in cdf)
