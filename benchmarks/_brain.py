"""Brain and development speed: microseconds per brain step (two substeps), milliseconds per develop.

    .venv/bin/python benchmarks/contest.py --brain [--steps 200000]

The creature is the first seeded random genome that develops into about 20 parts and about 100
neurons, so the figure is the same creature every run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bestiary.brain import Brain
from bestiary.develop import develop
from bestiary.genome.random import RandomSize, random_genome

SIZE = RandomSize(nodes=(3, 6), connections=(1, 3), neurons=(3, 6), global_neurons=(1, 3))


def find_creature(parts=(18, 22), neurons=(85, 115)):
    """The first seed whose genome develops into the wanted size."""
    for seed in range(100_000):
        genome = random_genome(np.random.default_rng(seed), SIZE)
        ph = develop(genome)
        n_parts, n_neurons = len(ph.body.parts), ph.wiring.n_neurons
        if not ph.body.over_limit and parts[0] <= n_parts <= parts[1] and neurons[0] <= n_neurons <= neurons[1]:
            return seed, genome, ph
    raise SystemExit("no creature of the wanted size found")


def best_of(runs: int, fn) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000)
    args = parser.parse_args()

    seed, genome, ph = find_creature()
    brain = Brain(ph.wiring)
    brain.sensors[:] = np.random.default_rng(0).uniform(-1, 1, brain.sensors.shape)
    brain.step(0.002)  # compile / load the cache outside the timing

    def steps():
        step = brain.step
        for _ in range(args.steps):
            step(0.002)

    per_step = best_of(5, steps) / args.steps
    per_develop = best_of(5, lambda: [develop(genome) for _ in range(100)]) / 100
    print(f"creature: seed {seed}, {len(ph.body.parts)} parts, {ph.wiring.n_neurons} neurons, "
          f"{ph.body.dofs} DOFs")
    print(f"brain step (two substeps + effectors): {per_step * 1e6:.2f} us  (best of 5 x {args.steps} steps)")
    print(f"develop (genome -> body + wiring):      {per_develop * 1e3:.3f} ms  (best of 5 x 100)")


if __name__ == "__main__":
    main()
