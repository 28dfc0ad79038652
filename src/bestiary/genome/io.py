"""The genome file format: JSON with a "format" version. A public interface that users write by hand.

    {"format": 1,
     "nodes": [{"dimensions": [0.4, 0.2, 0.1], "joint": "revolute", "limits": [0.8],
                "recursive_limit": 3,
                "neurons": [{"function": "oscillate-wave",
                             "inputs": [{"source": "constant", "weight": 1.5},
                                        {"source": "sensor", "where": "self", "index": 3, "weight": 0.5}]}],
                "effectors": [{"source": "neuron", "where": "self", "index": 0, "weight": 1.0}],
                "connections": [{"child": 0, "face": "+x", "position": [0.0, 0.0],
                                 "orientation": [0.0, 0.0, 0.0], "scale": 0.8,
                                 "reflection": false, "terminal_only": false}]}],
     "global_neurons": []}

Field names and meanings are those of `bestiary.genome.model`; enums are written as their string
values and a connection's face as its FACES name ("+x", "-x", ...). An input object carries only
the fields that apply to its source and where (see `validate.input_fields`). On reading, node
fields other than "dimensions", connection fields other than "child", an input's "weight" (1.0)
and "where" ("self"), and "global_neurons" may be left out; the writer writes every field, in a
fixed order, so writing then reading gives back the same genome and rewriting a file is stable.

Reading reports every problem at once (up to MAX_ERRORS) as a GenomeError whose messages name
the field path, e.g. "nodes[2].connections[0].scale: 7.5 is outside [0.2, 5]", or the line and
column of a JSON syntax error. A malformed file is answered fast and in little memory, whatever
its size: files over MAX_FILE_BYTES are refused unread, integers of more than a few dozen digits
are not converted, and a list longer than any legal genome allows (more than MAX_NODES nodes,
four dimensions, ...) is refused before its items are read.

`load` also accepts the name of an example genome shipped with Bestiary, "example:NAME" (see
`example_names`), so examples work wherever a genome file is accepted, outside a source tree.
"""

from __future__ import annotations

import json
import os
import re
from enum import Enum
from importlib import resources
from pathlib import Path
from typing import Any

from bestiary.genome import bounds
from bestiary.genome.model import (
    FACES,
    FORMAT_VERSION,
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
from bestiary.genome.validate import GenomeError, check, input_fields, input_kind

__all__ = ["EXAMPLE_PREFIX", "MAX_ERRORS", "MAX_FILE_BYTES", "GenomeError", "dump_text", "dumps",
           "example_names", "from_dict", "is_example", "load", "loads", "save", "to_dict"]

EXAMPLE_PREFIX = "example:"  # load("example:worm") reads the packaged example worm.json
# About ten times the largest legal genome as written by `save` (24 nodes with every slot
# filled: about 110 kB); parsing a malformed file of this size takes well under 100 MB.
MAX_FILE_BYTES = 1024 * 1024
MAX_ERRORS = 100  # problems listed one by one; the rest are counted
_MAX_DIGITS = 30  # longer integer literals are not converted (Python refuses over 4,300 digits)
_MAX_DEPTH = 64  # JSON nesting reported when the parser gives up (a genome nests 6 deep)
_MAX_SHOWN = 40  # characters of a string value or field name quoted in a message

_LINE_WIDTH = 120  # dumps writes a JSON value on one line when it fits in this many characters

# Fields of each JSON object in file order, and which of them a reader may leave out.
_TOP_FIELDS = ("format", "nodes", "global_neurons")
_NODE_FIELDS = ("dimensions", "joint", "limits", "recursive_limit", "neurons", "effectors", "connections")
_CONNECTION_FIELDS = ("child", "face", "position", "orientation", "scale", "reflection", "terminal_only")
_NEURON_FIELDS = ("function", "inputs")
_INPUT_FIELDS = ("source", "where", "connection", "node", "instance", "index", "weight")
_INPUT_OPTIONAL = ("weight", "where")


# --- writing ---


def to_dict(genome: Genome) -> dict[str, Any]:
    """The genome as JSON-ready plain data, canonical and in file order.

    Raises GenomeError if the genome is invalid: only valid genomes have a file form.
    """
    check(genome)
    return {
        "format": FORMAT_VERSION,
        "nodes": [_node_dict(n) for n in genome.nodes],
        "global_neurons": [_neuron_dict(n) for n in genome.global_neurons],
    }


def dumps(genome: Genome) -> str:
    """The genome as JSON text (no trailing newline), laid out for reading and editing by hand."""
    return dump_text(to_dict(genome))


def save(genome: Genome, path: str | os.PathLike[str]) -> None:
    """Write the genome to a JSON file (UTF-8, newline-terminated)."""
    Path(path).write_text(dumps(genome) + "\n", encoding="utf-8")


def dump_text(data: Any, indent: int = 0, lead: int = 0) -> str:
    """Format JSON data, writing each value on one line when it fits in the line width.

    `indent` is the current indentation, `lead` the width of what precedes the value on its
    line (a key). Deterministic, so equal data always give equal text.
    """
    inline = json.dumps(data, separators=(", ", ": "), allow_nan=False)
    if not isinstance(data, (dict, list)) or not data or indent + lead + len(inline) <= _LINE_WIDTH:
        return inline
    inner = " " * (indent + 2)
    if isinstance(data, dict):
        items = []
        for key, value in data.items():
            head = f"{json.dumps(key)}: "
            items.append(inner + head + dump_text(value, indent + 2, len(head)))
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    items = [inner + dump_text(v, indent + 2) for v in data]
    return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"


def _node_dict(node: Node) -> dict[str, Any]:
    return {
        "dimensions": [float(x) for x in node.dimensions],
        "joint": node.joint.value,
        "limits": [float(x) for x in node.limits],
        "recursive_limit": node.recursive_limit,
        "neurons": [_neuron_dict(n) for n in node.neurons],
        "effectors": [_input_dict(e) for e in node.effectors],
        "connections": [_connection_dict(c) for c in node.connections],
    }


def _connection_dict(c: Connection) -> dict[str, Any]:
    return {
        "child": c.child,
        "face": FACES[c.face],
        "position": [float(x) for x in c.position],
        "orientation": [float(x) for x in c.orientation],
        "scale": float(c.scale),
        "reflection": c.reflection,
        "terminal_only": c.terminal_only,
    }


def _neuron_dict(neuron: Neuron) -> dict[str, Any]:
    return {"function": neuron.function.value, "inputs": [_input_dict(i) for i in neuron.inputs]}


def _input_dict(inp: Input) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in input_fields(inp.source, inp.where):
        value = getattr(inp, name)
        out[name] = value.value if isinstance(value, Enum) else float(value) if name == "weight" else value
    return out


# --- reading ---


def is_example(path: str | os.PathLike[str]) -> bool:
    """Whether `path` names a packaged example ("example:NAME") rather than a file: such a
    name is not a path, so it is never resolved against a directory."""
    name = os.fspath(path)
    return isinstance(name, str) and name.startswith(EXAMPLE_PREFIX)


def example_names() -> tuple[str, ...]:
    """The names of the example genomes shipped with Bestiary, sorted; `load` reads
    "example:NAME"."""
    return tuple(sorted(r.name.removesuffix(".json") for r in _examples().iterdir() if r.name.endswith(".json")))


def _examples() -> Any:
    return resources.files("bestiary.examples").joinpath("genomes")


def load(path: str | os.PathLike[str]) -> Genome:
    """Read and validate a genome file, or the packaged example "example:NAME"; every problem
    (including a missing file) is a GenomeError."""
    if is_example(path):
        name = os.fspath(path)
        example = name.removeprefix(EXAMPLE_PREFIX)
        if example not in example_names():
            raise GenomeError(f"{name}: no such example; the examples are "
                              + ", ".join(EXAMPLE_PREFIX + n for n in example_names()))
        return loads(_examples().joinpath(example + ".json").read_text(encoding="utf-8"))
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise GenomeError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise GenomeError(f"{path}: is a directory, not a genome file") from None
    except OSError as e:
        raise GenomeError(f"{path}: cannot read ({e.strerror or e})") from None
    if len(data) > MAX_FILE_BYTES:
        raise GenomeError(f"{path}: more than {MAX_FILE_BYTES:,} bytes; a genome file is at most "
                          f"{MAX_FILE_BYTES:,} (the largest legal genome takes about 110 kB)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line, column = _line_column(data, e.start)
        raise GenomeError(f"line {line}, column {column}: not UTF-8 text ({e.reason})") from None
    return loads(text)


def loads(text: str) -> Genome:
    """Parse and validate genome JSON text; raises GenomeError listing every problem."""
    if len(text) > MAX_FILE_BYTES:
        raise GenomeError(f"top level: {len(text):,} characters; genome text is at most "
                          f"{MAX_FILE_BYTES:,} (the largest legal genome takes about 110 kB)")
    try:
        data = json.loads(text, object_pairs_hook=_JsonObject.from_pairs, parse_int=_parse_int)
    except json.JSONDecodeError as e:
        raise GenomeError(f"line {e.lineno}, column {e.colno}: malformed JSON: {e.msg}") from None
    except RecursionError:
        line, column = _line_column(text, _too_deep(text))
        raise GenomeError(f"line {line}, column {column}: malformed JSON: nested more than "
                          f"{_MAX_DEPTH} deep") from None
    return from_dict(data)


def _line_column(text: str | bytes, offset: int) -> tuple[int, int]:
    """1-based line and column of a character (or byte) offset."""
    newline = "\n" if isinstance(text, str) else b"\n"
    return text.count(newline, 0, offset) + 1, offset - (text.rfind(newline, 0, offset) + 1) + 1  # type: ignore[arg-type]


_BRACKETS = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"|[\[\]{}]')


def _too_deep(text: str) -> int:
    """The offset of the first bracket nested more than _MAX_DEPTH deep (0 if none is)."""
    depth = 0
    for match in _BRACKETS.finditer(text):
        token = match.group()
        if token in "[{":
            depth += 1
            if depth > _MAX_DEPTH:
                return match.start()
        elif token in "]}":
            depth -= 1
    return 0


class _HugeInt:
    """An integer literal too long to convert: only its length is kept."""

    def __init__(self, digits: int) -> None:
        self.digits = digits


def _parse_int(literal: str) -> int | _HugeInt:
    digits = len(literal.lstrip("-"))
    return int(literal) if digits <= _MAX_DIGITS else _HugeInt(digits)


def from_dict(data: Any) -> Genome:
    """Build a genome from parsed JSON data, checking structure, types and every bound.

    Raises GenomeError listing every problem, each prefixed by its field path.
    """
    reader = _Reader()
    genome = reader.genome(data)
    if reader.errors:
        if reader.omitted:
            reader.errors.append(f"{reader.first_omitted}: and {reader.omitted:,} more problems from "
                                 f"here on (the first {MAX_ERRORS} are listed)")
        raise GenomeError(reader.errors)
    assert genome is not None
    return check(genome)


class _JsonObject(dict):
    """A parsed JSON object that remembers keys given more than once (JSON keeps the last)."""

    duplicates: tuple[str, ...] = ()

    @classmethod
    def from_pairs(cls, pairs: list[tuple[str, Any]]) -> _JsonObject:
        obj = cls(pairs)
        if len(obj) != len(pairs):
            seen: set[str] = set()
            repeated: list[str] = []
            for k, _ in pairs:
                (repeated.append if k in seen else seen.add)(k)
            obj.duplicates = tuple(dict.fromkeys(repeated))
        return obj


def _describe(value: Any) -> str:
    """A JSON value as a user would recognise it in a message."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return f"the string {_quote(value)}"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, _HugeInt):
        return f"an integer of {value.digits:,} digits"
    if isinstance(value, int) and value.bit_length() > 3 * _MAX_DIGITS:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1:,} digits"
    return repr(value)


def _quote(text: str, show: Any = json.dumps) -> str:
    """A string quoted by `show` (JSON by default), cut short if long, so that a message
    stays one readable line."""
    if len(text) <= _MAX_SHOWN:
        return show(text)
    return show(text[:_MAX_SHOWN]) + f"... ({len(text):,} characters)"


# The longest list each field may hold in a legal genome; longer lists are refused unread.
_MAX_DOFS = max(j.dofs for j in JointType)
_MAX_ARITY = max(f.arity for f in NeuronFn)


class _Reader:
    """Turns parsed JSON into model dataclasses, collecting structural errors as "path: message".

    Structure and types only; bounds and references are left to `validate`. A broken part is
    reported and replaced by None, so that all errors of a file are found in one pass.
    """

    def __init__(self) -> None:
        self.errors: list[str] = []
        self.omitted = 0  # problems found after the first MAX_ERRORS
        self.first_omitted = ""

    def error(self, path: str, message: str) -> None:
        if len(self.errors) < MAX_ERRORS:
            self.errors.append(f"{path}: {message}")
            return
        if not self.omitted:
            self.first_omitted = path
        self.omitted += 1

    def fields(self, path: str, value: Any, kind: str, allowed: tuple[str, ...],
               required: tuple[str, ...] = ()) -> dict[str, Any] | None:
        """Check a JSON object's fields: returns it if it is an object, reporting unknown,
        duplicate and missing required fields."""
        if not isinstance(value, dict):
            self.error(path, f"expected {'an' if kind[0] in 'aeiou' else 'a'} {kind} object, got {_describe(value)}")
            return None
        for key in getattr(value, "duplicates", ()):
            self.error(path, f"field {_quote(key, repr)} is given more than once")
        for key in value:
            if key not in allowed:
                self.error(path, f"unknown field {_quote(key, repr)} (allowed: {', '.join(allowed)})")
        for key in required:
            if key not in value:
                self.error(path, f"missing required field {key!r}")
        return value

    # --- typed values: each returns None after reporting a problem ---

    def integer(self, path: str, value: Any) -> int | None:
        if isinstance(value, _HugeInt) or isinstance(value, int) and value.bit_length() > 63:
            self.error(path, f"{_describe(value)} is far too large")
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(path, f"expected an integer, got {_describe(value)}")
            return None
        return value

    def number(self, path: str, value: Any) -> float | None:
        if isinstance(value, _HugeInt):
            self.error(path, f"{_describe(value)} is far too large")
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.error(path, f"expected a number, got {_describe(value)}")
            return None
        try:
            return float(value)
        except OverflowError:
            self.error(path, f"{_describe(value)} is too large")
            return None

    def boolean(self, path: str, value: Any) -> bool | None:
        if not isinstance(value, bool):
            self.error(path, f"expected true or false, got {_describe(value)}")
            return None
        return value

    def choice(self, path: str, value: Any, what: str, allowed: tuple[str, ...]) -> str | None:
        if not isinstance(value, str) or value not in allowed:
            shown = _quote(value) if isinstance(value, str) else _describe(value)
            self.error(path, f"unknown {what} {shown}; allowed: {', '.join(allowed)}")
            return None
        return value

    def enum(self, path: str, value: Any, enum: type[Enum], what: str) -> Any:
        name = self.choice(path, value, what, tuple(m.value for m in enum))
        return None if name is None else enum(name)

    def numbers(self, path: str, value: Any, most: int, exact: bool = False) -> tuple[float, ...] | None:
        """A JSON list of at most `most` numbers (`exact`: a legal one has exactly `most`;
        `validate` reports too few)."""
        if not isinstance(value, list):
            self.error(path, f"expected a list of numbers, got {_describe(value)}")
            return None
        if len(value) > most:
            self.error(path, f"expected {'' if exact else 'at most '}{most} values, got {len(value):,}")
            return None
        items = [self.number(f"{path}[{i}]", v) for i, v in enumerate(value)]
        return None if None in items else tuple(items)  # type: ignore[arg-type]

    def objects(self, path: str, value: Any, read: Any, most: int, noun: str, bound: str) -> tuple[Any, ...] | None:
        """A JSON list of at most `most` items (`noun`), each read by `read(path, item)`;
        `bound` names the limit in the message ("MAX_NODES")."""
        if not isinstance(value, list):
            self.error(path, f"expected a list, got {_describe(value)}")
            return None
        if len(value) > most:
            self.error(path, f"{len(value):,} {noun} is more than {bound} ({most})")
            return None
        items = [read(f"{path}[{i}]", v) for i, v in enumerate(value)]
        return None if None in items else tuple(items)

    # --- the objects of a genome file ---

    def genome(self, data: Any) -> Genome | None:
        obj = self.fields("top level", data, "genome", _TOP_FIELDS, ("nodes",))
        if obj is None:
            return None
        if "format" in obj:
            version = obj["format"]
            if not (isinstance(version, int) and not isinstance(version, bool) and version == FORMAT_VERSION):
                self.error("format", f"unsupported format {_describe(version)}; this version of "
                           f"Bestiary reads format {FORMAT_VERSION}")
                return None  # the rest of the file may mean something else
        else:
            self.errors.insert(0, f'format: missing; a genome file starts with "format": {FORMAT_VERSION}')
        nodes = (self.objects("nodes", obj["nodes"], self.node, bounds.MAX_NODES, "nodes", "MAX_NODES")
                 if "nodes" in obj else None)
        global_neurons = self.objects("global_neurons", obj.get("global_neurons", []), self.neuron,
                                      bounds.MAX_GLOBAL_NEURONS, "global neurons", "MAX_GLOBAL_NEURONS")
        if nodes is None or global_neurons is None:
            return None
        return Genome(nodes=nodes, global_neurons=global_neurons)

    def node(self, path: str, data: Any) -> Node | None:
        obj = self.fields(path, data, "node", _NODE_FIELDS, ("dimensions",))
        if obj is None:
            return None
        values: dict[str, Any] = {}
        readers = {
            "dimensions": lambda p, v: self.numbers(p, v, 3, exact=True),
            "joint": lambda p, v: self.enum(p, v, JointType, "joint type"),
            "limits": lambda p, v: self.numbers(p, v, _MAX_DOFS),
            "recursive_limit": self.integer,
            "neurons": lambda p, v: self.objects(p, v, self.neuron, bounds.MAX_NEURONS, "neurons", "MAX_NEURONS"),
            "effectors": lambda p, v: self.objects(p, v, self.input, _MAX_DOFS, "effectors",
                                                   "the most DOFs of a joint"),
            "connections": lambda p, v: self.objects(p, v, self.connection, bounds.MAX_CONNECTIONS,
                                                     "connections", "MAX_CONNECTIONS"),
        }
        ok = self.read_fields(path, obj, readers, values)
        return Node(**values) if ok and "dimensions" in values else None

    def connection(self, path: str, data: Any) -> Connection | None:
        obj = self.fields(path, data, "connection", _CONNECTION_FIELDS, ("child",))
        if obj is None:
            return None
        values: dict[str, Any] = {}
        readers = {
            "child": self.integer,
            "face": lambda p, v: self.choice(p, v, "face", FACES),
            "position": lambda p, v: self.numbers(p, v, 2, exact=True),
            "orientation": lambda p, v: self.numbers(p, v, 3, exact=True),
            "scale": self.number,
            "reflection": self.boolean,
            "terminal_only": self.boolean,
        }
        ok = self.read_fields(path, obj, readers, values)
        if not ok or "child" not in values:
            return None
        if "face" in values:
            values["face"] = FACES.index(values["face"])
        return Connection(**values)

    def neuron(self, path: str, data: Any) -> Neuron | None:
        obj = self.fields(path, data, "neuron", _NEURON_FIELDS, _NEURON_FIELDS)
        if obj is None:
            return None
        values: dict[str, Any] = {}
        readers = {
            "function": lambda p, v: self.enum(p, v, NeuronFn, "neuron function"),
            "inputs": lambda p, v: self.objects(p, v, self.input, _MAX_ARITY, "inputs",
                                                "the largest neuron arity"),
        }
        ok = self.read_fields(path, obj, readers, values)
        return Neuron(**values) if ok and len(values) == 2 else None

    def input(self, path: str, data: Any) -> Input | None:
        if not isinstance(data, dict) or "source" not in data:
            self.fields(path, data, "input", _INPUT_FIELDS, ("source",))  # reports what is wrong
            return None
        source = self.enum(f"{path}.source", data["source"], Source, "input source")
        where = self.enum(f"{path}.where", data["where"], Where, "where") if "where" in data else Where.SELF
        if source is None or where is None:
            self.fields(path, data, "input", _INPUT_FIELDS)
            return None
        relevant = input_fields(source, where)
        obj = self.fields(path, data, "input", _INPUT_FIELDS)
        assert obj is not None
        ok = True
        for key in obj:
            if key in _INPUT_FIELDS and key not in relevant:
                self.error(f"{path}.{key}", f"does not apply to {input_kind(source, where)} "
                           f"(its fields: {', '.join(relevant)})")
                ok = False
        for key in relevant:
            if key not in obj and key not in _INPUT_OPTIONAL:
                self.error(path, f"missing required field {key!r} for {input_kind(source, where)}")
                ok = False
        values: dict[str, Any] = {"source": source, "where": where}
        readers = {
            "weight": self.number,
            "index": self.integer,
            "connection": self.integer,
            "node": self.integer,
            "instance": self.integer,
        }
        ok = self.read_fields(path, {k: v for k, v in obj.items() if k in readers and k in relevant},
                              readers, values) and ok
        return Input(**values) if ok else None

    def read_fields(self, path: str, obj: dict[str, Any], readers: dict[str, Any],
                    values: dict[str, Any]) -> bool:
        """Read each known field of obj into values; False if any field was broken."""
        ok = True
        for key, read in readers.items():
            if key in obj:
                value = read(f"{path}.{key}", obj[key])
                if value is None:
                    ok = False
                else:
                    values[key] = value
        return ok
