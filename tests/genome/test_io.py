"""The JSON genome format: reading, writing, round trips and the errors of hand-written files."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.genome.io import dumps, from_dict, load, loads, save, to_dict
from bestiary.genome.model import Connection, Genome, Input, JointType, Neuron, NeuronFn, Node, Source, Where
from bestiary.genome.random import random_genome
from bestiary.genome.validate import GenomeError


def example() -> dict[str, Any]:
    """A hand-written file using every kind of field, with optional fields left out here and there."""
    return {
        "format": 1,
        "nodes": [
            {"dimensions": [0.4, 0.2, 0.1], "joint": "revolute", "limits": [0.8], "recursive_limit": 3,
             "neurons": [{"function": "oscillate-wave",
                          "inputs": [{"source": "constant", "weight": 1.5},
                                     {"source": "sensor", "where": "self", "index": 3, "weight": 0.5}]}],
             "effectors": [{"source": "neuron", "where": "self", "index": 0, "weight": 1.0}],
             "connections": [{"child": 0, "face": "+x", "position": [0.0, 0.0], "orientation": [0.0, 0.0, 0.0],
                              "scale": 0.8, "reflection": False, "terminal_only": False},
                             {"child": 1, "face": "-z", "scale": 1}]},
            {"dimensions": [0.1, 0.1, 0.1],
             "neurons": [{"function": "sum", "inputs": [
                 {"source": "neuron", "where": "parent", "index": 0, "weight": -2},
                 {"source": "global", "index": 0}]}]},
            {"dimensions": [0.2, 0.2, 0.2], "joint": "twist", "limits": [1.0],
             "effectors": [{"source": "sensor", "where": "child", "connection": 0, "index": 14}],
             "connections": [{"child": 1, "position": [0.5, -0.5], "reflection": True, "terminal_only": True}]},
        ],
        "global_neurons": [
            {"function": "max", "inputs": [
                {"source": "sensor", "where": "node", "node": 2, "instance": 1, "index": 7, "weight": 0.25},
                {"source": "neuron", "where": "node", "node": 1, "instance": 0, "index": 0}]},
        ],
    }


EXPECTED = Genome(
    nodes=(
        Node(dimensions=(0.4, 0.2, 0.1), joint=JointType.REVOLUTE, limits=(0.8,), recursive_limit=3,
             neurons=(Neuron(NeuronFn.OSCILLATE_WAVE, (Input(Source.CONSTANT, 1.5),
                                                      Input(Source.SENSOR, 0.5, Where.SELF, index=3))),),
             effectors=(Input(Source.NEURON, 1.0, Where.SELF, index=0),),
             connections=(Connection(child=0, face=0, scale=0.8), Connection(child=1, face=5))),
        Node(dimensions=(0.1, 0.1, 0.1),
             neurons=(Neuron(NeuronFn.SUM, (Input(Source.NEURON, -2.0, Where.PARENT, index=0),
                                            Input(Source.GLOBAL, index=0))),)),
        Node(dimensions=(0.2, 0.2, 0.2), joint=JointType.TWIST, limits=(1.0,),
             effectors=(Input(Source.SENSOR, where=Where.CHILD, connection=0, index=14),),
             connections=(Connection(child=1, position=(0.5, -0.5), reflection=True, terminal_only=True),)),
    ),
    global_neurons=(
        Neuron(NeuronFn.MAX, (Input(Source.SENSOR, 0.25, Where.NODE, index=7, node=2, instance=1),
                              Input(Source.NEURON, 1.0, Where.NODE, index=0, node=1, instance=0))),
    ),
)


def errors_of(data: Any) -> list[str]:
    with pytest.raises(GenomeError) as raised:
        from_dict(data)
    return raised.value.errors


def edited(path: tuple[Any, ...], value: Any = None, delete: bool = False) -> dict[str, Any]:
    """example() with the item at `path` set to value (or deleted)."""
    data = example()
    target = data
    for key in path[:-1]:
        target = target[key]
    if delete:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


def has_error(errors: list[str], path: str, *fragments: str) -> bool:
    return any(e.startswith(path + ": ") and all(f in e for f in fragments) for e in errors)


# --- reading ---


def test_reads_the_example() -> None:
    assert from_dict(example()) == EXPECTED
    assert loads(json.dumps(example())) == EXPECTED


def test_lists_become_tuples_and_numbers_floats() -> None:
    g = from_dict(example())
    assert isinstance(g.nodes, tuple) and isinstance(g.nodes[0].dimensions, tuple)
    assert isinstance(g.nodes[0].connections[1].scale, float)
    assert isinstance(g.nodes[1].neurons[0].inputs[0].weight, float)
    hash(g)  # hashable all the way down


def test_minimal_file_uses_model_defaults() -> None:
    g = loads('{"format": 1, "nodes": [{"dimensions": [0.5, 0.5, 0.5], "connections": [{"child": 0}]}]}')
    assert g == Genome(nodes=(Node(dimensions=(0.5, 0.5, 0.5), connections=(Connection(child=0),)),))


# --- writing ---


def test_writer_writes_every_field_in_a_fixed_order() -> None:
    d = to_dict(EXPECTED)
    assert list(d) == ["format", "nodes", "global_neurons"]
    assert list(d["nodes"][1]) == ["dimensions", "joint", "limits", "recursive_limit", "neurons", "effectors",
                                   "connections"]
    assert d["nodes"][1]["joint"] == "rigid"
    assert d["nodes"][0]["connections"][1] == {"child": 1, "face": "-z", "position": [0.0, 0.0],
                                               "orientation": [0.0, 0.0, 0.0], "scale": 1.0,
                                               "reflection": False, "terminal_only": False}


def test_inputs_carry_only_their_relevant_fields() -> None:
    d = to_dict(EXPECTED)
    assert d["nodes"][0]["neurons"][0]["inputs"] == [
        {"source": "constant", "weight": 1.5},
        {"source": "sensor", "where": "self", "index": 3, "weight": 0.5}]
    assert d["nodes"][1]["neurons"][0]["inputs"][1] == {"source": "global", "index": 0, "weight": 1.0}
    assert d["nodes"][2]["effectors"][0] == {"source": "sensor", "where": "child", "connection": 0, "index": 14,
                                             "weight": 1.0}
    assert list(d["global_neurons"][0]["inputs"][0]) == ["source", "where", "node", "instance", "index", "weight"]


def test_round_trips() -> None:
    assert loads(dumps(EXPECTED)) == EXPECTED
    assert from_dict(to_dict(EXPECTED)) == EXPECTED
    text = dumps(EXPECTED)
    assert dumps(loads(text)) == text
    assert json.loads(text) == to_dict(EXPECTED)


def test_writing_an_invalid_genome_is_an_error() -> None:
    bad = Genome(nodes=(Node(dimensions=(0.4, 0.2, 9.0)),))
    with pytest.raises(GenomeError, match=r"nodes\[0\]\.dimensions\[2\]"):
        dumps(bad)


def test_save_and_load(tmp_path: Path) -> None:
    path = tmp_path / "g.json"
    save(EXPECTED, path)
    assert load(path) == EXPECTED
    assert path.read_text(encoding="utf-8").endswith("}\n")


def test_load_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(GenomeError, match="no such file") as raised:
        load(tmp_path / "missing.json")
    assert str(tmp_path / "missing.json") in raised.value.errors[0]
    with pytest.raises(GenomeError, match="directory"):
        load(tmp_path)


@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=0, max_value=2**63 - 1))
def test_random_genomes_round_trip(seed: int) -> None:
    g = random_genome(np.random.default_rng(seed))
    text = dumps(g)
    assert loads(text) == g
    assert dumps(loads(text)) == text


# --- errors of hand-written files ---


def test_malformed_json_gives_line_and_column() -> None:
    text = '{"format": 1,\n "nodes": [\n   {"dimensions": [0.4, 0.2, 0.1],}\n]}'
    with pytest.raises(GenomeError) as raised:
        loads(text)
    assert raised.value.errors[0].startswith("line 3, column")
    assert "malformed JSON" in raised.value.errors[0]


def test_top_level_must_be_an_object() -> None:
    assert has_error(errors_of([1, 2]), "top level", "expected a genome object", "a list")


def test_missing_and_unsupported_format() -> None:
    assert has_error(errors_of(edited(("format",), delete=True)), "format", "missing")
    assert has_error(errors_of(edited(("format",), 2)), "format", "unsupported format 2", "reads format 1")
    assert has_error(errors_of(edited(("format",), "1")), "format", "unsupported")


@pytest.mark.parametrize(("path", "expected"), [
    (("colour",), "top level"),
    (("nodes", 1, "colour"), "nodes[1]"),
    (("nodes", 0, "connections", 1, "colour"), "nodes[0].connections[1]"),
    (("nodes", 0, "neurons", 0, "colour"), "nodes[0].neurons[0]"),
    (("nodes", 0, "neurons", 0, "inputs", 1, "colour"), "nodes[0].neurons[0].inputs[1]"),
    (("global_neurons", 0, "inputs", 0, "colour"), "global_neurons[0].inputs[0]"),
])
def test_unknown_field(path: tuple[Any, ...], expected: str) -> None:
    errors = errors_of(edited(path, "red"))
    assert has_error(errors, expected, "unknown field 'colour'"), errors


@pytest.mark.parametrize(("path", "expected", "field"), [
    (("nodes",), "top level", "nodes"),
    (("nodes", 2, "dimensions"), "nodes[2]", "dimensions"),
    (("nodes", 0, "connections", 0, "child"), "nodes[0].connections[0]", "child"),
    (("nodes", 1, "neurons", 0, "function"), "nodes[1].neurons[0]", "function"),
    (("nodes", 1, "neurons", 0, "inputs"), "nodes[1].neurons[0]", "inputs"),
    (("nodes", 1, "neurons", 0, "inputs", 0, "source"), "nodes[1].neurons[0].inputs[0]", "source"),
    (("nodes", 1, "neurons", 0, "inputs", 0, "index"), "nodes[1].neurons[0].inputs[0]", "index"),
    (("nodes", 2, "effectors", 0, "connection"), "nodes[2].effectors[0]", "connection"),
    (("global_neurons", 0, "inputs", 0, "instance"), "global_neurons[0].inputs[0]", "instance"),
])
def test_missing_required_field(path: tuple[Any, ...], expected: str, field: str) -> None:
    errors = errors_of(edited(path, delete=True))
    assert has_error(errors, expected, f"missing required field '{field}'"), errors


@pytest.mark.parametrize(("path", "value", "expected", "fragment"), [
    (("nodes",), {}, "nodes", "expected a list, got an object"),
    (("nodes", 1), [0.1], "nodes[1]", "expected a node object, got a list"),
    (("nodes", 0, "dimensions"), "big", "nodes[0].dimensions", 'got the string "big"'),
    (("nodes", 0, "dimensions", 1), None, "nodes[0].dimensions[1]", "expected a number, got null"),
    (("nodes", 0, "recursive_limit"), 2.5, "nodes[0].recursive_limit", "expected an integer, got 2.5"),
    (("nodes", 0, "recursive_limit"), True, "nodes[0].recursive_limit", "expected an integer, got true"),
    (("nodes", 0, "connections", 0, "reflection"), 1, "nodes[0].connections[0].reflection", "expected true or false"),
    (("nodes", 0, "connections", 0, "child"), "0", "nodes[0].connections[0].child", "expected an integer"),
    (("nodes", 0, "neurons", 0, "inputs"), {}, "nodes[0].neurons[0].inputs", "expected a list"),
    (("nodes", 0, "neurons", 0, "inputs", 0, "weight"), "1.5", "nodes[0].neurons[0].inputs[0].weight",
     "expected a number"),
    (("global_neurons",), None, "global_neurons", "expected a list, got null"),
])
def test_wrong_type(path: tuple[Any, ...], value: Any, expected: str, fragment: str) -> None:
    errors = errors_of(edited(path, value))
    assert has_error(errors, expected, fragment), errors


@pytest.mark.parametrize(("path", "value", "expected", "allowed"), [
    (("nodes", 0, "joint"), "hinge", "nodes[0].joint", "bend-twist"),
    (("nodes", 0, "connections", 0, "face"), "+w", "nodes[0].connections[0].face", "+x, -x, +y, -y, +z, -z"),
    (("nodes", 0, "connections", 0, "face"), 0, "nodes[0].connections[0].face", "+x"),
    (("nodes", 0, "neurons", 0, "function"), "tanh", "nodes[0].neurons[0].function", "oscillate-saw"),
    (("nodes", 0, "neurons", 0, "inputs", 1, "source"), "light", "nodes[0].neurons[0].inputs[1].source", "global"),
    (("nodes", 0, "neurons", 0, "inputs", 1, "where"), "sibling", "nodes[0].neurons[0].inputs[1].where", "parent"),
])
def test_unknown_enum_value(path: tuple[Any, ...], value: Any, expected: str, allowed: str) -> None:
    errors = errors_of(edited(path, value))
    assert has_error(errors, expected, "unknown", "allowed:", allowed), errors


@pytest.mark.parametrize(("path", "value", "expected", "fragment"), [
    (("nodes", 0, "connections", 0, "scale"), 7.5, "nodes[0].connections[0].scale", "7.5 is outside [0.2, 5]"),
    (("nodes", 2, "dimensions", 0), 0.0, "nodes[2].dimensions[0]", "0.0 is outside [0.05, 1]"),
    (("nodes", 0, "neurons", 0, "inputs", 0, "weight"), 1e400, "nodes[0].neurons[0].inputs[0].weight",
     "not a finite number"),
    (("nodes", 0, "connections", 1, "child"), 3, "nodes[0].connections[1].child", "3 is outside [0, 2]"),
    (("nodes", 0, "effectors", 0, "index"), 1, "nodes[0].effectors[0].index", "this node has 1 neuron"),
    (("nodes", 2, "effectors", 0, "connection"), 1, "nodes[2].effectors[0].connection", "1 connection"),
    (("nodes", 1, "neurons", 0, "inputs", 1, "index"), 1, "nodes[1].neurons[0].inputs[1].index",
     "1 global neuron"),
    (("global_neurons", 0, "inputs", 1, "node"), 2, "global_neurons[0].inputs[1].index", "node 2 has 0 neuron"),
    (("global_neurons", 0, "inputs", 0, "where"), "self", "global_neurons[0].inputs[0].where", "where='node'"),
    (("nodes", 0, "limits"), [0.8, 0.8], "nodes[0].limits", "got 2"),
    (("nodes", 0, "effectors"), [], "nodes[0].effectors", "got 0"),
])
def test_semantic_errors_name_the_field(path: tuple[Any, ...], value: Any, expected: str, fragment: str) -> None:
    data = edited(path, value)
    if path[-1] == "where":  # a global neuron's input given where=self loses its node fields
        del data["global_neurons"][0]["inputs"][0]["node"], data["global_neurons"][0]["inputs"][0]["instance"]
    errors = errors_of(data)
    assert has_error(errors, expected, fragment), errors


def test_wrong_arity() -> None:
    data = example()
    data["nodes"][1]["neurons"][0]["inputs"].append({"source": "constant"})
    assert errors_of(data) == ["nodes[1].neurons[0].inputs: sum takes 2 inputs, got 3 (wrong arity)"]


@pytest.mark.parametrize(("path", "value", "field"), [
    (("nodes", 0, "neurons", 0, "inputs", 0, "index"), 2, "index"),
    (("nodes", 0, "neurons", 0, "inputs", 0, "where"), "self", "where"),
    (("nodes", 0, "neurons", 0, "inputs", 1, "connection"), 0, "connection"),
    (("nodes", 1, "neurons", 0, "inputs", 1, "where"), "child", "where"),
    (("nodes", 2, "effectors", 0, "node"), 0, "node"),
])
def test_non_canonical_input_fields(path: tuple[Any, ...], value: Any, field: str) -> None:
    errors = errors_of(edited(path, value))
    input_path = "nodes[{}].{}[{}]".format(*path[1:4]) + ("" if path[2] == "effectors" else f".inputs[{path[5]}]")
    assert has_error(errors, f"{input_path}.{field}", "does not apply"), errors


def test_duplicate_field() -> None:
    text = json.dumps(example()).replace('"scale": 0.8', '"scale": 0.8, "scale": 0.9')
    with pytest.raises(GenomeError) as raised:
        loads(text)
    assert has_error(raised.value.errors, "nodes[0].connections[0]", "'scale' is given more than once")


def test_every_error_is_reported_at_once() -> None:
    data = example()
    data["nodes"][1]["colour"] = "red"
    data["nodes"][2]["joint"] = "hinge"
    del data["global_neurons"][0]["inputs"][0]["index"]
    errors = errors_of(data)
    assert has_error(errors, "nodes[1]", "unknown field 'colour'")
    assert has_error(errors, "nodes[2].joint", "unknown joint type")
    assert has_error(errors, "global_neurons[0].inputs[0]", "missing required field 'index'")
    assert "nodes[1]: unknown field 'colour'" in str(GenomeError(errors))


def test_example_is_not_mutated_by_reading() -> None:
    data = example()
    before = copy.deepcopy(data)
    from_dict(data)
    assert data == before


# --- malformed files are answered fast, in little memory, with a path or a line and column ---


def load_errors(text: str) -> list[str]:
    with pytest.raises(GenomeError) as raised:
        loads(text)
    return raised.value.errors


@pytest.mark.parametrize(("old", "path"), [
    ('"format": 1', "format"),
    ('"recursive_limit": 3', "nodes[0].recursive_limit"),
    ('"child": 0', "nodes[0].connections[0].child"),
    ('"index": 3', "nodes[0].neurons[0].inputs[1].index"),
    ('"weight": 1.5', "nodes[0].neurons[0].inputs[0].weight"),
])
def test_an_integer_of_thousands_of_digits_is_a_clear_error(old: str, path: str) -> None:
    text = json.dumps(example())
    assert old in text
    key = old.split(":")[0]
    errors = load_errors(text.replace(old, f"{key}: {'9' * 5000}", 1))
    assert len(errors) == 1 and errors[0].startswith(path + ": "), errors
    assert "5,000 digits" in errors[0]


def test_a_huge_python_integer_from_the_api_is_a_genome_error() -> None:
    errors = errors_of(edited(("nodes", 0, "recursive_limit"), 10**5000))
    assert has_error(errors, "nodes[0].recursive_limit", "digits", "too large"), errors
    errors = errors_of(edited(("nodes", 0, "connections", 0, "scale"), 10**400))
    assert has_error(errors, "nodes[0].connections[0].scale", "too large"), errors


@pytest.mark.parametrize(("path", "item", "expected"), [
    (("nodes",), "junk", "nodes: 100,002 nodes is more than MAX_NODES (24)"),
    (("global_neurons",), "junk", "global_neurons: 100,002 global neurons is more than MAX_GLOBAL_NEURONS (8)"),
    (("nodes", 0, "connections"), "junk", "nodes[0].connections: 100,002 connections is more than MAX_CONNECTIONS (6)"),
    (("nodes", 0, "neurons"), "junk", "nodes[0].neurons: 100,002 neurons is more than MAX_NEURONS (8)"),
    (("nodes", 0, "effectors"), "junk", "nodes[0].effectors: 100,002 effectors is more than"),
    (("nodes", 0, "neurons", 0, "inputs"), "junk", "nodes[0].neurons[0].inputs: 100,002 inputs is more than"),
    (("nodes", 0, "dimensions"), "junk", "nodes[0].dimensions: expected 3 values, got 100,002"),
    (("nodes", 0, "limits"), "junk", "nodes[0].limits: expected at most 3 values, got 100,002"),
])
def test_a_list_longer_than_any_genome_allows_is_refused_unread(path: tuple[Any, ...], item: Any,
                                                                expected: str) -> None:
    errors = errors_of(edited(path, [item] * 100_002))  # its items would each be an error if read
    assert errors == [e for e in errors if e.startswith(expected)] and len(errors) == 1, errors[:3]


def test_a_file_over_the_size_bound_is_refused_unread(tmp_path: Path) -> None:
    from bestiary.genome.io import MAX_FILE_BYTES

    path = tmp_path / "big.json"
    path.write_text(json.dumps(example()) + " " * MAX_FILE_BYTES)
    with pytest.raises(GenomeError, match=f"big.json: more than {MAX_FILE_BYTES:,} bytes"):
        load(path)
    with pytest.raises(GenomeError, match="more than"):  # an endless file: only the bound is read
        load("/dev/zero")
    with pytest.raises(GenomeError, match=f"characters; genome text is at most {MAX_FILE_BYTES:,}"):
        loads(" " * (MAX_FILE_BYTES + 1))


def test_deep_nesting_gives_line_and_column() -> None:
    errors = load_errors('{"format": 1,\n "nodes": ' + "[" * 100_000 + "]" * 100_000 + "}")
    assert errors == ["line 2, column 74: malformed JSON: nested more than 64 deep"]


def test_text_that_is_not_utf8_gives_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"format": 1,\n "nodes": [{"dimensions": [0.1, 0.1, 0.1], "joint": "caf\xe9"}]}')
    with pytest.raises(GenomeError) as raised:
        load(path)
    assert raised.value.errors == ["line 2, column 57: not UTF-8 text (invalid continuation byte)"]


def test_long_strings_and_field_names_are_cut_short_in_messages() -> None:
    data = edited(("nodes", 0, "joint"), "x" * 100_000)
    data["nodes"][1]["y" * 100_000] = 1
    errors = errors_of(data)
    assert all(len(e) < 300 for e in errors), [len(e) for e in errors]
    assert has_error(errors, "nodes[0].joint", '"' + "x" * 40 + '"... (100,000 characters)')
    assert has_error(errors, "nodes[1]", "unknown field '" + "y" * 40 + "'... (100,000 characters)")


def test_past_a_hundred_problems_the_rest_are_counted() -> None:
    from bestiary.genome.io import MAX_ERRORS

    data = example()
    data["nodes"][1].update({f"colour{i}": i for i in range(MAX_ERRORS + 400)})
    errors = errors_of(data)
    assert len(errors) == MAX_ERRORS + 1
    assert errors[-1] == f"nodes[1]: and 400 more problems from here on (the first {MAX_ERRORS} are listed)"


# --- the packaged examples, by name ---


def test_examples_load_by_name_wherever_a_path_is_taken() -> None:
    from bestiary.genome.io import example_names, is_example

    assert "worm" in example_names() and "reacher" in example_names()
    files = Path(__file__).resolve().parents[2] / "src" / "bestiary" / "examples" / "genomes"
    assert load("example:worm") == load(Path("example:worm")) == load(files / "worm.json")
    assert is_example("example:worm") and is_example(Path("example:worm")) and not is_example("worm.json")


def test_an_unknown_example_lists_the_names() -> None:
    with pytest.raises(GenomeError) as raised:
        load("example:wurm")
    (message,) = raised.value.errors
    assert message.startswith("example:wurm: no such example; the examples are example:legs_many, ")
    assert "example:worm" in message and "\n" not in message
    with pytest.raises(GenomeError, match="no such example"):
        load("example:../genomes/worm")  # a name, never a path


def test_the_size_bound_is_far_above_the_largest_legal_genome() -> None:
    from bestiary.genome import bounds
    from bestiary.genome.io import MAX_FILE_BYTES
    from bestiary.genome.random import RandomSize

    full = RandomSize(nodes=(bounds.MAX_NODES,) * 2, connections=(bounds.MAX_CONNECTIONS,) * 2,
                      neurons=(bounds.MAX_NEURONS,) * 2, global_neurons=(bounds.MAX_GLOBAL_NEURONS,) * 2)
    largest = max(len(dumps(random_genome(np.random.default_rng(seed), full))) for seed in range(5))
    assert 5 * largest < MAX_FILE_BYTES
    assert largest < 120_000  # "about 110 kB", as the size message says
