"""The outcome of co-evolution (issue 10 item 4): per seed, did the species reach the cube, did
the lead change hands, how far did the arms race climb, and how good are the champions?

Two species, all vs. best, for several seeds (optionally with and without a hall of fame), each
run then analysed (`bestiary.analysis.analyze`, cached in the run directory). Per run it prints:

- reach: the first generation at which each species' best distance to the cube (species_metrics'
  best_distance, the nearest any member came to the cube's centre in a contest that stood) is
  within 0.1 m of the cube's surface, i.e. at most CUBE_EDGE / 2 + 0.1 = 0.35 m ("-": never);
- leads: how often the lead changes hands, the leader of a generation being the species whose
  best has the higher fitness (the two bests meet in all vs. best; a tie keeps the last leader);
- dominance: the number of dominance-tournament levels (the highest level reached) and who holds
  the top one, e.g. "7 (B, gen 12)";
- panel: each species' champion of the last generation, its mean fitness against the reference
  panel (the example creatures), and the best such score of any generation's champion.

The default size, 2 x 100 for 40 generations with 8 s contests and seeds 0 and 1, is sized to
fit in about an hour on this project's 2-core machine, from measured costs: the paper's full run
played 27,612 evolved contests of 8 s in 42 min on 2 workers (0.09 s a contest), so a seed's
40 x 199 = 7,960 contests of evolution take about 12 min and its analysis (CIAO 40 x 40 pairs
from both sides, 3,200 contests, and 80 champions x 6 panel members x 2 sides, 960) about 6 min;
creatures that grow and push the cube cost up to 3 times more late in a run (README), so expect
30 min a seed at most. Runs are kept with --out (one directory per seed and hall size,
seed{S}-k{K}); a complete run there is reused and an incomplete one resumed, and the analysis
cache makes a repeated call nearly free.

    python benchmarks/outcome.py                                   # about an hour
    python benchmarks/outcome.py --population 10 --generations 8 --seeds 0 1 --seconds 4
    python benchmarks/outcome.py --population 20 --generations 15 --seconds 4 --seeds 0 1 \\
        --hall-of-fame 0 3 --out runs/hof                          # with and without a hall of 3
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from _common import add_delegated, add_run_options, delegate, evolved, run_config

from bestiary import analyze
from bestiary.tasks.cube import CUBE_EDGE
from bestiary.viz.plot import SPECIES_NAMES

REACH = CUBE_EDGE / 2 + 0.1  # m from the cube's centre: within 0.1 m of a face


def first_reach(metrics: Sequence[dict[str, Any]], species: int, reach: float = REACH) -> int | None:
    """The first generation whose best distance of `species` is within `reach` of the cube's
    centre (None: never)."""
    return next((m["generation"] for m in metrics
                 if m["best_distance"][species] is not None and m["best_distance"][species] <= reach), None)


def lead_changes(metrics: Sequence[dict[str, Any]]) -> int:
    """How often the species with the fittest best changes (a tie keeps the last leader)."""
    changes, leader = 0, None
    for m in metrics:
        fitness = m["best_fitness"]
        top = max(fitness)
        now = fitness.index(top) if fitness.count(top) == 1 else leader
        if leader is not None and now != leader:
            changes += 1
        leader = now
    return changes


def run_once(config: Any, out: Path, every: int, workers: int) -> tuple[Any, Any, str]:
    """Evolve (or reuse, or resume) the run at `out`, then analyse it; (run, analysis, how long
    this took, saying when the run was reused)."""
    started = time.perf_counter()
    run, reused = evolved(config, out)
    result = analyze(run, every=every, workers=workers)
    print(file=sys.stderr)
    took = f"{time.perf_counter() - started:.0f} s"
    return run, result, f"{took} (run reused, {result.played} analysis contests played)" if reused else took


def report(seed: int, k: int, run: Any, result: Any, took: str) -> list[str]:
    """The lines of one run: per species reach and panel scores, then leads and dominance."""
    metrics = run.metrics
    levels = result.dominance
    top = f"{len(levels)} ({SPECIES_NAMES[levels[-1].species]}, gen {levels[-1].generation})" if levels else "0"
    lines = [f"seed {seed}, hall of fame {k}: {sum(m['contests'] for m in metrics)} contests, {took}; "
             f"lead changes {lead_changes(metrics)}, dominance levels {top}"]
    for row, s in enumerate(result.panel.species):
        reach = first_reach(metrics, s)
        scores = result.panel.scores[row]
        best = max(range(len(scores)), key=scores.__getitem__)
        lines.append(f"  {SPECIES_NAMES[s]}: reaches the cube at gen {'-' if reach is None else reach}, "
                     f"best distance {metrics[-1]['best_distance'][s]:.3f} m at the end; panel score of the "
                     f"last champion {scores[-1]:.3f}, best {scores[best]:.3f} (gen {result.panel.generations[best]})")
    return lines


def main() -> None:
    if delegate("--progress", "_progress") or delegate("--strategies", "_strategies"):
        return
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_delegated(parser, '--progress', "progress: each species' best distance to the cube per generation, three seeds of 2 x 60")
    add_delegated(parser, '--strategies', "what evolved in stored runs: strategies, lead changes, adaptive champions")
    add_run_options(parser, population=100, generations=40)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--hall-of-fame", type=int, nargs="+", default=[0], metavar="K",
                        help="hall-of-fame sizes to run each seed with (0: none)")
    parser.add_argument("--every", type=int, default=1, help="analyse every K-th generation's champions")
    parser.add_argument("--out", type=Path, help="keep the runs here (seed{S}-k{K}); reused when complete")
    args = parser.parse_args()
    if args.progress:
        parser.error("--progress: give it as the first argument")
    if args.species != 2:
        parser.error("--species: the analyses compare two species; use 2")
    print(f"outcome: 2 species x {args.population}, {args.generations} generations, all-vs-best, "
          f"{args.seconds:g} s contests, seeds {' '.join(map(str, args.seeds))}, hall of fame "
          f"{' '.join(map(str, args.hall_of_fame))}, analysed every {args.every}; reach = best distance "
          f"<= {REACH:.2f} m from the cube's centre")
    rows: list[tuple[int, int, Any, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out or Path(tmp)
        for seed in args.seeds:
            for k in args.hall_of_fame:
                config = run_config(args, seed, hall_of_fame=k)
                run, result, took = run_once(config, root / f"seed{seed}-k{k}", args.every, args.workers)
                print("\n".join(report(seed, k, run, result, took)), flush=True)
                rows.append((seed, k, run.metrics, result))
    print("\nseed  hall  levels  leads  reach A  reach B  panel A last/best  panel B last/best")
    for seed, k, metrics, result in rows:
        reach = [first_reach(metrics, s) for s in (0, 1)]
        panel = [f"{scores[-1]:.3f}/{max(scores):.3f}" for scores in result.panel.scores]
        print(f"{seed:>4}  {k:>4}  {len(result.dominance):>6}  {lead_changes(metrics):>5}  "
              + "  ".join(f"{'-' if r is None else r:>7}" for r in reach)
              + f"  {panel[0]:>17}  {panel[1]:>17}")


if __name__ == "__main__":
    main()
