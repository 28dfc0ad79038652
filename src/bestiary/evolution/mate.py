"""Mating of two genomes: crossover and grafting (paper §7.2, figure 7).

Both return a valid, garbage-collected child. Neural inputs that the combination made invalid
(a CHILD input whose child node now has fewer neurons, a global index beyond the child's
global neurons, a NODE input naming a node that is gone) are re-drawn with `random_input`,
keeping their weight (`mutate.repair`). Valid references are kept as they are, by index, just
as connections keep their relative targets. Children of matings are then usually mutated by
the reproduction code at the reduced rate MutationConfig.mating_scale.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from bestiary.evolution.mutate import tidy
from bestiary.evolution.prune import prune, reachable_nodes
from bestiary.genome import bounds
from bestiary.genome.model import Genome, Node, replace
from bestiary.genome.random import random_connection


def crossover(a: Genome, b: Genome, rng: np.random.Generator, points: Sequence[int] | None = None) -> Genome:
    """A child whose node rows are copied from `a`, switching source at each crossover point.

    The nodes of both parents are aligned as stored; row r comes from `a` before the first
    point, from `b` from the first point to the second, and so on. `points` are increasing
    integers in [1, min(len(a.nodes), len(b.nodes))]; by default 1 or 2 are drawn at random
    below len(b.nodes), so that the child has rows of b (none if b is a lone root: then the
    child is a copy of a).
    The child has as many nodes as the parent it copies last. Connections keep their child
    index; those that now point beyond the child's nodes are reassigned to a random node.

    Global neurons are crossed the same way with one random point p in [0, max of the two
    counts]: the child gets a's first p global neurons and b's from index p on.
    """
    limit = min(len(a.nodes), len(b.nodes))
    if points is None:
        # Points beyond the last row of b would copy nothing from it.
        high = min(len(a.nodes), len(b.nodes) - 1)
        count = min(int(rng.integers(1, 3)), high)
        points = sorted(int(p) for p in rng.choice(np.arange(1, high + 1), size=count, replace=False))
    else:
        points = [int(p) for p in points]
        if not points or any(not 1 <= p <= limit for p in points) or points != sorted(set(points)):
            raise ValueError(f"points: {points} must be increasing integers in [1, {limit}] "
                             f"(the smaller parent has {limit} node(s))")
    parents = (a, b)
    last = parents[len(points) % 2]
    rows: list[Node] = []
    for r in range(len(last.nodes)):
        rows.append(parents[sum(p <= r for p in points) % 2].nodes[r])
    n = len(rows)
    nodes = tuple(
        replace(node, connections=tuple(
            c if c.child < n else replace(c, child=int(rng.integers(n))) for c in node.connections))
        for node in rows
    )
    p = int(rng.integers(max(len(a.global_neurons), len(b.global_neurons)) + 1))
    global_neurons = a.global_neurons[:p] + b.global_neurons[p:]
    return prune(tidy(Genome(nodes=nodes, global_neurons=global_neurons), rng))


def graft(a: Genome, b: Genome, rng: np.random.Generator) -> Genome:
    """A copy of `a` with one of its connections redirected to a random node of `b`.

    The connection is drawn among those of a's nodes reachable from the root (if there is none,
    the root gets a new random connection). The nodes of `a` that this leaves unreachable are
    removed; the chosen node of `b` and all its descendants are appended in breadth-first
    order, their connections renumbered. If that would exceed bounds.MAX_NODES, only the first
    nodes of the subtree that fit are appended and connections to the others are reassigned to a
    random appended node; if not even one fits, the child is a copy of `a`. The child keeps
    a's global neurons.
    """
    nodes = list(a.nodes)
    reachable = reachable_nodes(nodes)
    choices = [(i, k) for i in sorted(reachable) for k in range(len(nodes[i].connections))]
    if choices:
        i, k = choices[int(rng.integers(len(choices)))]
    else:
        i, k = 0, 0
        nodes[0] = replace(nodes[0], connections=(random_connection(rng, len(nodes)),))
    target = int(rng.integers(len(b.nodes)))
    room = bounds.MAX_NODES - len(reachable_nodes(nodes, skip=(i, k)))
    if room < 1:
        return prune(a)

    subtree = reachable_nodes(b.nodes, root=target)[:room]
    offset = len(nodes)
    new_index = {old: offset + position for position, old in enumerate(subtree)}
    grafted = [
        replace(b.nodes[old], connections=tuple(
            replace(c, child=new_index[c.child] if c.child in new_index
                    else offset + int(rng.integers(len(subtree))))
            for c in b.nodes[old].connections))
        for old in subtree
    ]
    connections = list(nodes[i].connections)
    connections[k] = replace(connections[k], child=offset)
    nodes[i] = replace(nodes[i], connections=tuple(connections))
    child = Genome(nodes=tuple(nodes + grafted), global_neurons=a.global_neurons)
    return prune(tidy(child, rng))
