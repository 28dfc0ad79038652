"""Throughput of evolution: a reduced paper-style run, extrapolated to the paper's full run.

The paper's run: two species of 300, 100 generations, all vs. best (599 contests a generation),
8-second contests: "about four hours to complete on a 32 processor CM-5" (§7.3). This script
runs two species of 60 for 10 generations (by default) on this machine's CPUs and prints the
wall time, contests per second, and the time the full run would take at the measured rate.

The extrapolation assumes the contest rate measured here holds: evolved creatures grow more
parts than early ones, so a long run's later contests cost more and the figure is a lower
bound. Generation 0 (which may be evaluated several times while it is redrawn) is left out of
the rate.

    python benchmarks/evolve.py            # 2 x 60, 10 generations
    python benchmarks/evolve.py --quick    # 2 x 12, 3 generations, 2 s contests
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from _common import add_run_options, run_config
from bestiary.evolution.patterns import expected_contests
from bestiary.evolution.run import Progress, evolve

PAPER_HOURS = 4.0
PAPER_SPECIES, PAPER_POPULATION, PAPER_GENERATIONS = 2, 300, 100


class Lines(Progress):
    def generation(self, metrics: dict) -> None:
        print(f"  gen {metrics['generation']:>3}: {metrics['contests']:>4} contests in "
              f"{metrics['wall_seconds']:6.1f} s   best fitness "
              + " ".join(f"{f:.3f}" for f in metrics["best_fitness"]), file=sys.stderr, flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_run_options(parser, population=60, generations=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="2 x 12, 3 generations, 2 s contests")
    parser.add_argument("--out", type=Path, help="run directory (default: a temporary one)")
    args = parser.parse_args()
    if args.quick:
        args.population, args.generations, args.seconds = 12, 3, 2.0
    config = run_config(args, args.seed, pattern="all-vs-best")
    workers = args.workers or os.cpu_count()
    print(f"evolve: {args.species} species x {args.population}, {args.generations} generations, "
          f"all-vs-best, {args.seconds:g} s contests, {workers} workers")
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "run"
        started = time.perf_counter()
        run = evolve(config, out, progress=Lines())
        wall = time.perf_counter() - started
        metrics = run.metrics
    later = metrics[1:] or metrics
    contests = sum(m["contests"] for m in later)
    seconds = sum(m["wall_seconds"] for m in later)
    rate = contests / seconds if seconds else float("nan")
    full = expected_contests("all-vs-best", PAPER_SPECIES, PAPER_POPULATION) * PAPER_GENERATIONS
    hours = full / rate / 3600
    print(f"wall time              {wall:8.1f} s  ({len(metrics)} generations)")
    print(f"contests               {sum(m['contests'] for m in metrics):8d}  "
          f"(generation 0: {metrics[0]['contests']} in {metrics[0]['rounds']} round(s), "
          f"{metrics[0]['wall_seconds']:.1f} s)")
    print(f"contests per second    {rate:8.2f}  (generations 1+, viability checks included)")
    print(f"paper's full run       {full:8d} contests (2 species x 300, 100 generations, 8 s contests)")
    print(f"  extrapolated here    {hours:8.2f} h  on {workers} workers "
          f"({'at ' + format(args.seconds, 'g') + ' s contests, ' if args.seconds != 8.0 else ''}a lower bound)")
    print(f"  the paper            {PAPER_HOURS:8.2f} h  on a 32-processor CM-5 ('about four hours')")


if __name__ == "__main__":
    main()
