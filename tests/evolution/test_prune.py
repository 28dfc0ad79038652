"""Garbage collection: exactly the unconnected elements go, references keep their targets."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.brain import Brain
from bestiary.develop import develop
from bestiary.evolution.prune import ZERO_INPUT, prune, reachable_nodes
from bestiary.genome.model import Connection, Genome, Input, JointType, Neuron, NeuronFn, Node, Source, Where
from bestiary.genome.random import RandomSize, random_genome
from bestiary.genome.validate import validate

SIZE = RandomSize(nodes=(1, 6), connections=(0, 3), neurons=(0, 4), global_neurons=(0, 3))


def box(d: float) -> tuple[float, float, float]:
    return (d, d, d)


def neuron_in(index: int, where: Where = Where.SELF, **kw) -> Input:
    return Input(Source.NEURON, 1.0, where=where, index=index, **kw)


def sensor_in(index: int = 3) -> Input:
    return Input(Source.SENSOR, 1.0, index=index)


def unary(fn: NeuronFn, inp: Input) -> Neuron:
    return Neuron(fn, (inp,))


def revolute(*, effector: Input, **kw) -> Node:
    return Node(box(kw.pop("d", 0.3)), JointType.REVOLUTE, (1.0,), effectors=(effector,), **kw)


def test_unreachable_node_removed_and_node_indices_remapped():
    # 0 -> 2 -> 3, node 1 unreachable. A global neuron reads node 3's neuron and node 1's sensor.
    g = Genome(
        nodes=(
            Node(box(0.1), connections=(Connection(child=2),)),
            Node(box(0.2), connections=(Connection(child=3),)),
            Node(box(0.3), connections=(Connection(child=3, face=2),)),
            revolute(d=0.4, effector=Input(Source.GLOBAL, 2.0, index=0),
                     neurons=(unary(NeuronFn.SIN, sensor_in()),)),
        ),
        global_neurons=(
            Neuron(NeuronFn.SUM, (
                Input(Source.NEURON, 0.5, where=Where.NODE, node=3, index=0, instance=1),
                Input(Source.SENSOR, 0.7, where=Where.NODE, node=1, index=4),
            )),
        ),
    )
    assert validate(g) == []
    p = prune(g)
    assert validate(p) == []
    assert [n.dimensions[0] for n in p.nodes] == [0.1, 0.3, 0.4]
    assert p.nodes[0].connections[0].child == 1  # still node "0.3"
    assert [c.child for c in p.nodes[1].connections] == [2]  # still node "0.4"
    reads_node3, reads_node1 = p.global_neurons[0].inputs
    assert (reads_node3.node, reads_node3.instance, reads_node3.index, reads_node3.weight) == (2, 1, 0, 0.5)
    assert reads_node3.where is Where.NODE
    assert reads_node1 == ZERO_INPUT  # the instance can never grow: it read 0 and still does
    assert p.nodes[2].neurons == g.nodes[3].neurons  # a SIN neuron read by the global neuron


def test_unused_neurons_removed_and_neuron_indices_remapped():
    # Effector <- n2 (sigmoid) <- n4 (cos); n0, n1, n3 unused; n3 reads n2, which doesn't make n3 live.
    neurons = (
        unary(NeuronFn.ABS, sensor_in()),
        unary(NeuronFn.ATAN, neuron_in(0)),
        unary(NeuronFn.SIGMOID, neuron_in(4)),
        unary(NeuronFn.LOG, neuron_in(2)),
        unary(NeuronFn.COS, sensor_in(5)),
    )
    g = Genome(nodes=(Node(box(0.3), connections=(Connection(child=1),)),
                      revolute(effector=Input(Source.NEURON, 1.5, index=2), neurons=neurons)))
    assert validate(g) == []
    p = prune(g)
    assert validate(p) == []
    kept = p.nodes[1].neurons
    assert [n.function for n in kept] == [NeuronFn.SIGMOID, NeuronFn.COS]
    assert p.nodes[1].effectors[0] == Input(Source.NEURON, 1.5, index=0)  # still the sigmoid
    assert kept[0].inputs[0].index == 1  # the sigmoid still reads the cos
    assert kept[1] == neurons[4]


def test_child_global_and_parent_references():
    # Root effector-less; node 1 (child of the root via connection 1) has an effector reading
    # PARENT neuron 1: the root keeps neurons 0 and 1 (prefix), its neuron 2 goes.
    # The root's neuron 1 reads CHILD (connection 1) neuron 2 of node 1 and global neuron 1.
    child_neurons = (
        unary(NeuronFn.ABS, sensor_in()),
        unary(NeuronFn.SIN, sensor_in()),
        unary(NeuronFn.COS, sensor_in()),
    )
    root_neurons = (
        unary(NeuronFn.ABS, sensor_in()),
        Neuron(NeuronFn.SUM, (neuron_in(2, Where.CHILD, connection=1), Input(Source.GLOBAL, index=1))),
        unary(NeuronFn.EXPT, sensor_in()),
    )
    g = Genome(
        nodes=(
            Node(box(0.3), neurons=root_neurons, connections=(Connection(child=2), Connection(child=1))),
            revolute(effector=neuron_in(1, Where.PARENT), neurons=child_neurons),
            Node(box(0.5)),
        ),
        global_neurons=(
            unary(NeuronFn.ABS, Input(Source.CONSTANT, 1.0)),
            unary(NeuronFn.ATAN, Input(Source.CONSTANT, 2.0)),
        ),
    )
    assert validate(g) == []
    p = prune(g)
    assert validate(p) == []
    assert [n.function for n in p.nodes[0].neurons] == [NeuronFn.ABS, NeuronFn.SUM]
    assert p.nodes[1].effectors[0] == neuron_in(1, Where.PARENT)
    assert [n.function for n in p.nodes[1].neurons] == [NeuronFn.COS]
    via_child, via_global = p.nodes[0].neurons[1].inputs
    assert (via_child.where, via_child.connection, via_child.index) == (Where.CHILD, 1, 0)
    assert p.global_neurons == (g.global_neurons[1],)
    assert via_global == Input(Source.GLOBAL, index=0)


def test_neurons_of_rigid_only_genome_all_go_but_nodes_stay():
    g = Genome(
        nodes=(Node(box(0.3), neurons=(unary(NeuronFn.ABS, sensor_in()),),
                    connections=(Connection(child=1),)),
               Node(box(0.4), neurons=(unary(NeuronFn.SIN, neuron_in(0, Where.PARENT)),))),
        global_neurons=(unary(NeuronFn.ABS, Input(Source.CONSTANT)),),
    )
    p = prune(g)
    assert p == Genome(nodes=tuple(Node(n.dimensions, connections=n.connections) for n in g.nodes))


def test_prune_keeps_connected_genome_unchanged():
    g = Genome(nodes=(Node(box(0.3), connections=(Connection(child=0),)),))
    assert prune(g) is g


def test_reachable_nodes_skip():
    nodes = (Node(box(0.1), connections=(Connection(child=1), Connection(child=2))),
             Node(box(0.1), connections=(Connection(child=2),)), Node(box(0.1)))
    assert reachable_nodes(nodes) == [0, 1, 2]
    assert reachable_nodes(nodes, skip=(0, 1)) == [0, 1, 2]
    assert reachable_nodes(nodes, skip=(0, 0)) == [0, 2]
    assert reachable_nodes(nodes, root=1) == [1, 2]


def effector_trace(genome: Genome, seed: int, steps: int = 12) -> np.ndarray:
    """Effector values over a few brain steps with random sensor values."""
    brain = Brain(develop(genome).wiring)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        brain.sensors[:] = rng.uniform(-1.0, 1.0, brain.sensors.shape)
        out.append(brain.step(0.01).copy())
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_prune_is_valid_idempotent_and_preserves_the_creature(seed):
    g = random_genome(np.random.default_rng(seed), SIZE)
    p = prune(g)
    assert validate(p) == []
    assert prune(p) == p
    assert len(p.nodes) == len(reachable_nodes(g.nodes))
    assert len(reachable_nodes(p.nodes)) == len(p.nodes)
    body, pruned_body = develop(g).body, develop(p).body
    assert len(body.parts) == len(pruned_body.parts)
    for a, b in zip(body.parts, pruned_body.parts):
        assert np.array_equal(a.size, b.size) and np.array_equal(a.position, b.position)
        assert a.joint is b.joint and a.parent == b.parent
    assert np.array_equal(effector_trace(g, seed), effector_trace(p, seed))
