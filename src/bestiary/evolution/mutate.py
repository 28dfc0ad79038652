"""Mutation of the nested directed graph genome (paper §7.1).

The outer (morphology) graph is mutated first, in the paper's five steps, then the inner
(neural) graphs, whose legal input sources depend on the outer topology:

Outer graph
1. Node parameters: each dimension and joint limit gets a relative scalar change, the joint type
   a new random value (limits and effectors are resized to the new DOF count, new ones drawn
   at random), the recursive limit a step of +-1.
2. A new random node is appended (while below bounds.MAX_NODES); it survives garbage
   collection only if a connection comes to point at it.
3. Connection parameters: the face gets a new random value, position and orientation
   components relative changes (or a negation), the scale a relative change, reflection and
   terminal-only flip; with some frequency the child pointer moves to another random node.
4. Each node may get a new random connection and each connection may be removed (neural inputs
   reading through a removed connection are re-drawn, later connection indices renumbered).
5. Garbage collection of unreachable nodes (`prune`); neural inputs that the new topology made
   invalid (a CHILD input whose child changed, say) are re-drawn (`repair`).

Inner graphs (every node's neurons and effectors and the global neurons, mutated as one graph)
- Step 2: a new random neuron is appended to every node and to the global neurons (while below
  the bounds); it survives garbage collection only if some input comes to read it.
- Steps 1 and 3: each neuron's function may get a new random value (its inputs are resized to
  the new arity, new ones drawn with `random_input`); each input's weight gets a relative change
  or a negation, and its source pointer may be re-drawn with `random_input` (the weight stays).
  There is no step 4: the number of inputs of a neural element is fixed by its function.
- Step 5: garbage collection of the neurons no effector can read (`prune`).

Frequencies. Every mutation kind has a frequency f in MutationConfig. It applies per parameter
(per component of a vector parameter) with probability p = min(1, rate * f / N), where N is the
number of elements of the graph being mutated: nodes + connections for the outer graph, neurons
+ effectors + global neurons for the inner graphs (counted before mutation). The expected
number of mutations of a graph is thus rate * (mean over its elements of the sum of their
frequencies): the defaults give every kind of element a sum of at least 1, so at rate 1 each
graph (the morphology and the brain) receives on average at least one mutation, whatever its
size. Children of matings are mutated at rate MutationConfig.mating_scale.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from bestiary import checks
from bestiary.checks import bounded
from bestiary.evolution.prune import prune, prune_nodes
from bestiary.genome import bounds
from bestiary.genome.bounds import Range
from bestiary.genome.model import (
    FACES,
    Connection,
    Genome,
    Input,
    JointType,
    Neuron,
    NeuronFn,
    Node,
    Where,
    replace,
)
from bestiary.genome.random import (
    RandomSize,
    random_connection,
    random_effector,
    random_effectors,
    random_input,
    random_limits,
    random_neuron,
    random_node,
)
from bestiary.genome.validate import input_problems

_T = TypeVar("_T")
_V = TypeVar("_V", bound=tuple[float, ...])
_JOINTS = tuple(JointType)
_FUNCTIONS = tuple(NeuronFn)
_FACE_INDICES = tuple(range(len(FACES)))


@dataclass(frozen=True)
class MutationConfig:
    """Mutation frequencies and step sizes (see the module docstring for how frequencies scale).

    Frequencies are expected mutations per element of a graph at rate 1, before the division by
    the graph's size; each must be in [0, 10]. Node kinds (per node): dimensions and limits apply
    to each component; add_connection once per node. Connection kinds (per connection).
    Neural kinds: function per neuron, weight and source per input.
    """

    # Outer graph, per node
    dimensions: float = bounded(0.2, 0.0, 10.0)  # each of the 3 edge lengths
    joint: float = bounded(0.1, 0.0, 10.0)  # new random joint type
    limits: float = bounded(0.2, 0.0, 10.0)  # each joint limit
    recursive_limit: float = bounded(0.1, 0.0, 10.0)  # a step of +-1
    add_connection: float = bounded(0.2, 0.0, 10.0)  # a new random connection
    # Outer graph, per connection
    face: float = bounded(0.1, 0.0, 10.0)  # new random face
    position: float = bounded(0.15, 0.0, 10.0)  # each of u, v
    orientation: float = bounded(0.1, 0.0, 10.0)  # each of roll, pitch, yaw
    scale: float = bounded(0.15, 0.0, 10.0)
    reflection: float = bounded(0.05, 0.0, 10.0)  # flip
    terminal_only: float = bounded(0.05, 0.0, 10.0)  # flip
    child: float = bounded(0.1, 0.0, 10.0)  # move the child pointer to another random node
    remove_connection: float = bounded(0.1, 0.0, 10.0)
    # Inner graphs
    function: float = bounded(0.2, 0.0, 10.0)  # per neuron: new random function
    weight: float = bounded(0.6, 0.0, 10.0)  # per input of a neuron or effector
    source: float = bounded(0.4, 0.0, 10.0)  # per input: re-draw where it reads from (the weight stays)
    # How a scalar changes: value + change * max(|value|, floor * span) * g, with g the sum of
    # `terms` uniforms on [-1, 1] normalised to unit variance (Gaussian-like), span the width of
    # the legal range; with probability `negation` (where negative values are legal) the
    # mutation negates the value instead. Then the value is clamped to its bounds.
    change: float = bounded(0.3, 0.0, 10.0)
    terms: int = bounded(3, 1, 12, integer=True)
    negation: float = bounded(0.1, 0.0, 1.0)
    floor: float = bounded(0.1, 0.0, 1.0)
    # Rate at which the reproduction code mutates children of crossover and grafting.
    mating_scale: float = bounded(0.5, 0.0, 1.0)
    # Sizes of the random nodes and neurons that mutation adds.
    size: RandomSize = field(default_factory=RandomSize)

    def __post_init__(self) -> None:
        checks.enforce(self, checks.nested("size", self.size, RandomSize))


def mutate(genome: Genome, rng: np.random.Generator, config: MutationConfig = MutationConfig(),
           rate: float = 1.0) -> Genome:
    """A mutated, valid, garbage-collected copy of a valid `genome` (steps in the module doc).

    `rate` multiplies every frequency (1 for asexual reproduction, config.mating_scale for
    children of matings).
    """
    return mutate_counted(genome, rng, config, rate)[0]


def mutate_counted(genome: Genome, rng: np.random.Generator,
                   config: MutationConfig = MutationConfig(), rate: float = 1.0) -> tuple[Genome, int]:
    """`mutate`, also returning how many parameters it changed (for lineage statistics).

    Counted: every parameter whose value changed, added and removed connections, moved child
    pointers and re-drawn input sources; not counted: the always-added random node and neurons.
    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate >= 0):
        raise ValueError(f"rate: {rate!r} must be a finite number >= 0")
    mutator = _Mutator(rng, config, rate)
    return mutator.genome(genome), mutator.changes


def remove_connection(genome: Genome, node_index: int, connection_index: int,
                      rng: np.random.Generator) -> Genome:
    """`genome` without nodes[node_index].connections[connection_index].

    The node's CHILD inputs through later connections are renumbered so they keep reading the
    same connection; those through the removed one are re-drawn with `random_input` (keeping
    their weight). Nodes left unreachable are not removed (see `prune`).
    """
    node = genome.nodes[node_index]
    if not 0 <= connection_index < len(node.connections):
        n = len(node.connections)
        raise ValueError(f"connection_index: {connection_index} is outside [0, {n - 1}] "
                         f"(nodes[{node_index}] has {n} connection(s))")
    connections = node.connections[:connection_index] + node.connections[connection_index + 1:]
    broken: list[tuple[int, int]] = []  # (neuron index or -1 for effectors, input index)

    def renumber(owner: int) -> Callable[[int, Input], Input]:
        def renumber_input(k: int, inp: Input) -> Input:
            if inp.where is not Where.CHILD or inp.connection < connection_index:
                return inp
            if inp.connection == connection_index:
                broken.append((owner, k))
                return inp
            return replace(inp, connection=inp.connection - 1)

        return renumber_input

    neurons = tuple(Neuron(n.function, tuple(_map_indexed(n.inputs, renumber(i))))
                    for i, n in enumerate(node.neurons))
    effectors = tuple(_map_indexed(node.effectors, renumber(-1)))
    nodes = list(genome.nodes)
    nodes[node_index] = replace(node, connections=connections, neurons=neurons, effectors=effectors)
    for owner, k in broken:
        nodes[node_index] = _redraw(rng, nodes, node_index, len(genome.global_neurons), owner, k)
    return Genome(nodes=tuple(nodes), global_neurons=genome.global_neurons)


def repair(genome: Genome, rng: np.random.Generator) -> Genome:
    """Re-draw (with `random_input` or `random_effector`, keeping the weight) every neural input
    that `input_problems` finds invalid, e.g. after the topology changed under it.

    Inputs of node neurons, node effectors and global neurons are checked in that order, node by
    node; valid inputs are kept as they are. Problems other than in inputs (a wrong arity, a bad
    connection) are not repair's business: they are left as they are.
    """
    nodes = list(genome.nodes)
    global_neurons = list(genome.global_neurons)
    n_global = len(global_neurons)
    repaired = False
    for i, node in enumerate(genome.nodes):
        for j, neuron in enumerate(node.neurons):
            for k, inp in enumerate(neuron.inputs):
                if input_problems(inp, nodes, i, n_global):
                    nodes[i] = _redraw(rng, nodes, i, n_global, j, k)
                    repaired = True
        for k, inp in enumerate(node.effectors):
            if input_problems(inp, nodes, i, n_global):
                nodes[i] = _redraw(rng, nodes, i, n_global, -1, k)
                repaired = True
    for j, neuron in enumerate(genome.global_neurons):
        for k, inp in enumerate(neuron.inputs):
            if input_problems(inp, nodes, None, n_global):
                new = _keep_weight(random_input(rng, nodes, None, n_global), inp)
                global_neurons[j] = _with_input(global_neurons[j], k, new)
                repaired = True
    if not repaired:
        return genome
    return Genome(nodes=tuple(nodes), global_neurons=tuple(global_neurons))


def tidy(genome: Genome, rng: np.random.Generator) -> Genome:
    """`genome` after a change of topology: its unreachable nodes removed (`prune_nodes`), then
    the neural inputs that made invalid re-drawn (`repair`)."""
    return repair(prune_nodes(genome), rng)


def _redraw(rng: np.random.Generator, nodes: list[Node], node_index: int, n_global: int,
            neuron: int, k: int) -> Node:
    """nodes[node_index] with input k of its neuron `neuron` (-1: effector k) re-drawn at random,
    keeping its weight."""
    node = nodes[node_index]
    if neuron < 0:
        new = _keep_weight(random_effector(rng, nodes, node_index, n_global), node.effectors[k])
        return replace(node, effectors=node.effectors[:k] + (new,) + node.effectors[k + 1:])
    old = node.neurons[neuron]
    new = _keep_weight(random_input(rng, nodes, node_index, n_global), old.inputs[k])
    neurons = list(node.neurons)
    neurons[neuron] = _with_input(old, k, new)
    return replace(node, neurons=tuple(neurons))


def _keep_weight(new: Input, old: Input) -> Input:
    """`new` with the weight of `old`, unless that weight is itself illegal."""
    return replace(new, weight=old.weight) if bounds.WEIGHT.contains(old.weight) else new


def _with_input(neuron: Neuron, k: int, inp: Input) -> Neuron:
    return Neuron(neuron.function, neuron.inputs[:k] + (inp,) + neuron.inputs[k + 1:])


def _map_indexed(items: tuple[Input, ...], f: Callable[[int, Input], Input]) -> list[Input]:
    return [f(k, item) for k, item in enumerate(items)]


class _Mutator:
    """One mutation: the generator, the configuration, the rate and a count of changes."""

    def __init__(self, rng: np.random.Generator, config: MutationConfig, rate: float) -> None:
        self.rng = rng
        self.config = config
        self.rate = rate
        self.changes = 0
        self.graph(1)

    def graph(self, elements: int) -> None:
        """Start mutating a graph of `elements` elements (N in the module doc)."""
        self.elements = elements
        self._chances: dict[float, float] = {}  # frequency -> chance, for this graph

    def happens(self, frequency: float) -> bool:
        """Whether a mutation of this frequency applies to one parameter of the current graph."""
        chance = self._chances.get(frequency)
        if chance is None:  # the same few frequencies, a quarter of a million times a generation
            chance = self._chances[frequency] = min(1.0, self.rate * frequency / self.elements)
        return self.rng.random() < chance

    def count(self, old: object, new: object) -> None:
        self.changes += old != new

    def genome(self, genome: Genome) -> Genome:
        genome = tidy(self.outer(genome), self.rng)
        return prune(self.inner(genome))

    # --- scalar kinds ---

    def scalar(self, value: float, frequency: float, allowed: Range, negatable: bool) -> float:
        if not self.happens(frequency):
            return value
        config = self.config
        if negatable and self.rng.random() < config.negation:
            new = -value
        else:
            magnitude = max(abs(value), config.floor * (allowed.high - allowed.low))
            g = float(self.rng.uniform(-1.0, 1.0, config.terms).sum()) * math.sqrt(3.0 / config.terms)
            new = value + config.change * magnitude * g  # g has unit variance, |g| <= sqrt(3 terms)
        new = allowed.clamp(float(new))
        self.count(value, new)
        return new

    def scalars(self, values: _V, frequency: float, allowed: Range, negatable: bool) -> _V:
        return tuple([self.scalar(v, frequency, allowed, negatable) for v in values])  # type: ignore[return-value]

    def flip(self, value: bool, frequency: float) -> bool:
        if not self.happens(frequency):
            return value
        self.changes += 1
        return not value

    def choice(self, value: _T, options: tuple[_T, ...], frequency: float) -> _T:
        """A different member of `options` than `value`, drawn uniformly, if a mutation happens."""
        if not self.happens(frequency):
            return value
        others = [o for o in options if o != value]
        self.changes += 1
        return others[int(self.rng.integers(len(others)))]

    # --- outer graph ---

    def outer(self, genome: Genome) -> Genome:
        config, rng = self.config, self.rng
        n = len(genome.nodes)
        n_global = len(genome.global_neurons)
        self.graph(n + sum(len(node.connections) for node in genome.nodes))
        nodes = list(genome.nodes)
        for i in range(n):  # step 1
            nodes[i] = self.node(nodes, i, n_global)
        if n < bounds.MAX_NODES:  # step 2
            nodes.append(random_node(rng, n + 1, config.size, n_global))
        for i in range(n):  # step 3
            connections = tuple(self.connection(c, len(nodes)) for c in nodes[i].connections)
            nodes[i] = replace(nodes[i], connections=connections)
        genome = Genome(nodes=tuple(nodes), global_neurons=genome.global_neurons)
        for i in range(n):  # step 4
            genome = self.add_remove_connections(genome, i)
        return genome

    def node(self, nodes: list[Node], i: int, n_global: int) -> Node:
        config = self.config
        node = nodes[i]
        dimensions = self.scalars(node.dimensions, config.dimensions, bounds.DIMENSION, False)
        limits = self.scalars(node.limits, config.limits, bounds.JOINT_LIMIT, False)
        recursive_limit = node.recursive_limit
        if self.happens(config.recursive_limit):
            low, high = int(bounds.RECURSIVE_LIMIT.low), int(bounds.RECURSIVE_LIMIT.high)
            step = 1 if self.rng.random() < 0.5 else -1
            if not low <= recursive_limit + step <= high:
                step = -step
            recursive_limit += step
            self.count(node.recursive_limit, recursive_limit)
        node = replace(node, dimensions=dimensions, limits=limits, recursive_limit=recursive_limit)
        joint = self.choice(node.joint, _JOINTS, config.joint)
        if joint is not node.joint:
            node = self.resize_joint(nodes, i, node, joint, n_global)
        return node

    def resize_joint(self, nodes: list[Node], i: int, node: Node, joint: JointType,
                     n_global: int) -> Node:
        """`node` with a new joint type: its first limits and effectors kept, the rest drawn."""
        dofs = joint.dofs
        limits = node.limits[:dofs]
        limits += random_limits(self.rng, joint)[len(limits):]
        kept = node.effectors[:dofs]
        if len(kept) < dofs:
            scope = list(nodes)
            scope[i] = node
            kept += random_effectors(self.rng, scope, i, n_global, joint)[len(kept):]
        return replace(node, joint=joint, limits=limits, effectors=kept)

    def connection(self, c: Connection, n_nodes: int) -> Connection:
        config = self.config
        child = c.child
        if n_nodes > 1 and self.happens(config.child):
            child = int(self.rng.integers(n_nodes - 1))
            child += child >= c.child
            self.changes += 1
        return Connection(
            child=child,
            face=self.choice(c.face, _FACE_INDICES, config.face),
            position=self.scalars(c.position, config.position, bounds.FACE_POSITION, True),
            orientation=self.scalars(c.orientation, config.orientation, bounds.ORIENTATION, True),
            scale=self.scalar(c.scale, config.scale, bounds.SCALE, negatable=False),
            reflection=self.flip(c.reflection, config.reflection),
            terminal_only=self.flip(c.terminal_only, config.terminal_only),
        )

    def add_remove_connections(self, genome: Genome, i: int) -> Genome:
        config, rng = self.config, self.rng
        node = genome.nodes[i]
        existing = len(node.connections)
        if existing < bounds.MAX_CONNECTIONS and self.happens(config.add_connection):
            nodes = list(genome.nodes)
            added = random_connection(rng, len(nodes))
            nodes[i] = replace(node, connections=node.connections + (added,))
            genome = Genome(nodes=tuple(nodes), global_neurons=genome.global_neurons)
            self.changes += 1
        removed = [k for k in range(existing) if self.happens(config.remove_connection)]
        for k in reversed(removed):
            genome = remove_connection(genome, i, k, rng)
            self.changes += 1
        return genome

    # --- inner graphs ---

    def inner(self, genome: Genome) -> Genome:
        rng = self.rng
        counts = [len(node.neurons) for node in genome.nodes]
        n_global = len(genome.global_neurons)
        self.graph(sum(counts) + sum(len(node.effectors) for node in genome.nodes) + n_global)
        if self.elements == 0:
            return genome
        nodes = list(genome.nodes)
        global_neurons = list(genome.global_neurons)
        if n_global < bounds.MAX_GLOBAL_NEURONS:  # step 2: new neurons
            global_neurons.append(random_neuron(rng, nodes, None, n_global))
        n_all = len(global_neurons)
        for i, node in enumerate(nodes):
            if len(node.neurons) < bounds.MAX_NEURONS:
                nodes[i] = replace(node, neurons=node.neurons + (random_neuron(rng, nodes, i, n_all),))
        for i in range(len(nodes)):  # step 1: parameters and source pointers
            node = nodes[i]
            neurons = tuple(self.neuron(nodes, i, n_all, neuron) if j < counts[i] else neuron
                            for j, neuron in enumerate(node.neurons))
            effectors = tuple(self.input(nodes, i, n_all, e, effector=True) for e in node.effectors)
            nodes[i] = replace(node, neurons=neurons, effectors=effectors)
        global_neurons = [self.neuron(nodes, None, n_all, neuron) if j < n_global else neuron
                          for j, neuron in enumerate(global_neurons)]
        return Genome(nodes=tuple(nodes), global_neurons=tuple(global_neurons))

    def neuron(self, nodes: list[Node], i: int | None, n_global: int, neuron: Neuron) -> Neuron:
        function = self.choice(neuron.function, _FUNCTIONS, self.config.function)
        inputs = neuron.inputs
        arity = function.arity
        if len(inputs) != arity:
            inputs = inputs[:arity]
            inputs += tuple([random_input(self.rng, nodes, i, n_global) for _ in range(arity - len(inputs))])
        return Neuron(function, tuple([self.input(nodes, i, n_global, inp) for inp in inputs]))

    def input(self, nodes: list[Node], i: int | None, n_global: int, inp: Input,
              effector: bool = False) -> Input:
        weight = self.scalar(inp.weight, self.config.weight, bounds.WEIGHT, negatable=True)
        if self.happens(self.config.source):
            if effector and i is not None:
                new = random_effector(self.rng, nodes, i, n_global)
            else:
                new = random_input(self.rng, nodes, i, n_global)
            self.count(replace(inp, weight=weight), replace(new, weight=weight))
            return replace(new, weight=weight)
        return replace(inp, weight=weight) if weight != inp.weight else inp
