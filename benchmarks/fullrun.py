"""The paper's full run, end to end: two species of 300, 100 generations, all vs. best, 8 s contests.

Paper §7.3: "about four hours to complete on a 32 processor CM-5". This script runs exactly
that configuration on this machine (all its CPUs) into a run directory and prints, per
generation, the wall time, contests, contests per second and parts per creature (mean over the
viable members of each species), then the totals. Interrupted, it resumes where it stopped
(`--out` keeps the directory); the wall time then counts the generations of this process only.

    python benchmarks/fullrun.py --out runs/fullrun          # about an hour (see the README)
    python benchmarks/fullrun.py --out runs/fr --generations 5 --population 60   # a taste
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from bestiary.evolution.config import RunConfig
from bestiary.evolution.run import Progress, evolve, resume
from bestiary.store import DB_NAME


class Lines(Progress):
    def __init__(self) -> None:
        self.started = time.perf_counter()

    def generation(self, metrics: dict) -> None:
        parts = " ".join("-" if p is None else f"{p:.2f}" for p in metrics["mean_parts"])
        rate = metrics["contests"] / metrics["wall_seconds"] if metrics["wall_seconds"] else float("nan")
        print(f"gen {metrics['generation']:>3}  {metrics['wall_seconds']:7.1f} s  {metrics['contests']:>4} contests "
              f"({rate:5.1f}/s) {metrics['cost'] / 1e6:6.1f} M body-steps  parts/creature {parts}  best distance "
              + " ".join("-" if d is None else f"{d:.3f}" for d in metrics["best_distance"])
              + f"  elapsed {time.perf_counter() - self.started:7.1f} s", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="run directory (resumed if it exists)")
    parser.add_argument("--population", type=int, default=300)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--workers", type=int, default=0, help="0: every CPU")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    workers = args.workers or os.cpu_count()
    config = RunConfig(species=2, population=args.population, generations=args.generations,
                       pattern="all-vs-best", workers=workers, seed=args.seed)
    print(f"fullrun: 2 species x {args.population}, {args.generations} generations, all-vs-best, "
          f"{config.contest.seconds:g} s contests, {config.contest.timestep * 1000:g} ms steps, {workers} workers", flush=True)
    lines = Lines()
    started = time.perf_counter()
    if (args.out / DB_NAME).exists():
        run = resume(args.out, progress=lines)
    else:
        run = evolve(config, args.out, progress=lines)
    wall = time.perf_counter() - started
    metrics = run.metrics
    contests = sum(m["contests"] for m in metrics)
    parts = [m["mean_parts"] for m in metrics]
    print(f"wall time      {wall:9.1f} s = {wall / 60:.1f} min (this process), "
          f"{sum(m['wall_seconds'] for m in metrics) / 60:.1f} min summed over generations")
    print(f"contests       {contests:9d}  ({contests / sum(m['wall_seconds'] for m in metrics):.2f} per second)")
    cost, seconds = sum(m["cost"] for m in metrics), sum(m["wall_seconds"] for m in metrics)
    print(f"body-steps     {cost / 1e9:9.3f} G  ({seconds / (cost / 1e9):.0f} s per G, summed over generations)")
    print(f"parts/creature first generation {parts[0]}, last {parts[-1]}")
    print("the paper: about 4 h on a 32-processor CM-5")


if __name__ == "__main__":
    main()
