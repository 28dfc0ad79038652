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
    python benchmarks/evolve.py --evaluator ray [--address auto|HOST:PORT]
    python benchmarks/evolve.py --quick --compare 2   # process pool and Ray, interleaved (RAY.md)

`--compare N` runs seeds 0..N-1 each on the process pool and on Ray (a local Ray of this
machine's CPUs unless --address), alternating which goes first, with both evaluators kept
alive across runs; it prints each run's contests per second and Ray's rate over the pool's
(the median of the per-seed ratios: on a shared machine ratios of neighbours are what holds),
and the per-job scheduling round trip of each evaluator measured on empty jobs.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from _common import add_run_options, run_config

from bestiary.compute import Check, ProcessEvaluator, crashed
from bestiary.evolution.patterns import expected_contests
from bestiary.evolution.run import Progress, evolve
from bestiary.genome.model import Genome, Node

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
    parser.add_argument("--evaluator", choices=("process", "ray"), default="process")
    parser.add_argument("--address", default="local", help="with Ray: local, auto or HOST:PORT")
    parser.add_argument("--compare", type=int, metavar="N", help="N seeds on the pool and on Ray, interleaved")
    args = parser.parse_args()
    if args.quick:
        args.population, args.generations, args.seconds = 12, 3, 2.0
    if args.compare:
        compare(args)
        return
    config = run_config(args, args.seed, pattern="all-vs-best")
    evaluator = make(args.evaluator, args)
    workers = evaluator.cpus() if args.evaluator == "ray" else evaluator.workers
    print(f"evolve: {args.species} species x {args.population}, {args.generations} generations, "
          f"all-vs-best, {args.seconds:g} s contests, {workers} {args.evaluator} workers")
    with tempfile.TemporaryDirectory() as tmp, evaluator:
        out = args.out or Path(tmp) / "run"
        started = time.perf_counter()
        run = evolve(config, out, evaluator=evaluator, progress=Lines())
        wall = time.perf_counter() - started
        metrics = run.metrics
    rate = contest_rate(metrics)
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


def make(kind: str, args: argparse.Namespace):
    """The evaluator of --evaluator."""
    if kind == "ray":
        from bestiary.cluster import RayEvaluator

        return RayEvaluator(args.address)
    return ProcessEvaluator(args.workers or os.cpu_count())


def contest_rate(metrics: list[dict]) -> float:
    """Contests per second of generations 1+ (generation 0 may be redrawn several times)."""
    later = metrics[1:] or metrics
    seconds = sum(m["wall_seconds"] for m in later)
    return sum(m["contests"] for m in later) / seconds if seconds else float("nan")


def round_trip_ms(evaluator, jobs: int = 400) -> float:
    """Milliseconds per job of a batch of empty jobs (the pool sends one job a message, Ray chunks)."""
    batch = [Check(Genome((Node((0.1 + i * 1e-4, 0.1, 0.1)),)), None) for i in range(jobs)]
    evaluator.evaluate(batch[:20])  # workers started
    started = time.perf_counter()
    evaluator.evaluate(batch)
    return (time.perf_counter() - started) / jobs * 1e3


def compare(args: argparse.Namespace) -> None:
    """Seeds 0..N-1 on the process pool and on Ray, interleaved; Ray's rate over the pool's."""
    import statistics

    started = time.perf_counter()
    evaluators = {"process": ProcessEvaluator(args.workers or os.cpu_count()), "ray": make("ray", args)}
    print(f"compare: {args.species} x {args.population}, {args.generations} generations, {args.seconds:g} s "
          f"contests; {evaluators['process'].workers} pool workers, {evaluators['ray'].cpus()} Ray CPUs "
          f"(Ray up in {time.perf_counter() - started:.1f} s)")
    rates: dict[str, list[float]] = {"process": [], "ray": []}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.compare):
            order = ["process", "ray"] if seed % 2 == 0 else ["ray", "process"]
            for kind in order:
                run = evolve(run_config(args, seed, pattern="all-vs-best"), Path(tmp) / f"{kind}-{seed}",
                             evaluator=evaluators[kind])
                rates[kind].append(contest_rate(run.metrics))
                print(f"  seed {seed} {kind:>7}: {rates[kind][-1]:6.2f} contests/s "
                      f"({sum(m['contests'] for m in run.metrics)} contests)", flush=True)
    ratios = [r / p for r, p in zip(rates["ray"], rates["process"])]
    print(f"Ray / pool contests per second: median {statistics.median(ratios):.3f} "
          f"(per seed: {', '.join(f'{x:.3f}' for x in ratios)})")
    for kind, evaluator in evaluators.items():
        evaluator.function = crashed  # an importable job function doing no work
        print(f"round trip of an empty job, {kind:>7}: {round_trip_ms(evaluator):.2f} ms")
    for evaluator in evaluators.values():
        evaluator.close()


if __name__ == "__main__":
    main()
