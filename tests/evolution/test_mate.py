"""Mating (§7.2): crossover and grafting give valid children with material from both parents."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.evolution.mate import crossover, graft
from bestiary.evolution.prune import prune, reachable_nodes
from bestiary.genome import bounds
from bestiary.genome.model import Connection, Genome, Input, JointType, Neuron, NeuronFn, Node, Source, Where
from bestiary.genome.random import RandomSize, random_genome
from bestiary.genome.validate import validate

SIZE = RandomSize(nodes=(1, 6), connections=(0, 3), neurons=(0, 4), global_neurons=(0, 3))


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def chain(dims: list[float], neurons: int = 0) -> Genome:
    """Nodes 0 -> 1 -> ... -> n-1, node i a cube of edge dims[i], each with `neurons` neurons,
    a revolute joint and an effector reading its last neuron (or a sensor)."""
    nodes = []
    for i, d in enumerate(dims):
        own = tuple(Neuron(NeuronFn.ABS, (Input(Source.SENSOR, 1.0, index=3),)) for _ in range(neurons))
        effector = Input(Source.NEURON, 1.0, index=neurons - 1) if neurons else Input(Source.SENSOR, 1.0)
        connections = (Connection(child=i + 1),) if i + 1 < len(dims) else ()
        nodes.append(Node((d, d, d), JointType.REVOLUTE, (1.0,), neurons=own, effectors=(effector,),
                          connections=connections))
    return Genome(nodes=tuple(nodes))


def edges(g: Genome) -> list[float]:
    return [n.dimensions[0] for n in g.nodes]


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_children_are_valid_and_deterministic(seed):
    r = rng(seed)
    a, b = random_genome(r, SIZE), random_genome(r, SIZE)
    for mate in (crossover, graft):
        child = mate(a, b, rng(seed))
        assert validate(child) == []
        assert child == mate(a, b, rng(seed))
        assert prune(child) == child
        assert len(reachable_nodes(child.nodes)) == len(child.nodes)


def test_crossover_at_fixed_points_takes_rows_from_both():
    a, b = chain([0.1] * 4), chain([0.9] * 4)
    assert edges(crossover(a, b, rng(0), points=[2])) == [0.1, 0.1, 0.9, 0.9]
    assert edges(crossover(a, b, rng(0), points=[1, 3])) == [0.1, 0.9, 0.9, 0.1]
    # the child is as long as the parent it copies last
    a3, b5 = chain([0.1] * 3), chain([0.9] * 5)
    assert edges(crossover(a3, b5, rng(0), points=[1])) == [0.1, 0.9, 0.9, 0.9, 0.9]
    assert edges(crossover(a3, b5, rng(0), points=[1, 2])) == [0.1, 0.9, 0.1]
    assert edges(crossover(b5, a3, rng(0), points=[3])) == [0.9, 0.9, 0.9]


def test_crossover_connections_keep_targets_or_are_reassigned():
    a, b = chain([0.1, 0.2, 0.3, 0.4, 0.5]), chain([0.9, 0.8])
    reassigned = set()
    for seed in range(20):
        child = crossover(a, b, rng(seed), points=[2])
        assert validate(child) == []
        # rows 0, 1 from a, and the child is as long as b
        assert edges(child) == [0.1, 0.2]
        assert child.nodes[0].connections[0].child == 1  # same relative target
        reassigned.add(child.nodes[1].connections[0].child)  # pointed at row 2: out of range
    assert reassigned == {0, 1}


def test_crossover_repairs_neural_references():
    # b's root reads neuron 2 of its child (connection 0); in the child, row 1 comes from a
    # and has a single neuron, so that input must be re-drawn.
    a, b = chain([0.1, 0.1], neurons=1), chain([0.9, 0.9], neurons=3)
    root = b.nodes[0]
    reader = Input(Source.NEURON, 1.5, where=Where.CHILD, connection=0, index=2)
    b = Genome(nodes=(Node(root.dimensions, root.joint, root.limits, neurons=root.neurons,
                           effectors=(reader,), connections=root.connections),) + b.nodes[1:],
               global_neurons=(Neuron(NeuronFn.ABS, (Input(Source.CONSTANT),)),))
    assert validate(b) == []
    for seed in range(10):
        child = crossover(b, a, rng(seed), points=[1])
        assert validate(child) == []
        assert edges(child) == [0.9, 0.1]
        assert child.nodes[0].effectors[0].weight == 1.5


def test_crossover_default_points_mix_parents():
    a, b = chain([0.1] * 5), chain([0.9] * 5)
    mixed = 0
    for seed in range(30):
        kinds = set(edges(crossover(a, b, rng(seed))))
        assert kinds <= {0.1, 0.9} and 0.1 in kinds  # the root always comes from a
        mixed += kinds == {0.1, 0.9}
    assert mixed == 30  # with equal lengths every crossover point keeps material from b


def test_crossover_rejects_bad_points():
    a, b = chain([0.1] * 3), chain([0.9] * 2)
    for points in ([0], [3], [2, 1], [1, 1], []):
        with pytest.raises(ValueError, match="points"):
            crossover(a, b, rng(0), points=points)


def test_graft_appends_the_subtree_of_b():
    a = chain([0.1, 0.2, 0.3])
    b = chain([0.7, 0.8, 0.9])
    seen_a, seen_b = set(), set()
    for seed in range(40):
        child = graft(a, b, rng(seed))
        assert validate(child) == []
        e = edges(child)
        a_part, b_part = [x for x in e if x < 0.5], [x for x in e if x > 0.5]
        # a's prefix up to the redirected connection, then b's chain from the chosen node on
        assert a_part in ([0.1], [0.1, 0.2])
        assert b_part in ([0.7, 0.8, 0.9], [0.8, 0.9], [0.9])
        assert e == a_part + b_part
        graft_point = len(a_part)
        assert child.nodes[graft_point - 1].connections[0].child == graft_point
        assert len(reachable_nodes(child.nodes)) == len(child.nodes)
        seen_a.add(len(a_part))
        seen_b.add(len(b_part))
    assert seen_a == {1, 2} and seen_b == {1, 2, 3}


def test_graft_onto_a_genome_without_connections():
    a = chain([0.1])
    b = chain([0.7, 0.8])
    for seed in range(10):
        child = graft(a, b, rng(seed))
        assert validate(child) == []
        assert edges(child)[0] == 0.1 and len(child.nodes[0].connections) == 1
        assert edges(child)[1:] in ([0.7, 0.8], [0.8])


def test_graft_respects_max_nodes():
    a = chain([0.1] * bounds.MAX_NODES)
    b = chain([0.9] * 10)
    for seed in range(10):
        child = graft(a, b, rng(seed))
        assert validate(child) == []
        assert len(child.nodes) <= bounds.MAX_NODES
        assert 0.9 in edges(child)  # a's chain is cut where the graft goes, so there is room


def test_graft_without_room_copies_a():
    # a full genome whose every connection is doubled: redirecting one frees no node
    a = chain([0.1] * bounds.MAX_NODES)
    a = Genome(nodes=tuple(replace(n, connections=n.connections * 2) for n in a.nodes))
    for seed in range(5):
        assert graft(a, chain([0.9]), rng(seed)) == a


def test_graft_repairs_global_references():
    # b's effector reads global neuron 1; a has no global neurons, so it must be re-drawn
    a = chain([0.1, 0.2])
    b = chain([0.9])
    node = b.nodes[0]
    b = Genome(nodes=(Node(node.dimensions, node.joint, node.limits,
                           effectors=(Input(Source.GLOBAL, 2.5, index=1),)),),
               global_neurons=(Neuron(NeuronFn.ABS, (Input(Source.CONSTANT),)),) * 2)
    assert validate(b) == []
    for seed in range(10):
        child = graft(a, b, rng(seed))
        assert validate(child) == []
        assert child.global_neurons == ()
        assert child.nodes[-1].dimensions[0] == 0.9 and child.nodes[-1].effectors[0].weight == 2.5
