"""Random genomes and building blocks: always valid, deterministic, and shaped to move."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary import checks
from bestiary.genome import bounds
from bestiary.genome.model import Genome, JointType, Source, Where
from bestiary.genome.random import (
    WEIGHT_DRAW,
    RandomSize,
    random_connection,
    random_effectors,
    random_genome,
    random_input,
    random_limits,
    random_neuron,
    random_node,
)
from bestiary.genome.validate import validate


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def genomes(n: int, size: RandomSize = RandomSize()) -> list[Genome]:
    return [random_genome(rng(seed), size) for seed in range(n)]


@st.composite
def sizes(draw: st.DrawFn) -> RandomSize:
    def span(low: int, high: int) -> tuple[int, int]:
        a, b = draw(st.integers(low, high)), draw(st.integers(low, high))
        return (min(a, b), max(a, b))

    return RandomSize(nodes=span(1, bounds.MAX_NODES), connections=span(0, bounds.MAX_CONNECTIONS),
                      neurons=span(0, bounds.MAX_NEURONS), global_neurons=span(0, bounds.MAX_GLOBAL_NEURONS),
                      recursive_limit=span(1, 6))


@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=0, max_value=2**63 - 1))
def test_random_genomes_are_valid(seed: int) -> None:
    assert validate(random_genome(rng(seed))) == []


@settings(max_examples=50, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1), sizes())
def test_random_genomes_of_any_size_are_valid_and_within_size(seed: int, size: RandomSize) -> None:
    g = random_genome(rng(seed), size)
    assert validate(g) == []
    assert size.nodes[0] <= len(g.nodes) <= size.nodes[1]
    assert size.global_neurons[0] <= len(g.global_neurons) <= size.global_neurons[1]
    for i, node in enumerate(g.nodes):
        assert size.neurons[0] <= len(node.neurons) <= size.neurons[1]
        low = max(size.connections[0], min(1, size.connections[1])) if i == 0 else size.connections[0]
        assert low <= len(node.connections) <= size.connections[1]
        assert size.recursive_limit[0] <= node.recursive_limit <= size.recursive_limit[1]


def test_deterministic_for_a_seed() -> None:
    assert random_genome(rng(7)) == random_genome(rng(7))
    size = RandomSize(nodes=(3, 6), global_neurons=(1, 3))
    assert random_genome(rng(7), size) == random_genome(rng(7), size)


def test_different_seeds_give_different_genomes() -> None:
    assert len(set(genomes(30))) == 30


def test_root_always_grows_a_child() -> None:
    """The root's first connection grows a part: not terminal-only, to another node if any,
    else to itself with a recursive limit that lets it recurse."""
    gs = genomes(100)
    assert {len(g.nodes) for g in gs} == {1, 2, 3, 4}
    for g in gs:
        first = g.root.connections[0]
        assert not first.terminal_only
        if len(g.nodes) > 1:
            assert first.child != 0
        else:
            assert first.child == 0 and g.root.recursive_limit >= 2


def test_every_joint_type_occurs() -> None:
    joints = Counter(node.joint for g in genomes(100) for node in g.nodes)
    assert set(joints) == set(JointType)


def test_effectors_mostly_read_signals() -> None:
    effectors = [e for g in genomes(200) for node in g.nodes for e in node.effectors]
    sources = Counter(e.source for e in effectors)
    assert len(effectors) > 200
    assert (sources[Source.NEURON] + sources[Source.SENSOR]) / len(effectors) > 0.8
    assert sources[Source.NEURON] / len(effectors) > 0.3


def test_weights_are_moderate() -> None:
    weights = [i.weight for g in genomes(50) for node in g.nodes for n in node.neurons for i in n.inputs]
    weights += [e.weight for g in genomes(50) for node in g.nodes for e in node.effectors]
    assert all(WEIGHT_DRAW.contains(w) for w in weights)
    assert min(weights) < -1.5 and max(weights) > 1.5


def test_all_input_kinds_are_drawn() -> None:
    size = RandomSize(nodes=(3, 5), connections=(1, 3), neurons=(1, 3), global_neurons=(1, 2))
    kinds = Counter()
    for g in genomes(60, size):
        for node in g.nodes:
            kinds.update((i.source, i.where) for n in node.neurons for i in n.inputs)
        kinds.update(("global neuron", i.source, i.where) for n in g.global_neurons for i in n.inputs)
    for source in (Source.SENSOR, Source.NEURON):
        for where in (Where.SELF, Where.PARENT, Where.CHILD):
            assert kinds[(source, where)] > 0, (source, where)
        assert kinds[("global neuron", source, Where.NODE)] > 0
    assert kinds[(Source.CONSTANT, Where.SELF)] > 0 and kinds[(Source.GLOBAL, Where.SELF)] > 0
    assert kinds[("global neuron", Source.GLOBAL, Where.SELF)] > 0


# --- RandomSize ---


@pytest.mark.parametrize(("field", "value", "fragment"), [
    ("nodes", (0, 3), "1 <= min"),
    ("nodes", (3, 2), "min <= max"),
    ("connections", (0, bounds.MAX_CONNECTIONS + 1), str(bounds.MAX_CONNECTIONS)),
    ("neurons", (-1, 2), "0 <= min"),
    ("global_neurons", (0, 9), str(bounds.MAX_GLOBAL_NEURONS)),
    ("recursive_limit", (0, 2), "1 <= min"),
    ("neurons", (0.0, 2), "integers"),
    ("neurons", 3, "(min, max)"),
])
def test_random_size_rejects_bad_ranges(field: str, value: object, fragment: str) -> None:
    with pytest.raises(checks.Invalid) as raised:
        RandomSize(**{field: value})
    [(name, message)] = raised.value.problems
    assert name == field and fragment in message


# --- building blocks reused by mutation ---


def test_random_node_is_valid_wherever_it_is_added() -> None:
    for seed in range(40):
        g = random_genome(rng(seed))
        node = random_node(rng(seed + 1000), len(g.nodes) + 1, n_global=len(g.global_neurons))
        assert all(0 <= c.child <= len(g.nodes) for c in node.connections)
        grown = replace(g, nodes=g.nodes + (node,))
        assert validate(grown) == [], seed


def test_random_connection_points_into_the_graph() -> None:
    r = rng(0)
    children = {random_connection(r, 3).child for _ in range(100)}
    assert children == {0, 1, 2}


def test_random_neurons_and_inputs_are_valid_in_context() -> None:
    size = RandomSize(nodes=(1, 5), neurons=(0, 2))
    for seed in range(40):
        g = random_genome(rng(seed), size)
        r = rng(seed + 1)
        n_global = len(g.global_neurons)
        for i, node in enumerate(g.nodes):
            extra = random_neuron(r, g.nodes, i, n_global)
            g = replace(g, nodes=g.nodes[:i] + (replace(node, neurons=node.neurons + (extra,)),) + g.nodes[i + 1:])
            assert validate(g) == [], (seed, i)
        g = replace(g, global_neurons=g.global_neurons + (random_neuron(r, g.nodes, None, n_global),))
        assert validate(g) == [], seed
        inputs = [random_input(r, g.nodes, i, len(g.global_neurons)) for i in range(len(g.nodes))]
        effectors = tuple(inputs[:1])
        node = replace(g.nodes[0], joint=JointType.TWIST, limits=(1.0,), effectors=effectors)
        assert validate(replace(g, nodes=(node,) + g.nodes[1:])) == [], seed


def test_random_effectors_follow_a_new_joint() -> None:
    for seed in range(30):
        g = random_genome(rng(seed))
        r = rng(seed + 7)
        for i, node in enumerate(g.nodes):
            joint = list(JointType)[int(r.integers(len(JointType)))]
            new = replace(node, joint=joint, limits=random_limits(r, joint),
                          effectors=random_effectors(r, g.nodes, i, len(g.global_neurons), joint))
            assert len(new.effectors) == joint.dofs
            assert validate(replace(g, nodes=g.nodes[:i] + (new,) + g.nodes[i + 1:])) == [], (seed, i)
