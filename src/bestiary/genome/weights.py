"""A genome's brain weights as one flat vector, for optimizers that search numbers, not graphs.

    w = brain_weights(genome)                        # float64, one entry per weighted input
    child = with_brain_weights(genome, w + 0.1 * noise)

The vector holds the `weight` of every `Input` of the brain in a fixed order: node by node (the
genome's order), each node's neurons' inputs in order, then its effectors' inputs; then the global
neurons' inputs. A constant input's weight is its value, so constants are in it too. The
topology (functions, what each input reads) and the body are left as they are.
`with_brain_weights` clamps every weight to the genome's legal range (`bounds.WEIGHT`, [-10, 10])
so the child is a valid genome; a non-finite value is a ValueError.
"""

from __future__ import annotations

import numpy as np

from bestiary.genome import bounds
from bestiary.genome.model import Genome, Input, Neuron, replace

__all__ = ["brain_weights", "with_brain_weights"]


def _inputs(genome: Genome) -> list[Input]:
    found: list[Input] = []
    for node in genome.nodes:
        for neuron in node.neurons:
            found.extend(neuron.inputs)
        found.extend(node.effectors)
    for neuron in genome.global_neurons:
        found.extend(neuron.inputs)
    return found


def brain_weights(genome: Genome) -> np.ndarray:
    """Every brain weight of `genome`, in the module docstring's order (float64)."""
    return np.array([i.weight for i in _inputs(genome)], np.float64)


def with_brain_weights(genome: Genome, weights: np.ndarray | list[float]) -> Genome:
    """`genome` with its brain weights replaced by `weights` (clamped to `bounds.WEIGHT`)."""
    w = np.asarray(weights, np.float64).reshape(-1)
    n = len(_inputs(genome))
    if w.size != n:
        raise ValueError(f"weights: {w.size} values for a genome of {n} brain weights")
    if not np.isfinite(w).all():
        raise ValueError(f"weights: {w[~np.isfinite(w)][0]} is not a finite number")
    values = iter(np.clip(w, bounds.WEIGHT.low, bounds.WEIGHT.high).tolist())

    def inputs(old: tuple[Input, ...]) -> tuple[Input, ...]:
        return tuple(replace(i, weight=next(values)) for i in old)

    def neurons(old: tuple[Neuron, ...]) -> tuple[Neuron, ...]:
        return tuple(replace(n_, inputs=inputs(n_.inputs)) for n_ in old)

    nodes = []
    for node in genome.nodes:
        new_neurons = neurons(node.neurons)  # before the effectors: the vector's order
        nodes.append(replace(node, neurons=new_neurons, effectors=inputs(node.effectors)))
    return replace(genome, nodes=tuple(nodes), global_neurons=neurons(genome.global_neurons))
