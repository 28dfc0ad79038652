"""Does what evolved depend on the timestep? Champions of stored runs replayed at the run's
physics step dt, at dt/2, dt/4 and dt/8, the brains' clock unchanged (ContestConfig.control_timestep).

    python benchmarks/convergence.py RUN [RUN ...] [--champions 6] [--workers 2] [--no-floor] [--jitters K]

For each run, the champions (fittest members) of `--champions` generations spread evenly over
it (generation 0 excluded) replay the run's own trial (walk and swim: alone; the cube: the two
species' champions of a generation against each other) at each step. Per task it prints:

- the median relative change of the task's score between dt and dt/4, |s(dt) - s(dt/4)| / s(dt/4)
  (target <= 10 %), and the same between dt/2 and dt/4;
- the worst advantage at dt, s(dt) / s(dt/4) for a score where more is better (walk, swim:
  distance travelled), s(dt/4) / s(dt) for the cube's distance, where less is better (target
  <= 1.25: no champion does more than a quarter better at the coarse step);
- for the cube, among the pairs clearly decided at dt/4 (|fa - fb| > 0.1), the share whose
  winner is the same at dt (target >= 90 %);
- the floor: the median relative change between dt/4 and dt/8, where the step's own error is
  small. A champion whose score is chaotic (the best of a population on one deterministic
  trial, a gait a perturbation at round-off level sends elsewhere) changes this much whatever
  the integrator: the figures above cannot be expected to fall below it (`--no-floor` skips
  the dt/8 replays, the costliest).

A creature disqualified at one step but not at another is listed and counted as a change of
100 %. With `--jitters K` every trial is played from K seeded jitters of the start
(`ContestConfig.placement_seed`: for walk and swim a turn about the vertical, a symmetry of the
task) and the scores and fitnesses are averaged over them, which takes the luck of one
trajectory out of the comparison. Each replay is a deterministic contest, so the figures are too.
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

from bestiary import contest as C
from bestiary import tasks
from bestiary.evolution.run import open_run
from bestiary.genome.model import Genome

FACTORS = (1, 2, 4, 8)  # dt, dt/2, dt/4 and the floor's dt/8
DECIDED = 0.1  # |fa - fb| at dt/4 above which a cube contest is clearly decided


@dataclass(frozen=True)
class Case:
    """One champion (or champion pair) of one generation of one run."""

    run: str
    task: str
    generation: int
    genomes: tuple[Genome, ...]
    config: C.ContestConfig


def cases(run_dir: str, champions: int) -> list[Case]:
    """The champions of `champions` generations spread evenly over a stored run."""
    run = open_run(run_dir)
    last = run.generations - 1
    picks = sorted({max(1, round(last * (k + 1) / champions)) for k in range(champions)}) if last > 0 else [0]
    config = replace(run.config.contest, task=run.config.task)
    species = min(run.config.species, 2) if config.task == "cube" else 1
    out = []
    for g in picks:
        genomes = tuple(run.best(g, s) for s in range(species))
        out.append(Case(run_dir, config.task, g, genomes, config))
    return out


def play(case: Case, factor: int, seed: int | None = None) -> C.ContestResult:
    """The case's trial at the run's step / factor, from the paper's start (seed None) or a
    seeded jitter of it (ContestConfig.placement_seed)."""
    config = replace(case.config, timestep=case.config.timestep / factor, placement_seed=seed)
    if len(case.genomes) == 2:
        return C.contest(case.genomes[0], case.genomes[1], config)
    return C.solo(case.genomes[0], config)


def _play(job: tuple[Case, int, int | None]) -> C.ContestResult:
    return play(*job)


@dataclass(frozen=True)
class Outcome:
    """A case at one step, over its starts: each creature's mean score (None if it was never
    scored) and mean fitness."""

    scores: tuple[float | None, ...]
    fitness: tuple[float, ...]

    @staticmethod
    def of(results: list[C.ContestResult], creatures: int) -> Outcome:
        scores = []
        for k in range(creatures):
            got = [_score(r, k) for r in results]
            kept = [x for x in got if x is not None]
            scores.append(statistics.fmean(kept) if kept else None)
        fitness = tuple(statistics.fmean(r.fitness[k] for r in results) for k in range(creatures))
        return Outcome(tuple(scores), fitness)


def _score(result: C.ContestResult, k: int) -> float | None:
    """Creature k's score, or None when it was disqualified or not scored."""
    if result.disqualified[k] is not None or not result.ended.scored:
        return None
    value = result.distance[k]
    return value if math.isfinite(value) else None


def _change(a: float | None, b: float | None) -> float:
    """Relative change of a against the reference b (1 when only one of them exists)."""
    if a is None and b is None:
        return 0.0
    if a is None or b is None:
        return 1.0
    return abs(a - b) / max(abs(b), 1e-9)


def _advantage(at_dt: float | None, fine: float | None, lower_is_better: bool) -> float:
    """How much better the score is at dt than at dt/4 (1: the same)."""
    if at_dt is None or fine is None:
        return 1.0 if at_dt is None else math.inf
    if lower_is_better:
        return fine / max(at_dt, 1e-9)
    return at_dt / max(fine, 1e-9)


def _show(x: float | None) -> str:
    return "  dq  " if x is None else f"{x:6.3f}"


def report(all_cases: list[Case], results: dict[tuple[int, int], Outcome],
           factors: tuple[int, ...] = FACTORS) -> dict[str, dict[str, float]]:  # fmt: skip
    """Print the per-case table and each task's figures; return the figures by task."""
    by_task: dict[str, list[int]] = defaultdict(list)
    for i, case in enumerate(all_cases):
        by_task[case.task].append(i)
    figures = {}
    for task, indices in by_task.items():
        kind = tasks.get(task).score_kind
        low = kind.lower_is_better
        steps = " / ".join("dt" if f == 1 else f"dt/{f}" for f in factors)
        print(f"\n{task}: {kind.title}, at {steps} (dt = the run's step)")
        changes, halves, floors, advantages, kept, decided = [], [], [], [], 0, 0
        runs = sorted({all_cases[i].run for i in indices})
        for i in indices:
            case = all_cases[i]
            r = [results[(i, f)] for f in factors]
            for k in range(len(case.genomes)):
                s = [x.scores[k] for x in r]
                changes.append(_change(s[0], s[2]))
                halves.append(_change(s[1], s[2]))
                if len(s) > 3:
                    floors.append(_change(s[2], s[3]))
                advantages.append(_advantage(s[0], s[2], low))
                side = "" if len(case.genomes) == 1 else " AB"[k + 1]
                print(f"  {case.run} gen {case.generation:>3}{side}: " + " ".join(_show(x) for x in s)
                      + f"  change {changes[-1]:6.1%}  advantage at dt x{advantages[-1]:.3f}")
            if len(case.genomes) == 2:
                fine = r[2].fitness
                if abs(fine[0] - fine[1]) > DECIDED:
                    decided += 1
                    kept += (r[0].fitness[0] > r[0].fitness[1]) == (fine[0] > fine[1])
        ordered = sorted(advantages)
        figures[task] = {"median_change": statistics.median(changes), "median_change_half": statistics.median(halves),
                         "worst_advantage": ordered[-1],
                         "advantage_p90": ordered[min(len(ordered) - 1, int(0.9 * len(ordered)))]}  # fmt: skip
        floor = ""
        if floors:
            figures[task]["floor"] = statistics.median(floors)
            floor = f"; the floor, dt/4 vs dt/8: {figures[task]['floor']:.1%}"
        print(f"{task} ({len(runs)} runs, {len(changes)} creatures): median change dt vs dt/4 "
              f"{figures[task]['median_change']:.1%} (target <= 10 %), dt/2 vs dt/4 {figures[task]['median_change_half']:.1%}; "
              f"worst advantage at dt x{figures[task]['worst_advantage']:.3f} (target <= 1.25; 90th percentile "
              f"x{figures[task]['advantage_p90']:.3f}){floor}")
        if decided:
            figures[task]["winners_kept"] = kept / decided
            print(f"  winners of the {decided} pairs clearly decided at dt/4 (|fa - fb| > {DECIDED:g}) the same at dt: "
                  f"{kept} = {kept / decided:.0%} (target >= 90 %)")
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="stored run directories (any task)")
    parser.add_argument("--champions", type=int, default=6, help="generations per run whose champions replay")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-floor", action="store_true", help="skip the dt/8 replays (and the floor)")
    parser.add_argument("--jitters", type=int, default=0,
                        help="K > 0: each trial from K seeded jitters of the start instead of the paper's own, scores averaged")
    args = parser.parse_args()
    factors = FACTORS[:3] if args.no_floor else FACTORS
    seeds: tuple[int | None, ...] = tuple(range(1, args.jitters + 1)) if args.jitters > 0 else (None,)
    all_cases = [c for run in args.runs for c in cases(run, args.champions)]
    jobs = [(i, f, seed) for i in range(len(all_cases)) for f in factors for seed in seeds]
    starts = f"{len(seeds)} jittered starts" if args.jitters > 0 else "the paper's start"
    print(f"{len(all_cases)} champion trials of {len(args.runs)} runs, each at "
          + ", ".join("dt" if f == 1 else f"dt/{f}" for f in factors) + f", from {starts} ({len(jobs)} trials)",
          flush=True)
    with ProcessPoolExecutor(args.workers) as pool:  # the slowest first, so that the pool ends together
        order = sorted(range(len(jobs)), key=lambda j: -jobs[j][1])
        played = dict(zip(order, pool.map(_play, [(all_cases[jobs[j][0]], *jobs[j][1:]) for j in order], chunksize=1)))
    grouped: dict[tuple[int, int], list[C.ContestResult]] = defaultdict(list)
    for j, (i, f, _) in enumerate(jobs):
        grouped[(i, f)].append(played[j])
    report(all_cases, {key: Outcome.of(found, len(all_cases[key[0]].genomes)) for key, found in grouped.items()}, factors)


if __name__ == "__main__":
    main()
