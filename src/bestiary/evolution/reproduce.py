"""Selection and reproduction of one species (paper §7, §7.2).

The best `survival` fraction of a species survive unchanged; the rest of the next generation
are their offspring. Each survivor's number of offspring is proportional to its fitness,
apportioned by largest remainder (ties go to the better-ranked survivor; all-zero fitness
shares equally). Each child is made asexually (a mutated copy), by crossover or by grafting,
chosen at random with the configured ratios (40/30/30 by default); a second parent is drawn
uniformly from the other survivors. Children of matings are mutated afterwards at the reduced
rate MutationConfig.mating_scale (a multiplier of the mutation frequencies).

The next generation lists the survivors first, best first (so index 0 is the previous
generation's best, the one-to-beat of all-vs-best), then the children in survivor rank order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from bestiary.evolution.population import Individual, Operator, Purpose, stream
from bestiary.genome.model import Genome

if TYPE_CHECKING:
    from bestiary.evolution.mutate import MutationConfig

MATINGS = (Operator.ASEXUAL, Operator.CROSSOVER, Operator.GRAFT)  # in the order of RunConfig.ratios


def survivor_count(population: int, survival: float) -> int:
    """How many survive: survival * population rounded half up, kept within [1, population - 1]."""
    return max(1, min(population - 1, int(survival * population + 0.5)))


def rank(fitness: Sequence[float]) -> list[int]:
    """Indices from best to worst fitness; equal fitness keeps the lower index first."""
    return sorted(range(len(fitness)), key=lambda i: (-fitness[i], i))


def apportion(weights: Sequence[float], total: int) -> list[int]:
    """Split `total` into whole shares proportional to `weights` (largest remainder method).

    Leftover units go to the largest fractional parts; equal remainders go to the earlier
    weight. Zero or negative weights get nothing unless all are zero, when shares are equal.
    """
    w = [max(0.0, float(x)) for x in weights]
    if sum(w) <= 0:
        w = [1.0] * len(w)
    quotas = [total * x / sum(w) for x in w]
    shares = [int(q) for q in quotas]
    order = sorted(range(len(w)), key=lambda i: (-(quotas[i] - shares[i]), i))
    for i in order[: total - sum(shares)]:
        shares[i] += 1
    return shares


@dataclass(frozen=True)
class ChildPlan:
    """How one child is made: the operator and its parents (indices in the old generation)."""

    operator: Operator  # one of MATINGS
    parent_a: int
    parent_b: int | None


def plan(fitness: Sequence[float], survival: float, ratios: Sequence[float],
         rng: np.random.Generator) -> tuple[list[int], list[ChildPlan]]:
    """The survivors (best first) and a plan for every child of the next generation.

    `ratios` are the chances of asexual, crossover and graft (summing to 1).
    """
    n = len(fitness)
    survivors = rank(fitness)[: survivor_count(n, survival)]
    shares = apportion([fitness[i] for i in survivors], n - len(survivors))
    plans = []
    for position, (parent, share) in enumerate(zip(survivors, shares)):
        others = survivors[:position] + survivors[position + 1:]
        for _ in range(share):
            operator = MATINGS[int(rng.choice(len(MATINGS), p=ratios))]
            mate = None
            if operator is not Operator.ASEXUAL:
                mate = others[int(rng.integers(len(others)))] if others else parent
            plans.append(ChildPlan(operator, parent, mate))
    return survivors, plans


def make_child(child: ChildPlan, genomes: Sequence[Genome], rng: np.random.Generator,
               mutation: MutationConfig) -> Genome:
    """Carry out one plan with the genetic operators."""
    from bestiary.evolution.mate import crossover, graft
    from bestiary.evolution.mutate import mutate

    a = genomes[child.parent_a]
    if child.operator is Operator.ASEXUAL:
        return mutate(a, rng, mutation)
    if child.parent_b is None:
        raise ValueError(f"a {child.operator} child needs a second parent")
    b = genomes[child.parent_b]
    mated = crossover(a, b, rng) if child.operator is Operator.CROSSOVER else graft(a, b, rng)
    return mutate(mated, rng, mutation, rate=mutation.mating_scale) if mutation.mating_scale > 0 else mated


def next_generation(members: Sequence[Individual], *, seed: int, generation: int, species: int,
                    survival: float, ratios: Sequence[float], mutation: MutationConfig) -> list[Individual]:
    """Generation `generation` of a species, bred from its evaluated previous generation."""
    fitness = [m.fitness for m in members]
    survivors, plans = plan(fitness, survival, ratios, stream(seed, generation, species, Purpose.PLAN))
    genomes = [m.genome for m in members]
    # Viability is a function of the genome: a survivor need not be checked again.
    kept = [Individual(members[i].genome, Operator.SURVIVOR, (i, None), viable=members[i].viable,
                       viability=members[i].viability, parts=members[i].parts)
            for i in survivors]
    children = [
        Individual(make_child(p, genomes, stream(seed, generation, species, Purpose.CHILD, k),
                              mutation),
                   p.operator, (p.parent_a, p.parent_b))
        for k, p in enumerate(plans)
    ]
    return kept + children
