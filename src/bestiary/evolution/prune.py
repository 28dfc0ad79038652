"""Garbage collection of a genome's unconnected elements (paper §7.1, step 5).

Connectedness is propagated outwards through the morphology from the root node and backwards
through the neural graphs from the effectors; everything else is removed and the remaining
indices are renumbered, so every surviving reference still points at the same logical target.

The rules are conservative, decided on the genome graph alone (no development):

- Nodes: a node is kept if it is reachable from the root (nodes[0]) through connections, any
  connection counting (terminal-only ones and ones a recursive limit may cut too).
- Neurons: every effector of every kept node is live. A neuron is kept if a live element (an
  effector or a kept neuron, global ones included) could read it in some developed instance:
  SELF reads the reader's own node, CHILD reads the child node of that connection, NODE (global
  neurons) reads that node, GLOBAL reads that global neuron, and PARENT reads the same index in
  every node that has a connection to the reader's node. A PARENT-read neuron also keeps every
  lower-numbered neuron of its node, so PARENT indices, which name a neuron of whatever parent a
  part happens to have, never need renumbering.

Removed nodes can still be named by global neurons' NODE inputs (an instance that is never
grown); those inputs read 0 and become the equivalent canonical constant 0. Pruning therefore
never changes the developed creature or its behaviour, and it is idempotent.
"""

from __future__ import annotations

import operator
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from typing import TypeVar

from bestiary.genome.model import Connection, Genome, Input, Neuron, Node, Source, Where, replace

# What an input that reads nothing is rewritten to: same value (0), canonical form.
ZERO_INPUT = Input(Source.CONSTANT, weight=0.0)

# A neuron's address: (node index, neuron index), node None for a global neuron.
NeuronKey = tuple[int | None, int]


def prune(genome: Genome) -> Genome:
    """Remove unreachable nodes, then neurons no effector can read (rules in the module doc)."""
    return prune_neurons(prune_nodes(genome))


def reachable_nodes(nodes: Sequence[Node], root: int = 0, skip: tuple[int, int] | None = None) -> list[int]:
    """Indices of the nodes reachable from `root` through connections, in breadth-first order.

    `skip` is a connection not to follow, as (node index, connection index).
    """
    order = [root]
    seen = {root}
    queue = deque(order)
    while queue:
        parent = queue.popleft()
        for k, connection in enumerate(nodes[parent].connections):
            if (parent, k) == skip or connection.child in seen:
                continue
            seen.add(connection.child)
            order.append(connection.child)
            queue.append(connection.child)
    return order


def prune_nodes(genome: Genome) -> Genome:
    """Remove the nodes not reachable from the root, renumbering the rest in stored order."""
    kept = sorted(reachable_nodes(genome.nodes))
    if len(kept) == len(genome.nodes):
        return genome
    return renumber_nodes(genome, kept)


def renumber_nodes(genome: Genome, kept: list[int]) -> Genome:
    """Keep only the nodes `kept` (old indices, in their new order) and renumber references.

    Connections must point only at kept nodes. Global NODE inputs naming a dropped node read 0
    and become ZERO_INPUT.
    """
    new_index = {old: new for new, old in enumerate(kept)}

    def renumber(inp: Input) -> Input:
        if inp.where is not Where.NODE:
            return inp
        if inp.node not in new_index:
            return ZERO_INPUT
        new = new_index[inp.node]
        return inp if new == inp.node else replace(inp, node=new)

    def renumber_connection(c: Connection) -> Connection:
        new = new_index[c.child]
        return c if new == c.child else replace(c, child=new)

    nodes = tuple(
        _with(node, connections=_same_or(node.connections, tuple(map(renumber_connection, node.connections))))
        for node in (genome.nodes[old] for old in kept)
    )
    return Genome(nodes=nodes, global_neurons=_map_neurons(genome.global_neurons, renumber))


def prune_neurons(genome: Genome) -> Genome:
    """Remove the neurons no effector can read (rules in the module doc), renumbering the rest."""
    keep = live_neurons(genome)
    counts = [len(node.neurons) for node in genome.nodes]
    if sum(len(k) for k in keep[:-1]) == sum(counts) and len(keep[-1]) == len(genome.global_neurons):
        return genome
    # new_index[owner][old neuron index] -> new index; the owner -1 is the global neurons.
    new_index = [{old: new for new, old in enumerate(sorted(k))} for k in keep]

    def renumber(reader: int | None) -> Callable[[Input], Input]:
        def renumber_input(inp: Input) -> Input:
            if inp.source is Source.GLOBAL:
                index = new_index[-1].get(inp.index)
            elif inp.source is Source.NEURON and inp.where is not Where.PARENT:
                owner = _target_node(genome, reader, inp)
                index = None if owner is None else new_index[owner].get(inp.index)
            else:
                return inp
            # A name of a neuron that does not exist reads 0 (only in genomes that fail validation).
            if index is None:
                return ZERO_INPUT
            return inp if index == inp.index else replace(inp, index=index)

        return renumber_input

    nodes = []
    for n, node in enumerate(genome.nodes):
        f = renumber(n)
        neurons = node.neurons if len(keep[n]) == len(node.neurons) else tuple(node.neurons[i] for i in sorted(keep[n]))
        nodes.append(_with(node, neurons=_same_or(node.neurons, _map_neurons(neurons, f)),
                           effectors=_same_or(node.effectors, tuple(map(f, node.effectors)))))
    global_neurons = _map_neurons((genome.global_neurons[i] for i in sorted(keep[-1])), renumber(None))
    return Genome(nodes=tuple(nodes), global_neurons=global_neurons)


def live_neurons(genome: Genome) -> list[set[int]]:
    """Per node, then last the global neurons: the indices of the neurons an effector can read."""
    nodes = genome.nodes
    parents: list[set[int]] = [set() for _ in nodes]
    for p, node in enumerate(nodes):
        for connection in node.connections:
            parents[connection.child].add(p)

    keep: list[set[int]] = [set() for _ in range(len(nodes) + 1)]
    queue: deque[NeuronKey] = deque()

    def mark(owner: int | None, index: int) -> None:
        neurons = genome.global_neurons if owner is None else nodes[owner].neurons
        kept = keep[-1 if owner is None else owner]
        if index < len(neurons) and index not in kept:
            kept.add(index)
            queue.append((owner, index))

    def read(reader: int | None, inputs: Iterable[Input]) -> None:
        for inp in inputs:
            if inp.source is Source.GLOBAL:
                mark(None, inp.index)
            elif inp.source is Source.NEURON and inp.where is Where.PARENT:
                for p in sorted(parents[reader]) if reader is not None else ():
                    for index in range(min(inp.index, len(nodes[p].neurons) - 1) + 1):
                        mark(p, index)
            elif inp.source is Source.NEURON:
                owner = _target_node(genome, reader, inp)
                if owner is not None:
                    mark(owner, inp.index)

    for n, node in enumerate(nodes):
        read(n, node.effectors)
    while queue:
        owner, index = queue.popleft()
        neuron = genome.global_neurons[index] if owner is None else nodes[owner].neurons[index]
        read(owner, neuron.inputs)
    return keep


def _target_node(genome: Genome, reader: int | None, inp: Input) -> int | None:
    """The node whose neurons a SELF, CHILD or NODE input of `reader` names (None: none)."""
    if inp.where is Where.NODE:
        return inp.node
    if reader is None:
        return None
    if inp.where is Where.SELF:
        return reader
    if inp.where is Where.CHILD:
        connections = genome.nodes[reader].connections
        return connections[inp.connection].child if inp.connection < len(connections) else None
    return None


def _map_neurons(neurons: Iterable[Neuron], f: Callable[[Input], Input]) -> tuple[Neuron, ...]:
    """The neurons with `f` applied to their inputs (a neuron `f` leaves alone is kept as it is)."""
    out = []
    for neuron in neurons:
        inputs = tuple(map(f, neuron.inputs))
        out.append(neuron if _same(inputs, neuron.inputs) else Neuron(neuron.function, inputs))
    return tuple(out)


_T = TypeVar("_T")
_N = TypeVar("_N", Node, Neuron)


def _same(new: tuple[object, ...], old: tuple[object, ...]) -> bool:
    """Whether `new` holds the very objects of `old` (then it is equal to it)."""
    return len(new) == len(old) and all(map(operator.is_, new, old))


def _same_or(old: tuple[_T, ...], new: tuple[_T, ...]) -> tuple[_T, ...]:
    """`old` if `new` holds the same objects, else `new`: equal either way, fewer copies."""
    return old if _same(new, old) else new


def _with(element: _N, **fields: tuple[object, ...]) -> _N:
    """`element` with these tuple fields, a copy only if one of them is another object."""
    if all(getattr(element, name) is value for name, value in fields.items()):
        return element
    return replace(element, **fields)
