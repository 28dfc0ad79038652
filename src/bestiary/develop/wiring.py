"""Wire a developed body's brain into flat arrays (paper §5.4).

Every part instance gets its own copy of its node's neurons; neurons are numbered part by part
in body order, then the global neurons once, last. Each input becomes a (signal slot, weight)
pair (slot layout in `phenotype.Wiring`):

- CONSTANT -> ONE_SLOT, weight = the constant.
- SENSOR / NEURON of a part -> that part's sensor or neuron slot, where the part is, seen from
  the reading part: SELF itself, PARENT its parent instance, CHILD the instance grown by that
  connection of this part, NODE (global neurons) the instance-th part grown from that node in
  development order.
- GLOBAL -> the global neuron's slot.

A reference that finds nothing in the developed creature (the root's parent, a child or
instance not grown, a sensor or neuron index beyond the target part's count, SELF/PARENT/CHILD
from a global neuron, a global index beyond the global neurons) points at ZERO_SLOT with weight
0, as do the unused input slots of neurons with fewer than 3 inputs. Hence every input at
ZERO_SLOT has weight 0.

Effectors come one per DOF of every non-root part, in body order, resolved like neuron inputs
of that part.
"""

from __future__ import annotations

import numpy as np

from bestiary.develop.phenotype import ONE_SLOT, ZERO_SLOT, Body, Wiring, neuron_slot0, sensor_slot
from bestiary.genome.model import SENSORS_PER_PART, Genome, Input, Neuron, Source, Where

_INPUTS = 3  # input slots per neuron: the largest arity

_NOTHING = (ZERO_SLOT, 0.0)


class _Resolver:
    """Maps genome inputs to (slot, weight) for one developed body."""

    def __init__(self, genome: Genome, body: Body) -> None:
        self.body = body
        self.neuron_counts = [len(genome.nodes[p.node].neurons) for p in body.parts]
        self.neuron_first = np.concatenate(([0], np.cumsum(self.neuron_counts, dtype=int)))
        self.n_global = len(genome.global_neurons)
        self.slot0 = neuron_slot0(len(body.parts))
        self.global_slot0 = self.slot0 + int(self.neuron_first[-1])
        self.children: dict[tuple[int, int], int] = {}
        self.instances: dict[int, list[int]] = {}
        for index, part in enumerate(body.parts):
            self.instances.setdefault(part.node, []).append(index)
            if part.parent >= 0:
                self.children[(part.parent, part.connection)] = index

    def target_part(self, source: Input, part: int | None) -> int | None:
        """The part instance an input reads from, seen from `part` (None: a global neuron)."""
        where = source.where
        if where is Where.NODE:
            grown = self.instances.get(source.node, ())
            return grown[source.instance] if 0 <= source.instance < len(grown) else None
        if part is None:
            return None
        if where is Where.SELF:
            return part
        if where is Where.PARENT:
            parent = self.body.parts[part].parent
            return parent if parent >= 0 else None
        return self.children.get((part, source.connection))

    def resolve(self, source: Input, part: int | None) -> tuple[int, float]:
        """The (signal slot, weight) of one input read from `part` (None: a global neuron)."""
        if source.source is Source.CONSTANT:
            return ONE_SLOT, source.weight
        if source.source is Source.GLOBAL:
            if 0 <= source.index < self.n_global:
                return self.global_slot0 + source.index, source.weight
            return _NOTHING
        target = self.target_part(source, part)
        if target is None:
            return _NOTHING
        if source.source is Source.SENSOR:
            if 0 <= source.index < SENSORS_PER_PART:
                return sensor_slot(target, source.index), source.weight
            return _NOTHING
        if 0 <= source.index < self.neuron_counts[target]:
            return self.slot0 + int(self.neuron_first[target]) + source.index, source.weight
        return _NOTHING


def wire(genome: Genome, body: Body) -> Wiring:
    """Build the flat brain of `body`, which was grown from `genome` (rules in the module doc)."""
    resolver = _Resolver(genome, body)
    owners: list[tuple[int | None, tuple[Neuron, ...]]] = [
        (p, genome.nodes[part.node].neurons) for p, part in enumerate(body.parts)]
    owners.append((None, genome.global_neurons))
    n = int(resolver.neuron_first[-1]) + resolver.n_global

    functions = np.zeros(n, dtype=np.int8)
    sources = np.full((n, _INPUTS), ZERO_SLOT, dtype=np.int32)
    weights = np.zeros((n, _INPUTS), dtype=np.float64)
    neuron_part = np.full(n, -1, dtype=np.int32)
    i = 0
    for owner, neurons in owners:
        for neuron in neurons:
            functions[i] = neuron.function.code
            if owner is not None:
                neuron_part[i] = owner
            for k, source in enumerate(neuron.inputs[:_INPUTS]):
                sources[i, k], weights[i, k] = resolver.resolve(source, owner)
            i += 1

    effectors: list[tuple[int, float]] = []
    for p, part in enumerate(body.parts):
        if part.dofs == 0:
            continue
        node_index = part.node
        node = genome.nodes[node_index]
        if len(node.effectors) != part.dofs:
            raise ValueError(
                f"nodes[{node_index}].effectors: {len(node.effectors)} effectors, joint "
                f"{node.joint.value!r} has {part.dofs} DOFs"
            )
        effectors.extend(resolver.resolve(source, p) for source in node.effectors)
    effector_sources = np.array([s for s, _ in effectors], dtype=np.int32)
    effector_weights = np.array([w for _, w in effectors], dtype=np.float64)

    return Wiring(
        functions=functions,
        sources=sources,
        weights=weights,
        effector_sources=effector_sources,
        effector_weights=effector_weights,
        neuron_part=neuron_part,
        n_parts=len(body.parts),
    )
