"""Genome edits that replace a creature's brain by a fixed drive, for physics audits.

`oscillating(genome)` keeps the body and makes every effector follow one global sine
oscillator, amplified so far that MuJoCo's control clamp turns it into a square wave: every
motor saturated at full strength, reversing twice per period. It is the harshest drive a brain
can produce, used to audit momentum and energy (benchmarks/honesty.py, tests/world).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from bestiary.genome.model import Genome, Input, Neuron, NeuronFn, Source


def oscillating(genome: Genome, frequency: float = 2.0, gain: float = 10.0, seed: int = 0) -> Genome:
    """`genome` with every effector reading ±gain × one global oscillator of `frequency` Hz
    (signs drawn from `seed`); each effector saturates, a square wave of its motor."""
    rng = np.random.default_rng(seed)
    oscillator = Neuron(NeuronFn.OSCILLATE_WAVE, (Input(Source.CONSTANT, weight=frequency),
                                                  Input(Source.CONSTANT, weight=0.0)))
    index = len(genome.global_neurons)
    nodes = tuple(
        dataclasses.replace(node, effectors=tuple(
            Input(Source.GLOBAL, weight=float(rng.choice((-gain, gain))), index=index) for _ in node.effectors))
        for node in genome.nodes)
    return dataclasses.replace(genome, nodes=nodes, global_neurons=(*genome.global_neurons, oscillator))
