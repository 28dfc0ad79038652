"""Semantic validation of a genome: every bound, size limit, reference and type in one pass.

`validate` never raises on a malformed genome; it returns every problem it finds as a
"path: message" string, where the path names the field as written in a genome file
(`nodes[2].connections[0].scale`), so a user editing a file by hand can find it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from enum import Enum
from typing import Any

from bestiary.genome import bounds
from bestiary.genome.bounds import Range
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

# The Where values a neuron or effector inside a node may use, and the one a global neuron's
# sensor and neuron inputs must use.
NODE_WHERE = (Where.SELF, Where.PARENT, Where.CHILD)
GLOBAL_WHERE = Where.NODE

# Input fields other than `source` and `weight`, with their defaults (the canonical value of a
# field that does not apply to an input's source and where).
INPUT_DEFAULTS: dict[str, Any] = {"where": Where.SELF, "index": 0, "connection": 0, "node": 0, "instance": 0}


class GenomeError(ValueError):
    """A genome (or genome file) is invalid; `errors` lists every problem as "path: message"."""

    def __init__(self, errors: list[str] | str) -> None:
        self.errors: list[str] = [errors] if isinstance(errors, str) else list(errors)
        super().__init__(self.errors)

    def __str__(self) -> str:
        if len(self.errors) == 1:
            return f"invalid genome: {self.errors[0]}"
        return f"invalid genome ({len(self.errors)} errors):\n" + "\n".join(f"  {e}" for e in self.errors)


def input_fields(source: Source, where: Where) -> tuple[str, ...]:
    """The fields that matter for an input with this source and where, in file order.

    `source` and `weight` always matter; the rest must stay at INPUT_DEFAULTS.
    """
    if source is Source.CONSTANT:
        return ("source", "weight")
    if source is Source.GLOBAL:
        return ("source", "index", "weight")
    if where is Where.CHILD:
        return ("source", "where", "connection", "index", "weight")
    if where is Where.NODE:
        return ("source", "where", "node", "instance", "index", "weight")
    return ("source", "where", "index", "weight")


_PART_SOURCES = (Source.SENSOR, Source.NEURON)  # the sources with a `where`, whose fields depend on it


@functools.cache
def _unused_fields(source: Source, where: Where | None) -> tuple[tuple[str, Any], ...]:
    """(name, default) of the INPUT_DEFAULTS fields that do not matter for this source and
    where (`where` None for the sources whose fields do not depend on it)."""
    relevant = input_fields(source, where)  # type: ignore[arg-type]
    return tuple((name, default) for name, default in INPUT_DEFAULTS.items() if name not in relevant)


def input_kind(source: Source, where: Where) -> str:
    """A short description of an input's kind for messages, e.g. "a sensor input with where=child"."""
    if source in (Source.CONSTANT, Source.GLOBAL):
        return f"a {source.value} input"
    return f"a {source.value} input with where={where.value}"


def validate(genome: Genome) -> list[str]:
    """Every semantic error of `genome` as "path: message"; an empty list means it is valid."""
    errors: list[str] = []
    _Checker(errors).genome(genome)
    return errors


def input_problems(inp: Input, nodes: Sequence[Node], node_index: int | None, n_global: int) -> list[str]:
    """Every problem of one input of a neuron or effector of nodes[node_index] (None: of a global
    neuron) in a genome with these nodes and `n_global` global neurons, as "field: message"
    (e.g. "index: 5 is outside [0, 0] ..."); an empty list means the input is valid there.

    The single home of the input rules: `validate` reports these under the input's path, and
    mutation uses them to find the inputs a topology change broke.
    """
    if node_index is not None and not (_is_int(node_index) and 0 <= node_index < len(nodes)):
        raise ValueError(f"node_index: {node_index!r} is outside [0, {len(nodes) - 1}] "
                         f"(there are {len(nodes)} node(s)); None means a global neuron")
    errors: list[str] = []
    checker = _Checker(errors)
    checker.nodes = nodes
    checker.n_global = n_global
    checker.input_rules(inp, None if node_index is None else nodes[node_index])
    return errors


def check(genome: Genome) -> Genome:
    """Return `genome` unchanged if it is valid, else raise GenomeError listing every problem."""
    errors = validate(genome)
    if errors:
        raise GenomeError(errors)
    return genome


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _show(value: object) -> str:
    """A value as a user wrote it: 7.5, 'hinge', [1, 2]."""
    if isinstance(value, (Source, Where, JointType, NeuronFn)):
        return repr(value.value)
    return repr(value)


def _type_name(value: object) -> str:
    return type(value).__name__


class _Checker:
    """Walks a genome, appending "path: message" strings to `errors`."""

    def __init__(self, errors: list[str]) -> None:
        self.errors = errors
        self.nodes: Sequence[Any] = ()
        self.n_global = 0

    def error(self, path: str, message: str) -> None:
        self.errors.append(f"{path}: {message}")

    # --- primitive checks; each returns whether the value is usable for further checks ---

    def integer(self, path: str, value: object, low: int, high: int,
                what: str | Callable[[], str] = "") -> bool:
        """An int in [low, high] (inclusive); `what` explains the range in the message (a
        function making it, where it costs a format that a valid value does not need)."""
        if not _is_int(value):
            self.error(path, f"{_show(value)} is not an integer ({_type_name(value)})")
            return False
        if not low <= value <= high:  # type: ignore[operator]
            what = what if isinstance(what, str) else what()
            suffix = f" ({what})" if what else ""
            if high < low:  # nothing to refer to
                self.error(path, f"{value} is invalid{suffix}")
            else:
                self.error(path, f"{value} is outside [{low}, {high}]{suffix}")
            return False
        return True

    def real(self, path: str, value: object, allowed: Range) -> bool:
        if not _is_real(value):
            self.error(path, f"{_show(value)} is not a number ({_type_name(value)})")
            return False
        if not math.isfinite(value):  # type: ignore[arg-type]
            self.error(path, f"{value} is not a finite number")
            return False
        if not allowed.contains(value):  # type: ignore[arg-type]
            self.error(path, f"{_show(value)} is outside {allowed}")
            return False
        return True

    def boolean(self, path: str, value: object) -> None:
        if not isinstance(value, bool):
            self.error(path, f"{_show(value)} is not a boolean ({_type_name(value)})")

    def member(self, path: str, value: object, enum: type[Enum]) -> bool:
        if not isinstance(value, enum):
            allowed = ", ".join(m.value for m in enum)
            self.error(path, f"{_show(value)} is not a {enum.__name__} member; allowed: {allowed}")
            return False
        return True

    def sequence(self, path: str, value: object, item_type: type | None = None) -> bool:
        """A tuple (genomes are hashable, so no lists) whose items are `item_type` instances."""
        if not isinstance(value, tuple):
            self.error(path, f"expected a tuple, got {_type_name(value)}")
            return False
        if item_type is not None:
            for i, item in enumerate(value):
                if not isinstance(item, item_type):
                    self.error(f"{path}[{i}]", f"expected a {item_type.__name__}, got {_type_name(item)}")
                    return False
        return True

    def count(self, path: str, items: tuple[Any, ...], high: int, what: str, bound: str) -> None:
        if len(items) > high:
            self.error(path, f"{len(items)} {what} is more than {bound} ({high})")

    def reals(self, path: str, value: object, n: int, allowed: Range) -> None:
        """A tuple of exactly n numbers, each in `allowed`."""
        if not self.sequence(path, value):
            return
        assert isinstance(value, tuple)
        if len(value) != n:
            self.error(path, f"expected {n} values, got {len(value)}")
            return
        for i, v in enumerate(value):
            self.real(f"{path}[{i}]", v, allowed)

    # --- structure ---

    def genome(self, genome: object) -> None:
        if not isinstance(genome, Genome):
            self.error("genome", f"expected a Genome, got {_type_name(genome)}")
            return
        nodes_ok = self.sequence("nodes", genome.nodes, Node)
        globals_ok = self.sequence("global_neurons", genome.global_neurons, Neuron)
        if not (nodes_ok and globals_ok):
            return  # references cannot be checked without the lists
        self.nodes = genome.nodes
        self.n_global = len(genome.global_neurons)
        if not genome.nodes:
            self.error("nodes", "a genome needs at least 1 node (the root)")
        self.count("nodes", genome.nodes, bounds.MAX_NODES, "nodes", "MAX_NODES")
        self.count("global_neurons", genome.global_neurons, bounds.MAX_GLOBAL_NEURONS,
                   "global neurons", "MAX_GLOBAL_NEURONS")
        for i, node in enumerate(genome.nodes):
            self.node(f"nodes[{i}]", node, i)
        for i, neuron in enumerate(genome.global_neurons):
            self.neuron(f"global_neurons[{i}]", neuron, node_index=None)

    def node(self, path: str, node: Node, node_index: int) -> None:
        self.reals(f"{path}.dimensions", node.dimensions, 3, bounds.DIMENSION)
        dofs = None
        if self.member(f"{path}.joint", node.joint, JointType):
            dofs = node.joint.dofs
        if self.sequence(f"{path}.limits", node.limits):
            if dofs is not None and len(node.limits) != dofs:
                self.error(f"{path}.limits", f"a {node.joint.value} joint has {dofs} DOF(s), "
                           f"so it needs {dofs} limit(s), got {len(node.limits)}")
            for i, limit in enumerate(node.limits):
                self.real(f"{path}.limits[{i}]", limit, bounds.JOINT_LIMIT)
        self.integer(f"{path}.recursive_limit", node.recursive_limit,
                     int(bounds.RECURSIVE_LIMIT.low), int(bounds.RECURSIVE_LIMIT.high))
        if not self.sequence(f"{path}.connections", node.connections, Connection):
            return  # CHILD references cannot be checked
        self.count(f"{path}.connections", node.connections, bounds.MAX_CONNECTIONS,
                   "connections", "MAX_CONNECTIONS")
        for i, connection in enumerate(node.connections):
            self.connection(f"{path}.connections[{i}]", connection)
        if self.sequence(f"{path}.neurons", node.neurons, Neuron):
            self.count(f"{path}.neurons", node.neurons, bounds.MAX_NEURONS, "neurons", "MAX_NEURONS")
            for i, neuron in enumerate(node.neurons):
                self.neuron(f"{path}.neurons[{i}]", neuron, node_index)
        if self.sequence(f"{path}.effectors", node.effectors, Input):
            if dofs is not None and len(node.effectors) != dofs:
                self.error(f"{path}.effectors", f"a {node.joint.value} joint has {dofs} DOF(s), "
                           f"so it needs {dofs} effector(s), got {len(node.effectors)}")
            for i, effector in enumerate(node.effectors):
                self.input(f"{path}.effectors[{i}]", effector, node_index)

    def connection(self, path: str, c: Connection) -> None:
        n = len(self.nodes)
        self.integer(f"{path}.child", c.child, 0, n - 1, f"the genome has {n} node(s)")
        self.integer(f"{path}.face", c.face, 0, len(FACES) - 1, "faces " + ", ".join(FACES))
        self.reals(f"{path}.position", c.position, 2, bounds.FACE_POSITION)
        self.reals(f"{path}.orientation", c.orientation, 3, bounds.ORIENTATION)
        self.real(f"{path}.scale", c.scale, bounds.SCALE)
        self.boolean(f"{path}.reflection", c.reflection)
        self.boolean(f"{path}.terminal_only", c.terminal_only)

    def neuron(self, path: str, neuron: Neuron, node_index: int | None) -> None:
        """A neuron of nodes[node_index], or a global neuron when node_index is None."""
        function_ok = self.member(f"{path}.function", neuron.function, NeuronFn)
        if not self.sequence(f"{path}.inputs", neuron.inputs, Input):
            return
        if function_ok and len(neuron.inputs) != neuron.function.arity:
            arity = neuron.function.arity
            self.error(f"{path}.inputs", f"{neuron.function.value} takes {arity} "
                       f"input{'s' if arity != 1 else ''}, got {len(neuron.inputs)} (wrong arity)")
        for i, inp in enumerate(neuron.inputs):
            self.input(f"{path}.inputs[{i}]", inp, node_index)

    # --- inputs ---

    def input(self, path: str, inp: Input, node_index: int | None) -> None:
        """An input of a neuron or effector of nodes[node_index], or of a global neuron (None)."""
        for problem in input_problems(inp, self.nodes, node_index, self.n_global):
            self.errors.append(f"{path}.{problem}")

    def input_rules(self, inp: Input, node: Node | None) -> None:
        """The rules for one input of `node` (None: of a global neuron); errors are reported
        with paths relative to the input ("index", "where", ...), see `input_problems`."""
        self.real("weight", inp.weight, bounds.WEIGHT)
        if not self.member("source", inp.source, Source):
            return
        if inp.source in _PART_SOURCES:
            if not self.member("where", inp.where, Where):
                return
            if node is None and inp.where is not GLOBAL_WHERE:
                self.error("where", f"{_show(inp.where)} is not allowed in a global neuron; "
                           f"its {inp.source.value} inputs must use where='node'")
                return
            if node is not None and inp.where not in NODE_WHERE:
                allowed = ", ".join(w.value for w in NODE_WHERE)
                self.error("where", f"{_show(inp.where)} is only for global neurons; "
                           f"allowed here: {allowed}")
                return
        for name, default in _unused_fields(inp.source, inp.where if inp.source in _PART_SOURCES else None):
            value = getattr(inp, name)
            if not (value == default and type(value) is type(default)):
                self.error(name, f"{_show(value)} must be left at its default {_show(default)}: "
                           f"the field does not apply to {input_kind(inp.source, inp.where)}")
        if inp.source is Source.GLOBAL:
            self.integer("index", inp.index, 0, self.n_global - 1,
                         lambda: f"global neuron index; the genome has {self.n_global} global neuron(s)")
        elif inp.source is Source.SENSOR:
            self.integer("index", inp.index, 0, SENSORS_PER_PART - 1, "sensor index")
            self.part_reference(inp, node)
        elif inp.source is Source.NEURON:
            target = self.part_reference(inp, node)
            if inp.where is Where.PARENT:
                self.integer("index", inp.index, 0, bounds.MAX_NEURONS - 1,
                             "parent neuron index, below MAX_NEURONS")
            elif target is not None and isinstance(target[1].neurons, tuple):
                n_neurons = len(target[1].neurons)
                self.integer("index", inp.index, 0, n_neurons - 1,
                             lambda: f"neuron index; {target[0]} has {n_neurons} neuron(s)")
            elif not _is_int(inp.index):  # the target is broken (reported elsewhere); check the type
                self.error("index", f"{_show(inp.index)} is not an integer ({_type_name(inp.index)})")

    def part_reference(self, inp: Input, node: Node | None) -> tuple[str, Node] | None:
        """Check the connection/node/instance of a sensor or neuron input.

        Returns (description, node) of the genome node whose neurons the input's index refers
        to, when that is known and valid (SELF, CHILD, NODE); None otherwise.
        """
        if inp.where is Where.SELF:
            return ("this node", node) if node is not None else None
        if inp.where is Where.CHILD and node is not None:
            n = len(node.connections)
            if not self.integer("connection", inp.connection, 0, n - 1,
                                lambda: f"connection index; this node has {n} connection(s)"):
                return None
            child = node.connections[inp.connection].child
            if _is_int(child) and 0 <= child < len(self.nodes):
                return (f"child node {child}", self.nodes[child])
            return None
        if inp.where is Where.NODE:
            n = len(self.nodes)
            node_ok = self.integer("node", inp.node, 0, n - 1, lambda: f"the genome has {n} node(s)")
            self.integer("instance", inp.instance, 0, bounds.MAX_INSTANCE)
            return (f"node {inp.node}", self.nodes[inp.node]) if node_ok else None
        return None  # PARENT: known only after development
