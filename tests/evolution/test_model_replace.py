"""`model.replace`, the genetic operators' cheap `dataclasses.replace`, builds what it builds."""

import dataclasses

import numpy as np
import pytest

from bestiary.genome.model import Connection, Genome, Input, Neuron, Node, Source, replace
from bestiary.genome.random import RandomSize, random_genome

CLASSES = (Input, Neuron, Connection, Node, Genome)


@pytest.mark.parametrize("cls", CLASSES)
def test_the_model_classes_have_nothing_that_a_copy_of_their_fields_would_skip(cls):
    assert not hasattr(cls, "__post_init__")
    assert not hasattr(cls, "__slots__")
    assert all(f.init for f in dataclasses.fields(cls))
    assert cls.__dataclass_params__.frozen


def test_replace_equals_dataclasses_replace_on_every_element_of_random_genomes():
    size = RandomSize(nodes=(1, 6), connections=(0, 3), neurons=(0, 4), global_neurons=(0, 3))
    for seed in range(20):
        genome = random_genome(np.random.default_rng(seed), size)
        elements = [genome, *genome.nodes, *genome.global_neurons]
        for node in genome.nodes:
            elements += [*node.connections, *node.effectors, *node.neurons]
            elements += [inp for neuron in node.neurons for inp in neuron.inputs]
        for element in elements:
            for f in dataclasses.fields(element):
                other = getattr(elements[(seed * 7) % len(elements)], f.name, getattr(element, f.name))
                changes = {f.name: other}
                ours, theirs = replace(element, **changes), dataclasses.replace(element, **changes)
                assert type(ours) is type(theirs)
                assert ours == theirs and hash(ours) == hash(theirs) and vars(ours) == vars(theirs)
                assert list(vars(ours)) == [g.name for g in dataclasses.fields(element)]


def test_replace_leaves_the_original_alone_and_refuses_unknown_fields():
    inp = Input(Source.SENSOR, weight=0.5, index=3)
    assert replace(inp, weight=-1.0) == Input(Source.SENSOR, weight=-1.0, index=3)
    assert inp.weight == 0.5
    with pytest.raises(TypeError, match="'wieght'"):
        replace(inp, wieght=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        replace(inp, weight=2.0).weight = 3.0  # type: ignore[misc]
