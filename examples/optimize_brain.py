"""A (1 + lambda) evolution strategy on the brain weights of one creature, with bestiary.evaluate.

The body and the brain's wiring stay as they are; only the numbers change. Each generation asks
for `--offspring` candidates (the parent's weights plus Gaussian noise of `--sigma`, clamped to
the legal [-10, 10]), evaluates them in one batch (`bestiary.evaluate`: the task's fitness, on
this process or a pool of `--workers` processes) and keeps the best if it is at least as good as
the parent (elitism: the parent's fitness never falls). The step size adapts by the 1/5th rule.

    python examples/optimize_brain.py                                  # legs_many walking, 10 generations
    python examples/optimize_brain.py --genome example:worm --task swim --workers 2 --out best.json

Prints one line per generation; `--out` saves the best genome (bestiary genome show / contest it).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import bestiary
from bestiary.compute import ProcessEvaluator, SerialEvaluator
from bestiary.genome.weights import brain_weights, with_brain_weights


def main(argv: list[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--genome", default="example:legs_many", help="the creature (a file or example:NAME)")
    parser.add_argument("--task", default="walk", help="walk, swim or cube (alone)")
    parser.add_argument("--generations", type=int, default=10)
    parser.add_argument("--offspring", type=int, default=8, help="lambda: candidates per generation")
    parser.add_argument("--sigma", type=float, default=0.5, help="the initial step size (weights lie in [-10, 10])")
    parser.add_argument("--seconds", type=float, default=8.0, help="the trial's simulated seconds")
    parser.add_argument("--workers", type=int, default=0, help="processes (0: evaluate in this process)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="save the best genome here (JSON)")
    args = parser.parse_args(argv)

    config = bestiary.ContestConfig(task=args.task, seconds=args.seconds)
    rng = np.random.default_rng(args.seed)
    parent = bestiary.load_genome(args.genome)
    mean = brain_weights(parent)
    sigma = args.sigma
    evaluator = ProcessEvaluator(args.workers) if args.workers > 0 else SerialEvaluator()
    try:
        [best] = bestiary.evaluate([parent], config=config, evaluator=evaluator)
        print(f"start  fitness {best:.4f}  ({mean.size} weights, {args.task})", flush=True)
        for generation in range(args.generations):
            asked = [with_brain_weights(parent, mean + sigma * rng.standard_normal(mean.size))
                     for _ in range(args.offspring)]  # fmt: skip
            told = bestiary.evaluate(asked, config=config, evaluator=evaluator)
            k = int(np.argmax(told))
            improved = told[k] >= best
            if improved:
                parent, mean, best = asked[k], brain_weights(asked[k]), told[k]
            # the 1/5th success rule, per generation: grow on success, shrink otherwise
            sigma *= math.exp((1.0 if improved else -0.25) / math.sqrt(args.offspring))
            print(f"gen {generation}  fitness {best:.4f}  offspring best {told[k]:.4f}  sigma {sigma:.3f}", flush=True)
    finally:
        evaluator.close()
    if args.out:
        bestiary.save_genome(parent, args.out)
    return best


if __name__ == "__main__":
    main()
