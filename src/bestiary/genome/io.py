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

Reading reports every problem at once as a GenomeError whose messages name the field path,
e.g. "nodes[2].connections[0].scale: 7.5 is outside [0.2, 5]".
"""

from __future__ import annotations

import json
import os
from enum import Enum
from pathlib import Path
from typing import Any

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

__all__ = ["GenomeError", "dump_text", "dumps", "from_dict", "load", "loads", "save", "to_dict"]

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


def load(path: str | os.PathLike[str]) -> Genome:
    """Read and validate a genome file; every problem (including a missing file) is a GenomeError."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise GenomeError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise GenomeError(f"{path}: is a directory, not a genome file") from None
    except UnicodeDecodeError as e:
        raise GenomeError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise GenomeError(f"{path}: cannot read ({e.strerror or e})") from None
    return loads(text)


def loads(text: str) -> Genome:
    """Parse and validate genome JSON text; raises GenomeError listing every problem."""
    try:
        data = json.loads(text, object_pairs_hook=_JsonObject.from_pairs)
    except json.JSONDecodeError as e:
        raise GenomeError(f"line {e.lineno}, column {e.colno}: malformed JSON: {e.msg}") from None
    except RecursionError:
        raise GenomeError("malformed JSON: nested too deeply") from None
    return from_dict(data)


def from_dict(data: Any) -> Genome:
    """Build a genome from parsed JSON data, checking structure, types and every bound.

    Raises GenomeError listing every problem, each prefixed by its field path.
    """
    reader = _Reader()
    genome = reader.genome(data)
    if reader.errors:
        raise GenomeError(reader.errors)
    assert genome is not None
    return check(genome)


class _JsonObject(dict):  # type: ignore[type-arg]
    """A parsed JSON object that remembers keys given more than once (JSON keeps the last)."""

    duplicates: tuple[str, ...] = ()

    @classmethod
    def from_pairs(cls, pairs: list[tuple[str, Any]]) -> _JsonObject:
        obj = cls(pairs)
        if len(obj) != len(pairs):
            seen: set[str] = set()
            obj.duplicates = tuple(dict.fromkeys(k for k, _ in pairs if k in seen or seen.add(k)))
        return obj


def _describe(value: Any) -> str:
    """A JSON value as a user would recognise it in a message."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return f"the string {json.dumps(value)}"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


class _Reader:
    """Turns parsed JSON into model dataclasses, collecting structural errors as "path: message".

    Structure and types only; bounds and references are left to `validate`. A broken part is
    reported and replaced by None, so that all errors of a file are found in one pass.
    """

    def __init__(self) -> None:
        self.errors: list[str] = []

    def error(self, path: str, message: str) -> None:
        self.errors.append(f"{path}: {message}")

    def fields(self, path: str, value: Any, kind: str, allowed: tuple[str, ...],
               required: tuple[str, ...] = ()) -> dict[str, Any] | None:
        """Check a JSON object's fields: returns it if it is an object, reporting unknown,
        duplicate and missing required fields."""
        if not isinstance(value, dict):
            self.error(path, f"expected a {kind} object, got {_describe(value)}")
            return None
        for key in getattr(value, "duplicates", ()):
            self.error(path, f"field {key!r} is given more than once")
        for key in value:
            if key not in allowed:
                self.error(path, f"unknown field {key!r} (allowed: {', '.join(allowed)})")
        for key in required:
            if key not in value:
                self.error(path, f"missing required field {key!r}")
        return value

    # --- typed values: each returns None after reporting a problem ---

    def integer(self, path: str, value: Any) -> int | None:
        if isinstance(value, bool) or not isinstance(value, int):
            self.error(path, f"expected an integer, got {_describe(value)}")
            return None
        return value

    def number(self, path: str, value: Any) -> float | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.error(path, f"expected a number, got {_describe(value)}")
            return None
        try:
            return float(value)
        except OverflowError:
            self.error(path, f"{value} is too large")
            return None

    def boolean(self, path: str, value: Any) -> bool | None:
        if not isinstance(value, bool):
            self.error(path, f"expected true or false, got {_describe(value)}")
            return None
        return value

    def choice(self, path: str, value: Any, what: str, allowed: tuple[str, ...]) -> str | None:
        if not isinstance(value, str) or value not in allowed:
            shown = json.dumps(value) if isinstance(value, str) else _describe(value)
            self.error(path, f"unknown {what} {shown}; allowed: {', '.join(allowed)}")
            return None
        return value

    def enum(self, path: str, value: Any, enum: type[Enum], what: str) -> Any:
        name = self.choice(path, value, what, tuple(m.value for m in enum))
        return None if name is None else enum(name)

    def numbers(self, path: str, value: Any) -> tuple[float, ...] | None:
        if not isinstance(value, list):
            self.error(path, f"expected a list of numbers, got {_describe(value)}")
            return None
        items = [self.number(f"{path}[{i}]", v) for i, v in enumerate(value)]
        return None if None in items else tuple(items)  # type: ignore[arg-type]

    def objects(self, path: str, value: Any, read: Any) -> tuple[Any, ...] | None:
        """A JSON list whose items are read by `read(path, item)`."""
        if not isinstance(value, list):
            self.error(path, f"expected a list, got {_describe(value)}")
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
        nodes = self.objects("nodes", obj["nodes"], self.node) if "nodes" in obj else None
        global_neurons = self.objects("global_neurons", obj.get("global_neurons", []), self.neuron)
        if nodes is None or global_neurons is None:
            return None
        return Genome(nodes=nodes, global_neurons=global_neurons)

    def node(self, path: str, data: Any) -> Node | None:
        obj = self.fields(path, data, "node", _NODE_FIELDS, ("dimensions",))
        if obj is None:
            return None
        values: dict[str, Any] = {}
        readers = {
            "dimensions": self.numbers,
            "joint": lambda p, v: self.enum(p, v, JointType, "joint type"),
            "limits": self.numbers,
            "recursive_limit": self.integer,
            "neurons": lambda p, v: self.objects(p, v, self.neuron),
            "effectors": lambda p, v: self.objects(p, v, self.input),
            "connections": lambda p, v: self.objects(p, v, self.connection),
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
            "position": self.numbers,
            "orientation": self.numbers,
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
            "inputs": lambda p, v: self.objects(p, v, self.input),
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
