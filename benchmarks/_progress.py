"""Does evolution make progress? Each species' best distance to the cube per generation.

Two species of 60 for 30 generations, all vs. best, for three seeds (by default), printed as a
table per seed: generation, then per species the best relative fitness, the best distance to
the cube (metres, the smallest final distance any member reached) and the median of its
members' final distances in their counted contests. Progress shows as the distances falling
over the generations (the relative fitness of the best need not rise: it is measured against
a co-evolving opponent, as in the paper's Figure 8). The best distance cannot fall below 0.25 m,
the cube's half edge (a part touching a face), except by the control credit (at most 0.1 m).

    python benchmarks/outcome.py --progress                       # 2 x 60, 30 generations, seeds 0 1 2
    python benchmarks/outcome.py --progress --quick               # 2 x 10, 5 generations, 2 s contests
    python benchmarks/outcome.py --progress --population 20 --generations 10 --seeds 0
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from _common import add_run_options, run_config

from bestiary.evolution.run import Progress, evolve
from bestiary.viz.plot import SPECIES_NAMES


class Dots(Progress):
    def generation(self, metrics: dict) -> None:
        print(".", end="", file=sys.stderr, flush=True)


def _cell(value: float | None) -> str:
    return f"{value:7.3f}" if value is not None else "      -"


def median_distances(contests: Sequence[dict], species: int) -> float | None:
    """The median final distance of a species' members over their counted contests (metres),
    from one generation's rows of the contests table."""
    values = []
    for row in contests:
        for side in "ab":
            if row[f"species_{side}"] == species and row[f"counts_{side}"] and row[f"distance_{side}"] is not None:
                values.append(row[f"distance_{side}"])
    return statistics.median(values) if values else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_run_options(parser, population=60, generations=30)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--quick", action="store_true", help="2 x 10, 5 generations, 2 s contests")
    parser.add_argument("--out", type=Path, help="keep the runs in this directory (one per seed)")
    args = parser.parse_args()
    if args.quick:
        args.population, args.generations, args.seconds = 10, 5, 2.0
    print(f"progress: {args.species} species x {args.population}, {args.generations} generations, "
          f"all-vs-best, {args.seconds:g} s contests, seeds {' '.join(map(str, args.seeds))}")
    summary = []
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out or Path(tmp)
        for seed in args.seeds:
            config = run_config(args, seed)
            started = time.perf_counter()
            run = evolve(config, root / f"seed-{seed}", progress=Dots())
            metrics = run.metrics
            contests: dict[int, list[dict]] = {}
            for row in run.contests():
                contests.setdefault(row["generation"], []).append(row)
            medians = [[median_distances(contests.get(m["generation"], []), s) for s in range(args.species)]
                       for m in metrics]
            print(file=sys.stderr)
            wall = time.perf_counter() - started
            names = [SPECIES_NAMES[s] for s in range(args.species)]
            print(f"\nseed {seed} ({wall:.0f} s)")
            print("  gen " + "".join(f"  {n} best  {n} dist   {n} med" for n in names))
            for m, med in zip(metrics, medians):
                print(f"  {m['generation']:>3} " + "".join(
                    f" {m['best_fitness'][s]:7.3f} {_cell(m['best_distance'][s])} {_cell(med[s])}"
                    for s in range(args.species)))
            first, last = metrics[0], metrics[-1]
            summary.append((seed, [(first["best_distance"][s], last["best_distance"][s], medians[0][s], medians[-1][s])
                                   for s in range(args.species)]))
    print("\ndistance to the cube, first -> last generation (m): best, and the median member")
    for seed, rows in summary:
        print(f"  seed {seed}: " + "   ".join(
            f"{SPECIES_NAMES[s]} best {_cell(a).strip()} -> {_cell(b).strip()}, median {_cell(c).strip()} -> {_cell(d).strip()}"
            for s, (a, b, c, d) in enumerate(rows)))


if __name__ == "__main__":
    main()
