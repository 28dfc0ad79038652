"""One generation of a run: its evaluation on an evaluator, its scoring, and its rows for run.db.

Each generation: check the viability of members not yet checked (zero fitness, no contest,
for those that fail); pair the viable ones by the competition pattern; play the contests on
the evaluator; cut the slowest `straggler_fraction` of them by deterministic cost, and any that
hit `contest_max_cost`; score. (The driver, `bestiary.evolution.run`, then writes the generation
in one transaction and breeds the next.)

The task (`RunConfig.task`, bestiary.tasks) decides what a trial is; with the "solo" pattern
(the tasks of one creature: walking, swimming) each eligible individual has one trial alone, and
a species' best score (metrics' best_distance) is the best of its task's score: the smallest
distance to the cube, the longest distance walked or swum.

Hall of fame (`RunConfig.hall_of_fame` = K, see `patterns`): from generation 1 on, every eligible
member also meets (or, with `hall_of_fame_only`, only meets) K champions drawn from the best of
the other species' earlier generations, as read back from run.db (species_metrics' best_index),
so a resumed run has the very hall an uninterrupted one had. Those contests are the last batch
of a generation, recorded with the champion's generation in `generation_b`, and count for the
member only.

Fitness (paper §2, §3): the mean of an individual's counted contest fitnesses (see `patterns`),
zero when it is not viable, was disqualified in any contest (a physics blow-up or the like),
played a counted contest that was cut, or had no opponent.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

from bestiary import tasks
from bestiary.compute import Check, Evaluator, Match, stragglers
from bestiary.contest import Ended
from bestiary.evolution.config import RunConfig
from bestiary.evolution.patterns import Outcome, Pairing, Pattern, Schedule, hall_of_fame, score
from bestiary.evolution.population import Individual, Purpose, Standing, initial_population, redraw, stream
from bestiary.evolution.reproduce import rank, survivor_count
from bestiary.genome.model import Genome
from bestiary.store import Store, encode_genome


class Progress:
    """Receives a run's events (the CLI draws progress bars from them); these do nothing."""

    def batch(self, generation: int, label: str, total: int) -> None:
        """A batch of `total` tasks of `generation` starts (`label` says what it is)."""

    def advance(self, done: int, total: int) -> None:
        """`done` of the current batch's `total` tasks have finished."""

    def generation(self, metrics: dict[str, Any]) -> None:
        """A generation was written; `metrics` as in Run.metrics."""



def first_generation(config: RunConfig, seeds: Sequence[Genome | None], evaluator: Evaluator,
                      progress: Progress) -> tuple[list[list[Individual]], list[dict[str, Any]], int]:
    """Generation 0, redrawn until each species has enough members of positive fitness to
    survive, for at most config.initial_rounds evaluation rounds."""
    members = [initial_population(config.seed, s, config.population, seeds[s], config.random, config.mutation)
               for s in range(config.species)]
    needed = survivor_count(config.population, config.survival)
    for round_ in range(config.initial_rounds):
        contests = evaluate(0, members, config, evaluator, progress, round_)
        if round_ + 1 == config.initial_rounds:
            break
        replaced = [redraw(members[s], config.seed, s, round_ + 1, needed, seeds[s], config.random,
                           config.mutation) for s in range(config.species)]
        if not any(replaced):
            break
    return members, contests, round_ + 1


class Hall:
    """The hall of fame of a run: per species, the stored best (index, genome) of each generation
    written so far; empty when the run has none (config.hall_of_fame = 0)."""

    def __init__(self, config: RunConfig) -> None:
        self.size = config.hall_of_fame
        self.champions: list[list[tuple[int, Genome]]] = [[] for _ in range(config.species)]

    def add(self, store: Store, generation: int) -> None:
        """Enter the stored best of each species in `generation` (the next one not yet in)."""
        if not self.size:
            return
        for row in store.table("species_metrics", generation):
            best = row["best_index"]
            self.champions[row["species"]].append((best, store.genome(generation, row["species"], best)))

    def genome(self, species: int, generation: int) -> Genome:
        return self.champions[species][generation][1]

    def pairings(self, generation: int, eligible: list[list[int]], seed: int) -> list[Pairing]:
        """This generation's hall-of-fame contests (none without a hall or before generation 1)."""
        if not self.size or not self.champions[0]:
            return []
        best = [[index for index, _ in species] for species in self.champions]
        rngs = [stream(seed, generation, s, Purpose.HALL) for s in range(len(eligible))]
        return hall_of_fame(eligible, best, self.size, rngs)


def evaluate(generation: int, members: list[list[Individual]], config: RunConfig, evaluator: Evaluator,
              progress: Progress, round_: int, hall: Hall | None = None) -> list[dict[str, Any]]:
    """Evaluate one generation in place (fitness, reason, ...); returns its contest records."""
    cc = config.contest_config
    unchecked = [m for species in members for m in species if m.viable is None]
    if unchecked:
        progress.batch(generation, "viability", len(unchecked))
        for m, checked in zip(unchecked, evaluator.evaluate([Check(m.genome, cc) for m in unchecked],
                                                            progress.advance)):
            m.viable, m.viability, m.parts = checked.reason is None, checked.reason, checked.parts

    eligible = [[i for i, m in enumerate(species) if m.viable] for species in members]
    hall_pairings = hall.pairings(generation, eligible, config.seed) if hall is not None else []
    schedule = Schedule(config.pattern, eligible,
                        stream(config.seed, generation, 0, Purpose.PAIRING, round_), config.opponents)
    played: list[tuple[Pairing, Any, bool, int]] = []  # pairing, result, cut, batch

    def play(pairings: list[Pairing], label: str) -> list[Outcome]:
        """Play one batch, cut its stragglers and record it; the outcomes in its order."""
        if round_:
            label += f" (redraw {round_})"
        progress.batch(generation, label, len(pairings))
        jobs = [Match(members[p.a[0]][p.a[1]].genome, _side_b(p, members, hall), cc) for p in pairings]
        results = evaluator.evaluate(jobs, progress.advance)
        slow = set(stragglers([r.cost for r in results], config.straggler_fraction))
        batch = played[-1][3] + 1 if played else 0
        outcomes = []
        for k, (p, r) in enumerate(zip(pairings, results)):
            cut = k in slow or r.ended is Ended.CUT
            played.append((p, r, cut, batch))
            standing = [0.0 if r.disqualified[side] is not None else r.fitness[side] for side in (0, 1)]
            outcomes.append(Outcome((standing[0], standing[1]), valid=not cut))
        return outcomes

    outcomes: list[Outcome] = []
    rounds = 0
    while not (hall_pairings and config.hall_of_fame_only) and (pairings := schedule.next_batch(outcomes)):
        rounds += 1
        outcomes = play(pairings, {Pattern.TOURNAMENT: f"tournament round {rounds}",
                                   Pattern.SOLO: "solo trials"}.get(config.pattern, "contests"))
    if hall_pairings:
        play(hall_pairings, "hall of fame")

    disqualified: dict[tuple[int, int], str] = {}
    cut_sides: set[tuple[int, int]] = set()
    counted: dict[tuple[int, int], int] = {}
    for p, r, cut, _ in played:
        for side, who in enumerate((p.a, p.b)):
            if who is None or (side and p.b_generation is not None):  # no side b, or an earlier champion
                continue
            if r.disqualified[side] is not None:
                disqualified.setdefault(who, r.disqualified[side])
            elif cut and p.counts[side]:
                cut_sides.add(who)
            if p.counts[side]:
                counted[who] = counted.get(who, 0) + 1
    fitness = score([p for p, *_ in played], [r.fitness for _, r, *_ in played],
                    set(disqualified) | cut_sides)
    for s, species in enumerate(members):
        for i, m in enumerate(species):
            who = (s, i)
            m.contests = counted.get(who, 0)
            m.fitness = fitness.get(who, 0.0)
            if not m.viable:
                m.standing, m.reason = Standing.NOT_VIABLE, m.viability
            elif who in disqualified:
                m.standing, m.reason = Standing.DISQUALIFIED, disqualified[who]
            elif who in cut_sides:
                m.standing, m.reason = Standing.CUT, None
            elif who not in fitness:
                m.standing, m.reason = Standing.NO_OPPONENT, None
            else:
                m.standing, m.reason = None, None

    return [_contest_row(generation, n, p, r, cut, b) for n, (p, r, cut, b) in enumerate(played)]


def _side_b(p: Pairing, members: list[list[Individual]], hall: Hall | None) -> Genome | None:
    """The genome of a pairing's side b: a member, an earlier generation's champion, or None."""
    if p.b is None:
        return None
    if p.b_generation is not None:
        assert hall is not None
        return hall.genome(p.b[0], p.b_generation)
    return members[p.b[0]][p.b[1]].genome


def _contest_row(generation: int, number: int, p: Pairing, r: Any, cut: bool, batch: int) -> dict[str, Any]:
    return {
        "generation": generation, "number": number, "batch": batch,
        "species_a": p.a[0], "index_a": p.a[1],
        "species_b": None if p.b is None else p.b[0], "index_b": None if p.b is None else p.b[1],
        "counts_a": int(p.counts[0]), "counts_b": int(p.counts[1]),
        "fitness_a": float(r.fitness[0]), "fitness_b": float(r.fitness[1]),
        "distance_a": _real(r.distance[0]), "distance_b": _real(r.distance[1]),
        "disqualified_a": r.disqualified[0], "disqualified_b": r.disqualified[1],
        "ended": r.ended, "cost": int(r.cost), "steps": int(r.steps), "sim_time": float(r.sim_time),
        "cut": int(cut), "generation_b": p.b_generation,
        **{f"behaviour_{side}": json.dumps(asdict(b), allow_nan=False)
           for side, b in zip("ab", getattr(r, "behaviour", ()))},
    }


def _real(value: Any) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def generation_rows(generation: int, members: list[list[Individual]], contests: list[dict[str, Any]], rounds: int,
          wall_seconds: float, task: str = tasks.DEFAULT,
          ) -> tuple[dict[str, Any], list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """The rows of one evaluated generation for Store.write_generation (best_distance: the best
    of the task's scores)."""
    kind = tasks.get(task).score_kind
    individuals = [
        {"generation": generation, "species": s, "idx": i, "genome": encode_genome(m.genome),
         "operator": m.operator, "parent_a": m.parents[0], "parent_b": m.parents[1],
         "fitness": float(m.fitness), "viable": int(bool(m.viable)), "standing": m.standing, "reason": m.reason,
         "parts": m.parts, "contests": m.contests}
        for s, species in enumerate(members) for i, m in enumerate(species)]
    species_rows = []
    for s, species in enumerate(members):
        best = rank([m.fitness for m in species])[0]
        distances = [c[f"distance_{side}"] for c in contests for side in "ab"
                     if c[f"species_{side}"] == s and (side == "a" or c["generation_b"] is None) and not c["cut"] and c[f"disqualified_{side}"] is None
                     and c[f"distance_{side}"] is not None]
        parts = [m.parts for m in species if m.viable and m.parts is not None]
        species_rows.append({
            "generation": generation, "species": s, "best_index": best,
            "best_fitness": float(species[best].fitness),
            "best_distance": kind.best(distances),
            "mean_fitness": sum(m.fitness for m in species) / len(species),
            "mean_parts": sum(parts) / len(parts) if parts else None,
            "viable": sum(bool(m.viable) for m in species),
            "disqualified": sum(m.standing is Standing.DISQUALIFIED for m in species),
            "cut": sum(m.standing is Standing.CUT for m in species),
        })
    generation_row = {"generation": generation, "complete": 1, "contests": len(contests),
                      "cut": sum(c["cut"] for c in contests), "cost": sum(c["cost"] for c in contests),
                      "rounds": rounds, "wall_seconds": wall_seconds}
    return generation_row, species_rows, individuals, contests
