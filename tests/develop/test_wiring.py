"""Wiring the brain: per-instance neuron copies, reference resolution, globals, effectors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.develop import develop
from bestiary.develop.body import grow
from bestiary.develop.phenotype import FIRST_SENSOR_SLOT, ONE_SLOT, ZERO_SLOT
from bestiary.develop.wiring import wire
from bestiary.genome import bounds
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
)
from bestiary.genome.random import random_genome

BOX = (0.3, 0.2, 0.1)


def const(weight: float) -> Input:
    return Input(Source.CONSTANT, weight)


def neuron_in(where: Where = Where.SELF, index: int = 0, weight: float = 1.0, **kw) -> Input:
    return Input(Source.NEURON, weight, where=where, index=index, **kw)


def sensor_in(where: Where = Where.SELF, index: int = 0, weight: float = 1.0, **kw) -> Input:
    return Input(Source.SENSOR, weight, where=where, index=index, **kw)


def sums(*inputs: Input) -> Neuron:
    """A neuron of arity len(inputs): abs (1), sum (2) or if (3)."""
    fn = {1: NeuronFn.ABS, 2: NeuronFn.SUM, 3: NeuronFn.IF}[len(inputs)]
    return Neuron(fn, inputs)


def part_node(*connections: Connection, neurons=(), joint=JointType.RIGID, effectors=None,
              limit: int = 1) -> Node:
    if effectors is None:
        effectors = (const(0.0),) * joint.dofs
    return Node(dimensions=BOX, joint=joint, limits=(0.5,) * joint.dofs, recursive_limit=limit,
                neurons=tuple(neurons), effectors=tuple(effectors), connections=connections)


def sensor_slot(part: int, index: int) -> int:
    return FIRST_SENSOR_SLOT + part * SENSORS_PER_PART + index


def wired(genome: Genome):
    body = grow(genome)
    return body, wire(genome, body)


# ---------------------------------------------------------------- neuron copies


def worm() -> Genome:
    """A chain of 3 segments, 2 neurons each, reading themselves, their parent and child."""
    segment = part_node(
        Connection(child=0),
        neurons=(
            sums(neuron_in(Where.SELF, 1, 0.5), neuron_in(Where.PARENT, 1, 2.0)),
            sums(neuron_in(Where.CHILD, 0, 3.0, connection=0), sensor_in(Where.PARENT, 4, 4.0)),
        ),
        joint=JointType.REVOLUTE,
        effectors=(neuron_in(Where.SELF, 0, -1.5),),
        limit=3,
    )
    return Genome(nodes=(segment,))


def test_each_part_instance_gets_its_own_copy_of_its_nodes_neurons():
    body, w = wired(worm())
    assert len(body.parts) == 3 and w.n_parts == 3
    assert w.n_neurons == 6
    np.testing.assert_array_equal(w.neuron_part, [0, 0, 1, 1, 2, 2])
    assert list(w.functions) == [NeuronFn.SUM.code] * 6
    assert w.neuron_slot0 == FIRST_SENSOR_SLOT + 3 * SENSORS_PER_PART
    assert w.n_signals == w.neuron_slot0 + 6
    for p in range(3):
        # Neuron 0 of part p reads neuron 1 of the same part.
        assert w.sources[2 * p, 0] == w.neuron_slot0 + 2 * p + 1
        assert w.weights[2 * p, 0] == 0.5


def test_parent_references_resolve_to_the_parent_instance():
    _, w = wired(worm())
    s0 = w.neuron_slot0
    # Root: no parent, reads nothing.
    assert (w.sources[0, 1], w.weights[0, 1]) == (ZERO_SLOT, 0.0)
    assert (w.sources[1, 1], w.weights[1, 1]) == (ZERO_SLOT, 0.0)
    for p in (1, 2):
        assert (w.sources[2 * p, 1], w.weights[2 * p, 1]) == (s0 + 2 * (p - 1) + 1, 2.0)
        assert (w.sources[2 * p + 1, 1], w.weights[2 * p + 1, 1]) == (sensor_slot(p - 1, 4), 4.0)


def test_child_references_resolve_to_the_child_instance_or_to_zero_if_cut():
    _, w = wired(worm())
    s0 = w.neuron_slot0
    assert (w.sources[1, 0], w.weights[1, 0]) == (s0 + 2, 3.0)  # part 0 reads part 1
    assert (w.sources[3, 0], w.weights[3, 0]) == (s0 + 4, 3.0)  # part 1 reads part 2
    assert (w.sources[5, 0], w.weights[5, 0]) == (ZERO_SLOT, 0.0)  # the chain's end: not grown


def test_child_references_pick_the_instance_of_that_connection():
    # Root with two legs; the first leg has a foot, so the second leg is part 3, not part 2.
    root = part_node(
        Connection(child=1, face=FACES.index("+y")),
        Connection(child=1, face=FACES.index("-y")),
        neurons=(
            sums(neuron_in(Where.CHILD, 0, connection=1), sensor_in(Where.CHILD, 7, connection=0)),
            sums(neuron_in(Where.CHILD, 0, connection=5)),  # no such connection
        ),
    )
    leg = part_node(Connection(child=2, terminal_only=True), neurons=(sums(const(1.0)),),
                    joint=JointType.REVOLUTE)
    foot = part_node()
    genome = Genome(nodes=(root, leg, foot))
    body, w = wired(genome)
    assert [(p.node, p.parent) for p in body.parts] == [(0, -1), (1, 0), (2, 1), (1, 0), (2, 3)]
    # Neurons: root 0, 1; leg (part 1) 2; leg (part 3) 3.
    np.testing.assert_array_equal(w.neuron_part, [0, 0, 1, 3])
    assert w.sources[0, 0] == w.neuron_slot0 + 3
    assert w.sources[0, 1] == sensor_slot(1, 7)
    assert (w.sources[1, 0], w.weights[1, 0]) == (ZERO_SLOT, 0.0)


def test_references_beyond_the_target_parts_counts_read_zero():
    root = part_node(Connection(child=1), neurons=(sums(const(1.0)),))
    child = part_node(neurons=(sums(neuron_in(Where.PARENT, 1), neuron_in(Where.PARENT, 0)),
                               sums(sensor_in(Where.SELF, SENSORS_PER_PART))))
    _, w = wired(Genome(nodes=(root, child)))
    assert (w.sources[1, 0], w.weights[1, 0]) == (ZERO_SLOT, 0.0)  # the parent has one neuron
    assert w.sources[1, 1] == w.neuron_slot0 + 0
    assert (w.sources[2, 0], w.weights[2, 0]) == (ZERO_SLOT, 0.0)  # no sensor 15


def test_constants_point_at_the_one_slot_and_unused_inputs_at_zero():
    root = part_node(neurons=(
        Neuron(NeuronFn.SIN, (const(-2.5),)),
        Neuron(NeuronFn.OSCILLATE_WAVE, (const(0.0), const(7.0))),
        Neuron(NeuronFn.IF, (const(1.0), const(2.0), const(3.0))),
    ))
    _, w = wired(Genome(nodes=(root,)))
    np.testing.assert_array_equal(w.sources, [[ONE_SLOT, ZERO_SLOT, ZERO_SLOT],
                                              [ONE_SLOT, ONE_SLOT, ZERO_SLOT],
                                              [ONE_SLOT, ONE_SLOT, ONE_SLOT]])
    np.testing.assert_array_equal(w.weights, [[-2.5, 0, 0], [0, 7, 0], [1, 2, 3]])
    assert list(w.functions) == [NeuronFn.SIN.code, NeuronFn.OSCILLATE_WAVE.code, NeuronFn.IF.code]
    assert w.functions.dtype == np.int8 and w.sources.dtype == np.int32


# ---------------------------------------------------------------- globals


def test_global_neurons_are_created_once_and_read_specific_instances():
    glob = Input(Source.GLOBAL, 2.0, index=1)
    segment = part_node(Connection(child=1), neurons=(sums(glob),), limit=3)
    root = part_node(Connection(child=1), Connection(child=1, face=1), neurons=(sums(glob),))
    genome = Genome(
        nodes=(root, segment),
        global_neurons=(
            sums(neuron_in(Where.NODE, 0, node=1, instance=4), sensor_in(Where.NODE, 2, node=1, instance=5)),
            sums(neuron_in(Where.NODE, 0, node=1, instance=6), sensor_in(Where.SELF, 2)),
            sums(Input(Source.GLOBAL, 1.0, index=3)),  # no global neuron 3
        ),
    )
    body, w = wired(genome)
    assert len(body.parts) == 7  # root + two chains of 3
    assert w.n_neurons == 7 + 3
    np.testing.assert_array_equal(w.neuron_part, [0, 1, 2, 3, 4, 5, 6, -1, -1, -1])
    s0, g0 = w.neuron_slot0, w.neuron_slot0 + 7
    np.testing.assert_array_equal(w.sources[:7, 0], [g0 + 1] * 7)
    np.testing.assert_array_equal(w.weights[:7, 0], [2.0] * 7)
    # Instance 4 of node 1 is the second chain's second segment: part 5.
    assert [p.node for p in body.parts] == [0, 1, 1, 1, 1, 1, 1]
    assert w.sources[7, 0] == s0 + 5
    assert w.sources[7, 1] == sensor_slot(6, 2)
    assert (w.sources[8, 0], w.weights[8, 0]) == (ZERO_SLOT, 0.0)  # only 6 instances
    assert (w.sources[8, 1], w.weights[8, 1]) == (ZERO_SLOT, 0.0)  # a global has no SELF
    assert (w.sources[9, 0], w.weights[9, 0]) == (ZERO_SLOT, 0.0)


# ---------------------------------------------------------------- effectors


def test_effectors_one_per_dof_in_body_order():
    def tagged(node_index: int, joint: JointType) -> tuple[Input, ...]:
        return tuple(const(10 * node_index + k) for k in range(joint.dofs))

    root = part_node(Connection(child=1), Connection(child=2, face=1), Connection(child=0, face=2),
                     joint=JointType.TWIST, effectors=tagged(0, JointType.TWIST), limit=2)
    universal = part_node(Connection(child=2), joint=JointType.UNIVERSAL,
                          effectors=tagged(1, JointType.UNIVERSAL))
    spherical = part_node(joint=JointType.SPHERICAL, effectors=tagged(2, JointType.SPHERICAL))
    body, w = wired(Genome(nodes=(root, universal, spherical)))
    # Parts: root, U, S(under U), S, root copy (twist), U, S, S.
    assert [p.node for p in body.parts] == [0, 1, 2, 2, 0, 1, 2, 2]
    expected = [10, 11, 20, 21, 22, 20, 21, 22, 0, 10, 11, 20, 21, 22, 20, 21, 22]
    assert body.dofs == len(expected)
    np.testing.assert_array_equal(w.effector_weights, expected)
    np.testing.assert_array_equal(w.effector_sources, [ONE_SLOT] * len(expected))


def test_effectors_resolve_like_the_parts_own_inputs():
    _, w = wired(worm())
    s0 = w.neuron_slot0
    np.testing.assert_array_equal(w.effector_sources, [s0 + 2, s0 + 4])  # parts 1 and 2
    np.testing.assert_array_equal(w.effector_weights, [-1.5, -1.5])


def test_effector_count_must_match_the_joint():
    bad = Node(dimensions=BOX, joint=JointType.REVOLUTE, limits=(0.5,), effectors=())
    genome = Genome(nodes=(part_node(Connection(child=1)), bad))
    with pytest.raises(ValueError, match=r"nodes\[1\]\.effectors"):
        develop(genome)


def test_develop_returns_the_grown_body_and_its_wiring():
    phenotype = develop(worm())
    assert len(phenotype.body.parts) == 3
    assert phenotype.wiring.n_parts == 3
    assert len(phenotype.wiring.effector_sources) == phenotype.body.dofs == 2


# ---------------------------------------------------------------- random genomes


@st.composite
def inputs(draw, n_nodes: int, for_global: bool) -> Input:
    source = draw(st.sampled_from(Source))
    weight = draw(st.floats(bounds.WEIGHT.low, bounds.WEIGHT.high))
    if source is Source.CONSTANT:
        return Input(source, weight)
    if source is Source.GLOBAL:
        return Input(source, weight, index=draw(st.integers(0, 3)))
    index = draw(st.integers(0, SENSORS_PER_PART if source is Source.SENSOR else 4))
    where = Where.NODE if for_global else draw(st.sampled_from([Where.SELF, Where.PARENT, Where.CHILD]))
    if where is Where.NODE:
        return Input(source, weight, where=where, index=index,
                     node=draw(st.integers(0, n_nodes - 1)), instance=draw(st.integers(0, 8)))
    return Input(source, weight, where=where, index=index, connection=draw(st.integers(0, 3)))


@st.composite
def neurons(draw, n_nodes: int, for_global: bool = False) -> Neuron:
    fn = draw(st.sampled_from(NeuronFn))
    return Neuron(fn, tuple(draw(inputs(n_nodes, for_global)) for _ in range(fn.arity)))


@st.composite
def genomes(draw) -> Genome:
    n_nodes = draw(st.integers(1, 5))
    nodes = []
    for _ in range(n_nodes):
        joint = draw(st.sampled_from(JointType))
        connections = draw(st.lists(st.builds(
            Connection,
            child=st.integers(0, n_nodes - 1),
            face=st.integers(0, len(FACES) - 1),
            position=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
            orientation=st.tuples(*[st.floats(-3.14, 3.14)] * 3),
            scale=st.floats(bounds.SCALE.low, bounds.SCALE.high),
            reflection=st.booleans(),
            terminal_only=st.booleans(),
        ), max_size=4))
        nodes.append(Node(
            dimensions=draw(st.tuples(*[st.floats(bounds.DIMENSION.low, bounds.DIMENSION.high)] * 3)),
            joint=joint,
            limits=(0.5,) * joint.dofs,
            recursive_limit=draw(st.integers(1, 4)),
            neurons=tuple(draw(st.lists(neurons(n_nodes), max_size=3))),
            effectors=tuple(draw(inputs(n_nodes, False)) for _ in range(joint.dofs)),
            connections=tuple(connections),
        ))
    return Genome(nodes=tuple(nodes),
                  global_neurons=tuple(draw(st.lists(neurons(n_nodes, True), max_size=3))))


def path_counts(body, index: int) -> dict[int, int]:
    counts: dict[int, int] = {}
    while index >= 0:
        part = body.parts[index]
        counts[part.node] = counts.get(part.node, 0) + 1
        index = part.parent
    return counts


def accumulated_scale(genome: Genome, body, index: int) -> float:
    """The product of the connection scales from the root down to part `index`, multiplied in
    development's order (root first), so that sizes at the bound round alike."""
    scales = []
    while body.parts[index].parent >= 0:
        part = body.parts[index]
        scales.append(genome.nodes[body.parts[part.parent].node].connections[part.connection].scale)
        index = part.parent
    scale = 1.0
    for s in reversed(scales):
        scale *= s
    return scale


def check_development(genome: Genome) -> None:
    """Recursive limits and the part bound hold, nothing allowed is missing (nor smaller than the
    smallest part size in every edge), slots are in range."""
    phenotype = develop(genome)
    body, w = phenotype.body, phenotype.wiring
    assert 1 <= len(body.parts) <= bounds.MAX_PARTS
    grown = {(p.parent, p.connection) for p in body.parts}
    for i, part in enumerate(body.parts):
        counts = path_counts(body, i)
        assert all(n <= genome.nodes[node].recursive_limit for node, n in counts.items())
        if body.over_limit:
            continue
        # Nothing missing: every connection the rules allow was grown.
        node = genome.nodes[part.node]
        at_end = counts[part.node] == node.recursive_limit
        for c_index, c in enumerate(node.connections):
            child = genome.nodes[c.child]
            big_enough = max(child.dimensions) * (accumulated_scale(genome, body, i) * c.scale) >= bounds.PART_SIZE.low
            allowed = (at_end or not c.terminal_only) and counts.get(c.child, 0) < child.recursive_limit and big_enough
            assert ((i, c_index) in grown) == allowed
    assert w.sources.shape == (w.n_neurons, 3) == w.weights.shape
    assert np.all((w.sources >= 0) & (w.sources < w.n_signals))
    assert np.all((w.effector_sources >= 0) & (w.effector_sources < w.n_signals))
    assert len(w.effector_sources) == body.dofs
    assert np.all(w.weights[w.sources == ZERO_SLOT] == 0)
    for part in body.parts:
        assert np.linalg.det(part.rotation) == pytest.approx(1.0)


@settings(max_examples=50, deadline=None)
@given(genomes())
def test_drawn_genomes_develop_within_limits_and_wire_in_range(genome):
    # This strategy also draws references the validator would reject (indices out of range).
    check_development(genome)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_genomes_develop_within_limits_and_wire_in_range(seed):
    check_development(random_genome(np.random.default_rng(seed)))
