"""validate(): every kind of semantic error is found and names its field path."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from bestiary.genome import bounds
from bestiary.genome.model import (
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
from bestiary.genome.validate import GenomeError, check, input_fields, input_problems, validate

C = Source.CONSTANT


def base() -> Genome:
    """A valid genome using every kind of reference: 3 nodes, a self-loop, child, parent and
    global references, and global neurons reading node instances."""
    root = Node(
        dimensions=(0.4, 0.2, 0.1),
        neurons=(
            Neuron(NeuronFn.OSCILLATE_WAVE, (Input(C, 1.5), Input(Source.SENSOR, 0.5, index=3))),
            Neuron(NeuronFn.IF, (
                Input(Source.SENSOR, where=Where.CHILD, connection=1, index=8),  # node 2 has no neurons
                Input(Source.NEURON, where=Where.CHILD, connection=0, index=0),
                Input(Source.GLOBAL, index=1),
            )),
        ),
        connections=(Connection(child=1, face=2, scale=0.8), Connection(child=2, reflection=True)),
    )
    leg = Node(
        dimensions=(0.3, 0.1, 0.1), joint=JointType.REVOLUTE, limits=(0.8,), recursive_limit=3,
        neurons=(Neuron(NeuronFn.SUM, (Input(Source.NEURON, where=Where.PARENT, index=1),
                                       Input(Source.NEURON, where=Where.CHILD, connection=0, index=0))),),
        effectors=(Input(Source.NEURON, index=0),),
        connections=(Connection(child=1, face=0, position=(0.5, -0.5), terminal_only=True),),
    )
    foot = Node(
        dimensions=(0.1, 0.1, 0.05), joint=JointType.UNIVERSAL, limits=(0.5, 0.5),
        effectors=(Input(Source.GLOBAL, -1.0, index=0), Input(Source.SENSOR, where=Where.PARENT, index=4)),
        connections=(Connection(child=1, face=1, orientation=(0.1, 0.2, 0.3), scale=1.2),),
    )
    globals_ = (
        Neuron(NeuronFn.SUM, (Input(Source.SENSOR, where=Where.NODE, node=1, instance=2, index=5),
                              Input(Source.NEURON, where=Where.NODE, node=0, instance=0, index=1))),
        Neuron(NeuronFn.ABS, (Input(Source.GLOBAL, index=0),)),
    )
    return Genome(nodes=(root, leg, foot), global_neurons=globals_)


def set_node(g: Genome, i: int, **changes: object) -> Genome:
    nodes = list(g.nodes)
    nodes[i] = replace(nodes[i], **changes)
    return replace(g, nodes=tuple(nodes))


def set_connection(g: Genome, i: int, k: int, **changes: object) -> Genome:
    connections = list(g.nodes[i].connections)
    connections[k] = replace(connections[k], **changes)
    return set_node(g, i, connections=tuple(connections))


def set_input(g: Genome, i: int | None, n: int, k: int, inp: Input) -> Genome:
    """Replace input k of neuron n of node i (i None: of global neuron n)."""
    neurons = list(g.global_neurons if i is None else g.nodes[i].neurons)
    inputs = list(neurons[n].inputs)
    inputs[k] = inp
    neurons[n] = replace(neurons[n], inputs=tuple(inputs))
    if i is None:
        return replace(g, global_neurons=tuple(neurons))
    return set_node(g, i, neurons=tuple(neurons))


def set_effector(g: Genome, i: int, k: int, inp: Input) -> Genome:
    effectors = list(g.nodes[i].effectors)
    effectors[k] = inp
    return set_node(g, i, effectors=tuple(effectors))


def only_error(g: Genome, path: str, *fragments: str) -> str:
    """Assert that g has exactly one error, at `path`, containing every fragment."""
    errors = validate(g)
    assert len(errors) == 1, errors
    assert errors[0].startswith(path + ": "), errors
    for fragment in fragments:
        assert fragment in errors[0], errors
    return errors[0]


def test_base_genome_is_valid() -> None:
    assert validate(base()) == []
    assert check(base()) == base()


# --- sizes ---


def test_no_nodes() -> None:
    only_error(Genome(nodes=()), "nodes", "at least 1")


def test_too_many_nodes() -> None:
    node = Node(dimensions=(0.1, 0.1, 0.1))
    only_error(Genome(nodes=(node,) * (bounds.MAX_NODES + 1)), "nodes", str(bounds.MAX_NODES + 1), "MAX_NODES")


def test_too_many_neurons_connections_and_globals() -> None:
    neuron = Neuron(NeuronFn.ABS, (Input(C),))
    g = set_node(base(), 2, neurons=(neuron,) * (bounds.MAX_NEURONS + 1))
    only_error(g, "nodes[2].neurons", "MAX_NEURONS")
    g = set_node(base(), 2, connections=(Connection(child=0),) * (bounds.MAX_CONNECTIONS + 1))
    only_error(g, "nodes[2].connections", "MAX_CONNECTIONS")
    g = replace(base(), global_neurons=(neuron,) * (bounds.MAX_GLOBAL_NEURONS + 1))
    only_error(g, "global_neurons", "MAX_GLOBAL_NEURONS")


def test_wrong_number_of_limits() -> None:
    only_error(set_node(base(), 1, limits=(0.8, 0.8)), "nodes[1].limits", "revolute", "1 limit", "got 2")


def test_wrong_number_of_effectors() -> None:
    only_error(set_node(base(), 2, effectors=(Input(C),)), "nodes[2].effectors", "universal", "2 effector", "got 1")
    only_error(set_node(base(), 0, effectors=(Input(C),)), "nodes[0].effectors", "rigid", "got 1")


def test_wrong_arity() -> None:
    g = set_node(base(), 1, neurons=(Neuron(NeuronFn.SUM, (Input(C),) * 3),))
    only_error(g, "nodes[1].neurons[0].inputs", "sum takes 2 inputs, got 3")
    g = replace(base(), global_neurons=(base().global_neurons[0], Neuron(NeuronFn.ABS, ())))
    only_error(g, "global_neurons[1].inputs", "abs takes 1 input, got 0")


# --- node and connection values ---


@pytest.mark.parametrize(("dimensions", "path", "fragment"), [
    ((0.4, 0.2), "nodes[0].dimensions", "expected 3 values, got 2"),
    ((0.4, 0.2, 1.5), "nodes[0].dimensions[2]", "1.5 is outside [0.05, 1]"),
    ((0.4, math.nan, 0.1), "nodes[0].dimensions[1]", "not a finite number"),
    ((0.4, "0.2", 0.1), "nodes[0].dimensions[1]", "not a number"),
    ((True, 0.2, 0.1), "nodes[0].dimensions[0]", "not a number"),
    ([0.4, 0.2, 0.1], "nodes[0].dimensions", "expected a tuple"),
])
def test_bad_dimensions(dimensions: object, path: str, fragment: str) -> None:
    only_error(set_node(base(), 0, dimensions=dimensions), path, fragment)


def test_limit_out_of_range() -> None:
    only_error(set_node(base(), 2, limits=(0.5, 4.0)), "nodes[2].limits[1]", "4.0 is outside", str(bounds.JOINT_LIMIT))


@pytest.mark.parametrize(("value", "fragment"), [
    (0, "outside [1, 6]"), (7, "outside [1, 6]"), (2.0, "not an integer"), (True, "not an integer"),
])
def test_bad_recursive_limit(value: object, fragment: str) -> None:
    only_error(set_node(base(), 1, recursive_limit=value), "nodes[1].recursive_limit", fragment)


def test_joint_must_be_an_enum_member() -> None:
    only_error(set_node(base(), 0, joint="rigid"), "nodes[0].joint", "'rigid'", "JointType", "spherical")


def test_connection_scale_out_of_range() -> None:
    only_error(set_connection(base(), 2, 0, scale=7.5), "nodes[2].connections[0].scale", "7.5 is outside [0.2, 5]")


@pytest.mark.parametrize(("changes", "path", "fragment"), [
    ({"child": 3}, "nodes[2].connections[0].child", "3 is outside [0, 2]"),
    ({"child": -1}, "nodes[2].connections[0].child", "-1 is outside"),
    ({"child": 1.0}, "nodes[2].connections[0].child", "not an integer"),
    ({"face": 6}, "nodes[2].connections[0].face", "6 is outside [0, 5]"),
    ({"position": (0.0,)}, "nodes[2].connections[0].position", "expected 2 values"),
    ({"position": (0.0, -1.5)}, "nodes[2].connections[0].position[1]", "-1.5 is outside [-1, 1]"),
    ({"orientation": (0.0, 0.0, 4.0)}, "nodes[2].connections[0].orientation[2]", "4.0 is outside"),
    ({"orientation": (0.0, 0.0, math.inf)}, "nodes[2].connections[0].orientation[2]", "not a finite"),
    ({"reflection": 1}, "nodes[2].connections[0].reflection", "not a boolean"),
    ({"terminal_only": None}, "nodes[2].connections[0].terminal_only", "not a boolean"),
])
def test_bad_connection(changes: dict, path: str, fragment: str) -> None:  # type: ignore[type-arg]
    only_error(set_connection(base(), 2, 0, **changes), path, fragment)


def test_connections_may_loop_cycle_and_repeat() -> None:
    g = set_node(base(), 0, connections=(Connection(child=0), Connection(child=1), Connection(child=1)))
    assert validate(g) == []


# --- inputs of node neurons and effectors ---


def test_weight_out_of_range() -> None:
    only_error(set_input(base(), 0, 0, 0, Input(C, 12.0)), "nodes[0].neurons[0].inputs[0].weight", "12.0 is outside [-10, 10]")


def test_where_node_not_allowed_in_a_node() -> None:
    inp = Input(Source.SENSOR, where=Where.NODE, node=0, index=1)
    only_error(set_input(base(), 0, 0, 1, inp), "nodes[0].neurons[0].inputs[1].where", "only for global neurons")


def test_sensor_index_out_of_range() -> None:
    inp = Input(Source.SENSOR, index=SENSORS_PER_PART)
    only_error(set_input(base(), 0, 0, 1, inp), "nodes[0].neurons[0].inputs[1].index", "15 is outside [0, 14]")


def test_dangling_self_neuron() -> None:
    only_error(set_effector(base(), 1, 0, Input(Source.NEURON, index=1)), "nodes[1].effectors[0].index",
               "1 is outside [0, 0]", "this node has 1 neuron")
    only_error(set_effector(base(), 2, 0, Input(Source.NEURON, index=0)), "nodes[2].effectors[0].index",
               "this node has 0 neuron")


def test_dangling_child_connection() -> None:
    inp = Input(Source.SENSOR, where=Where.CHILD, connection=2, index=0)
    only_error(set_input(base(), 0, 1, 0, inp), "nodes[0].neurons[1].inputs[0].connection",
               "2 is outside [0, 1]", "2 connection")


def test_dangling_child_neuron() -> None:
    # connection 1 of the root grows node 2, which has no neurons
    inp = Input(Source.NEURON, where=Where.CHILD, connection=1, index=0)
    only_error(set_input(base(), 0, 1, 1, inp), "nodes[0].neurons[1].inputs[1].index", "child node 2 has 0 neuron")


def test_child_sensor_checks_only_the_connection() -> None:
    # node 2 has no neurons, but every part has sensors
    inp = Input(Source.SENSOR, where=Where.CHILD, connection=1, index=SENSORS_PER_PART - 1)
    assert validate(set_input(base(), 0, 1, 0, inp)) == []


def test_parent_neuron_is_bounded_by_max_neurons() -> None:
    ok = Input(Source.NEURON, where=Where.PARENT, index=bounds.MAX_NEURONS - 1)
    assert validate(set_input(base(), 1, 0, 0, ok)) == []
    bad = Input(Source.NEURON, where=Where.PARENT, index=bounds.MAX_NEURONS)
    only_error(set_input(base(), 1, 0, 0, bad), "nodes[1].neurons[0].inputs[0].index", "MAX_NEURONS")


def test_dangling_global_reference() -> None:
    only_error(set_effector(base(), 2, 0, Input(Source.GLOBAL, index=2)), "nodes[2].effectors[0].index",
               "2 is outside [0, 1]", "2 global neuron")
    g = replace(base(), global_neurons=())
    g = set_effector(g, 2, 0, Input(C))
    g = set_input(g, 0, 1, 2, Input(C))
    only_error(set_effector(g, 2, 0, Input(Source.GLOBAL, index=0)), "nodes[2].effectors[0].index", "0 global neuron")


@pytest.mark.parametrize(("inp", "field"), [
    (Input(C, 1.0, index=3), "index"),
    (Input(C, 1.0, where=Where.PARENT), "where"),
    (Input(Source.GLOBAL, where=Where.CHILD, index=0), "where"),
    (Input(Source.GLOBAL, connection=1, index=0), "connection"),
    (Input(Source.SENSOR, where=Where.SELF, connection=1, index=0), "connection"),
    (Input(Source.SENSOR, where=Where.CHILD, node=1, index=0), "node"),
    (Input(Source.NEURON, where=Where.PARENT, instance=1, index=0), "instance"),
    (Input(C, index=False), "index"),
])
def test_non_canonical_input(inp: Input, field: str) -> None:
    only_error(set_input(base(), 1, 0, 0, inp), f"nodes[1].neurons[0].inputs[0].{field}",
               "does not apply", inp.source.value)


def test_input_field_types() -> None:
    only_error(set_input(base(), 0, 0, 0, Input("constant")), "nodes[0].neurons[0].inputs[0].source", "Source")
    only_error(set_input(base(), 0, 0, 1, Input(Source.SENSOR, where="self", index=3)),
               "nodes[0].neurons[0].inputs[1].where", "Where")
    only_error(set_input(base(), 0, 0, 1, Input(Source.SENSOR, index=3.0)),
               "nodes[0].neurons[0].inputs[1].index", "not an integer")
    only_error(set_input(base(), 0, 0, 0, Input(C, "1")), "nodes[0].neurons[0].inputs[0].weight", "not a number")
    g = set_node(base(), 1, neurons=(Neuron("sum", base().nodes[1].neurons[0].inputs),))
    only_error(g, "nodes[1].neurons[0].function", "NeuronFn")


def test_input_problems_checks_one_input_in_its_context() -> None:
    g = base()
    n_global = len(g.global_neurons)
    # every input of the valid base genome is valid where it is
    for i, node in enumerate(g.nodes):
        for inp in [x for n in node.neurons for x in n.inputs] + list(node.effectors):
            assert input_problems(inp, g.nodes, i, n_global) == []
    for inp in [x for n in g.global_neurons for x in n.inputs]:
        assert input_problems(inp, g.nodes, None, n_global) == []
    # a dangling child connection: the message names the field relative to the input
    dangling = Input(Source.SENSOR, where=Where.CHILD, connection=2, index=0)
    problems = input_problems(dangling, g.nodes, 0, n_global)
    assert len(problems) == 1 and problems[0].startswith("connection: 2 is outside [0, 1]"), problems
    # the context decides: node 1 has one connection, node 0 two, a global neuron may not use child
    assert input_problems(replace(dangling, connection=1), g.nodes, 0, n_global) == []
    assert input_problems(replace(dangling, connection=1), g.nodes, 1, n_global)[0].startswith("connection: ")
    assert input_problems(replace(dangling, connection=0), g.nodes, None, n_global)[0].startswith("where: ")
    # validate reports exactly these messages under the input's path
    path = "nodes[0].neurons[1].inputs[0]"
    assert validate(set_input(g, 0, 1, 0, dangling)) == [f"{path}.{p}" for p in problems]
    with pytest.raises(ValueError, match="node_index: 3"):
        input_problems(dangling, g.nodes, 3, n_global)


# --- inputs of global neurons ---


@pytest.mark.parametrize(("inp", "path", "fragment"), [
    (Input(Source.SENSOR, index=0), "global_neurons[0].inputs[0].where", "must use where='node'"),
    (Input(Source.NEURON, where=Where.PARENT, index=0), "global_neurons[0].inputs[0].where", "where='node'"),
    (Input(Source.SENSOR, where=Where.NODE, node=3), "global_neurons[0].inputs[0].node", "3 is outside [0, 2]"),
    (Input(Source.SENSOR, where=Where.NODE, node=0, instance=bounds.MAX_INSTANCE + 1),
     "global_neurons[0].inputs[0].instance", f"outside [0, {bounds.MAX_INSTANCE}]"),
    (Input(Source.SENSOR, where=Where.NODE, index=-1), "global_neurons[0].inputs[0].index", "-1 is outside [0, 14]"),
    (Input(Source.NEURON, where=Where.NODE, node=2, index=0), "global_neurons[0].inputs[0].index", "node 2 has 0 neuron"),
    (Input(Source.NEURON, where=Where.NODE, node=0, index=2), "global_neurons[0].inputs[0].index", "node 0 has 2 neuron"),
    (Input(Source.GLOBAL, index=2), "global_neurons[0].inputs[0].index", "2 is outside [0, 1]"),
    (Input(Source.SENSOR, where=Where.NODE, connection=1), "global_neurons[0].inputs[0].connection", "does not apply"),
])
def test_bad_global_input(inp: Input, path: str, fragment: str) -> None:
    only_error(set_input(base(), None, 0, 0, inp), path, fragment)


def test_global_neurons_may_read_each_other_and_themselves() -> None:
    assert validate(set_input(base(), None, 1, 0, Input(Source.GLOBAL, index=1))) == []


# --- robustness and the error type ---


def test_all_errors_are_reported_together() -> None:
    g = set_connection(base(), 2, 0, scale=7.5, face=9)
    g = set_node(g, 1, recursive_limit=0)
    paths = sorted(e.split(":")[0] for e in validate(g))
    assert paths == ["nodes[1].recursive_limit", "nodes[2].connections[0].face", "nodes[2].connections[0].scale"]


def test_garbage_does_not_raise() -> None:
    assert validate("not a genome")[0].startswith("genome: ")  # type: ignore[arg-type]
    assert validate(Genome(nodes=[base().nodes[0]]))[0].startswith("nodes: expected a tuple")  # type: ignore[arg-type]
    assert validate(Genome(nodes=("node",)))[0].startswith("nodes[0]: expected a Node")  # type: ignore[arg-type]
    assert validate(set_node(base(), 1, neurons=None))[0].startswith("nodes[1].neurons: ")
    assert validate(set_node(base(), 0, joint=None))[0].startswith("nodes[0].joint: ")


def test_genome_error_lists_every_message() -> None:
    errors = validate(set_connection(set_node(base(), 1, recursive_limit=0), 2, 0, scale=7.5))
    with pytest.raises(GenomeError) as raised:
        check(set_connection(set_node(base(), 1, recursive_limit=0), 2, 0, scale=7.5))
    assert raised.value.errors == errors
    assert isinstance(raised.value, ValueError)
    assert all(e in str(raised.value) for e in errors)


def test_input_fields_match_the_file_format() -> None:
    assert input_fields(Source.CONSTANT, Where.CHILD) == ("source", "weight")
    assert input_fields(Source.GLOBAL, Where.SELF) == ("source", "index", "weight")
    assert input_fields(Source.SENSOR, Where.PARENT) == ("source", "where", "index", "weight")
    assert input_fields(Source.NEURON, Where.CHILD) == ("source", "where", "connection", "index", "weight")
    assert input_fields(Source.SENSOR, Where.NODE) == ("source", "where", "node", "instance", "index", "weight")
