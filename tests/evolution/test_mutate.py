"""Mutation (§7.1): always valid, deterministic, size-scaled, bounded, repairs what it breaks."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.evolution.mutate import MutationConfig, mutate, mutate_counted, remove_connection, repair
from bestiary.evolution.prune import prune
from bestiary.genome import bounds
from bestiary.genome.model import Connection, Genome, Input, Neuron, NeuronFn, Node, Source, Where
from bestiary.genome.random import RandomSize, random_genome
from bestiary.genome.validate import input_problems, validate

SIZE = RandomSize(nodes=(1, 6), connections=(0, 3), neurons=(0, 4), global_neurons=(0, 3))
ALWAYS = 1e4  # a rate at which every frequency-10 mutation happens (p = 1) in these genomes
FREQUENCIES = [f.name for f in fields(MutationConfig) if f.name not in
               ("change", "terms", "negation", "floor", "mating_scale", "size")]


def rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def only(*names: str, **kw) -> MutationConfig:
    """A config in which only the named frequencies are non-zero (use with ALWAYS)."""
    values = {name: (10.0 if name in names else 0.0) for name in FREQUENCIES}
    return MutationConfig(**values, **kw)


def morphology(g: Genome) -> tuple:
    return tuple((n.dimensions, n.joint, n.limits, n.recursive_limit, n.connections) for n in g.nodes)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.5, 1.0, 4.0]))
def test_mutate_gives_valid_genomes_deterministically(seed, rate):
    g = random_genome(rng(seed), SIZE)
    child = mutate(g, rng(seed + 1), rate=rate)
    assert validate(child) == []
    assert child == mutate(g, rng(seed + 1), rate=rate)
    assert prune(child) == child  # garbage collected


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_mutation_chains_stay_valid(seed):
    r = rng(seed)
    g = random_genome(r, SIZE)
    for _ in range(15):
        g = mutate(g, r)
        assert validate(g) == []


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_extreme_mutation_clamps_to_bounds(seed):
    # every parameter mutates (p = 1), with huge steps: still valid, so every bound held
    config = MutationConfig(**{name: 10.0 for name in FREQUENCIES}, change=10.0, floor=1.0, negation=0.5)
    g = random_genome(rng(seed), SIZE)
    child = mutate(g, rng(seed), config, rate=100.0)
    assert validate(child) == []


@pytest.mark.parametrize("nodes", [(1, 2), (10, 16)])
def test_about_one_mutation_per_graph_whatever_its_size(nodes):
    size = replace(SIZE, nodes=nodes)
    counts, changed = [], 0
    for seed in range(150):
        g = prune(random_genome(rng(seed), size))
        child, count = mutate_counted(g, rng(10_000 + seed))
        counts.append(count)
        changed += child != g
    # at least one on average; scaled by size: unscaled, big genomes would get dozens
    assert 1.0 <= np.mean(counts) <= 8.0
    assert changed >= 0.7 * len(counts)


def test_mating_rate_mutates_less():
    g = [prune(random_genome(rng(seed), SIZE)) for seed in range(100)]
    full = np.mean([mutate_counted(x, rng(s))[1] for s, x in enumerate(g)])
    scale = MutationConfig().mating_scale
    reduced = np.mean([mutate_counted(x, rng(s), rate=scale)[1] for s, x in enumerate(g)])
    assert reduced < full


def test_no_frequencies_only_garbage_collects():
    # With every frequency 0 the morphology is untouched: the added random node is collected.
    for seed in range(40):
        g = random_genome(rng(seed), SIZE)
        child, count = mutate_counted(g, rng(seed), only())
        assert count == 0
        assert morphology(child) == morphology(prune(g))


def test_joint_type_change_resizes_limits_and_effectors():
    for seed in range(40):
        g = prune(random_genome(rng(seed), SIZE))
        child = mutate(g, rng(seed), only("joint"), ALWAYS)
        assert validate(child) == []
        assert len(child.nodes) == len(g.nodes)
        for old, new in zip(g.nodes, child.nodes):
            assert new.joint is not old.joint
            assert len(new.limits) == len(new.effectors) == new.joint.dofs
            kept = min(old.joint.dofs, new.joint.dofs)
            assert new.limits[:kept] == old.limits[:kept]
            assert new.dimensions == old.dimensions and new.connections == old.connections


def test_recursive_limit_steps_by_one():
    for seed in range(20):
        g = prune(random_genome(rng(seed), SIZE))
        child = mutate(g, rng(seed), only("recursive_limit"), ALWAYS)
        for old, new in zip(g.nodes, child.nodes):
            assert abs(new.recursive_limit - old.recursive_limit) == 1
            assert bounds.RECURSIVE_LIMIT.contains(new.recursive_limit)


def test_scalar_changes_are_relative_gaussian_like_and_clamped():
    config = only("dimensions", negation=0.0)
    floor = config.floor * (bounds.DIMENSION.high - bounds.DIMENSION.low)
    relative = []
    for seed in range(60):
        g = prune(random_genome(rng(seed), SIZE))
        child = mutate(g, rng(seed), config, ALWAYS)
        for old, new in zip(g.nodes, child.nodes):
            for a, b in zip(old.dimensions, new.dimensions):
                assert bounds.DIMENSION.contains(b)
                if bounds.DIMENSION.low < b < bounds.DIMENSION.high:  # not clamped
                    relative.append(abs(b - a) / max(a, floor))
    relative = np.array(relative)
    # |g| <= terms * sqrt(3 / terms) = 3 for 3 terms
    assert relative.max() <= config.change * 3.0 + 1e-12
    # small adjustments are more likely than drastic ones
    assert np.mean(relative < config.change) > 0.6
    assert np.mean(relative > 0) > 0.95


def test_negation_where_legal():
    config = only("orientation", negation=1.0)
    g = prune(random_genome(rng(3), replace(SIZE, nodes=(4, 6), connections=(2, 3))))
    child = mutate(g, rng(3), config, ALWAYS)
    for old, new in zip(g.nodes, child.nodes):
        for c, d in zip(old.connections, new.connections):
            assert d.orientation == tuple(-x for x in c.orientation)


def test_child_pointers_move():
    g = prune(random_genome(rng(5), replace(SIZE, nodes=(4, 6), connections=(2, 3))))
    child = mutate(g, rng(5), only("child"), ALWAYS)
    assert validate(child) == []
    assert morphology(child) != morphology(g)


def test_config_validation_names_the_field():
    with pytest.raises(ValueError, match="weight"):
        MutationConfig(weight=-1.0)
    with pytest.raises(ValueError, match="negation"):
        MutationConfig(negation=1.5)
    with pytest.raises(ValueError, match="terms"):
        MutationConfig(terms=0)
    with pytest.raises(ValueError, match="mating_scale"):
        MutationConfig(mating_scale=math.nan)
    with pytest.raises(ValueError, match="rate"):
        mutate(random_genome(rng(0)), rng(0), rate=-1.0)


def test_default_frequencies_give_each_element_kind_at_least_one():
    c = MutationConfig()
    node = 3 * c.dimensions + c.joint + c.recursive_limit + c.add_connection
    connection = (c.face + 2 * c.position + 3 * c.orientation + c.scale + c.reflection + c.terminal_only
                  + c.child + c.remove_connection)
    effector = c.weight + c.source
    assert min(node, connection, effector) >= 1.0


# --- removing connections ---


def child_in(connection: int, source: Source = Source.NEURON, index: int = 0, weight: float = 1.0) -> Input:
    return Input(source, weight, where=Where.CHILD, connection=connection, index=index)


def three_children() -> Genome:
    # The root reads its children through connections 0, 1 and 2 (to nodes 1, 2, 3).
    def leaf(d: float, fn: NeuronFn) -> Node:
        return Node((d, d, d), neurons=(Neuron(fn, (Input(Source.SENSOR, 1.0, index=3),)),))

    root = Node(
        (0.5, 0.5, 0.5),
        neurons=(Neuron(NeuronFn.IF, (child_in(0, weight=0.5), child_in(1, weight=0.6),
                                      child_in(2, Source.SENSOR, index=4, weight=0.7))),),
        connections=(Connection(child=1), Connection(child=2, face=1), Connection(child=3, face=2)),
    )
    return Genome(nodes=(root, leaf(0.1, NeuronFn.ABS), leaf(0.2, NeuronFn.SIN), leaf(0.3, NeuronFn.COS)))


@pytest.mark.parametrize("seed", range(10))
def test_remove_connection_repairs_and_renumbers_references(seed):
    g = three_children()
    assert validate(g) == []
    out = remove_connection(g, 0, 1, rng(seed))
    assert validate(out) == []
    root = out.nodes[0]
    assert [c.child for c in root.connections] == [1, 3]
    first, redrawn, third = root.neurons[0].inputs
    assert first == child_in(0, weight=0.5)  # unchanged, still node 1
    assert third == child_in(1, Source.SENSOR, index=4, weight=0.7)  # renumbered, still node 3
    assert redrawn.weight == 0.6  # re-drawn, weight kept
    assert redrawn != child_in(1, weight=0.6)  # not silently pointing at node 3 instead


def test_remove_connection_rejects_bad_index():
    with pytest.raises(ValueError, match="connection_index"):
        remove_connection(three_children(), 0, 3, rng(0))


def test_removing_every_connection_leaves_a_valid_root():
    child = mutate(three_children(), rng(1), only("remove_connection"), ALWAYS)
    assert validate(child) == []
    assert len(child.nodes) == 1 and child.nodes[0].connections == ()
    assert child.nodes[0].dimensions == (0.5, 0.5, 0.5)


def test_repair_redraws_only_broken_inputs():
    g = three_children()
    root = g.nodes[0]
    inputs = root.neurons[0].inputs
    neuron = Neuron(NeuronFn.IF, (replace(inputs[0], index=5),) + inputs[1:])  # node 1 has 1 neuron
    g = replace(g, nodes=(replace(root, neurons=(neuron,)),) + g.nodes[1:])
    assert any(e.startswith("nodes[0].neurons[0].inputs[0].index") for e in validate(g))
    fixed = repair(g, rng(0))
    assert validate(fixed) == []
    assert fixed.nodes[0].neurons[0].inputs[1:] == g.nodes[0].neurons[0].inputs[1:]
    assert fixed.nodes[0].neurons[0].inputs[0].weight == 0.5


def test_repair_leaves_problems_outside_inputs_alone():
    g = three_children()
    bad_scale = replace(g, nodes=(replace(g.nodes[0], connections=(
        replace(g.nodes[0].connections[0], scale=7.5),) + g.nodes[0].connections[1:]),) + g.nodes[1:])
    assert validate(bad_scale) != []
    assert repair(bad_scale, rng(0)) is bad_scale


def inputs_of(g: Genome) -> dict[tuple, tuple[Input, int | None]]:
    """Every input of g by position (node, neuron or "e" for effectors, input), with the index
    of its node (None for global neurons)."""
    found: dict[tuple, tuple[Input, int | None]] = {}
    for i, node in enumerate(g.nodes):
        for j, neuron in enumerate(node.neurons):
            found.update({(i, j, k): (inp, i) for k, inp in enumerate(neuron.inputs)})
        found.update({(i, "e", k): (inp, i) for k, inp in enumerate(node.effectors)})
    for j, neuron in enumerate(g.global_neurons):
        found.update({(None, j, k): (inp, None) for k, inp in enumerate(neuron.inputs)})
    return found


def break_topology(g: Genome) -> Genome:
    """g with its topology cut under its inputs: the root loses its last connection, the last
    node its last neuron and the genome its last global neuron; no input is adjusted."""
    nodes = list(g.nodes)
    nodes[0] = replace(nodes[0], connections=nodes[0].connections[:-1])
    nodes[-1] = replace(nodes[-1], neurons=nodes[-1].neurons[:-1])
    return Genome(nodes=tuple(nodes), global_neurons=g.global_neurons[:-1])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_repair_fixes_exactly_the_broken_inputs(seed):
    g = break_topology(random_genome(rng(seed), SIZE))
    before = inputs_of(g)
    n_global = len(g.global_neurons)
    broken = {pos for pos, (inp, i) in before.items() if input_problems(inp, g.nodes, i, n_global)}
    fixed = repair(g, rng(seed))
    assert validate(fixed) == []
    after = inputs_of(fixed)
    assert after.keys() == before.keys()
    changed = {pos for pos in before if after[pos][0] != before[pos][0]}
    assert changed == broken  # a re-drawn input is valid, so it always differs from the broken one
    for pos in broken:
        assert after[pos][0].weight == before[pos][0].weight  # random genomes have legal weights
    if not broken:
        assert fixed is g
    # everything but the re-drawn inputs is untouched
    def strip(genome: Genome) -> Genome:
        return Genome(nodes=tuple(replace(n, neurons=tuple(Neuron(x.function, ()) for x in n.neurons),
                                          effectors=()) for n in genome.nodes),
                      global_neurons=tuple(Neuron(x.function, ()) for x in genome.global_neurons))
    assert strip(fixed) == strip(g)


def test_break_topology_breaks_inputs_of_every_kind():
    # the property above is not vacuous: across a few seeds, it sees broken node neuron,
    # effector and global neuron inputs
    kinds = set()
    for seed in range(40):
        g = break_topology(random_genome(rng(seed), SIZE))
        for pos, (inp, i) in inputs_of(g).items():
            if input_problems(inp, g.nodes, i, len(g.global_neurons)):
                kinds.add("global" if pos[0] is None else "effector" if pos[1] == "e" else "neuron")
    assert kinds == {"global", "effector", "neuron"}
