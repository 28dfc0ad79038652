"""Individuals, random streams, and the initial population (paper §7).

Determinism without stored random state: every random draw of generation g for species s comes
from its own stream `stream(seed, g, s, purpose, ...)`, a fresh generator seeded with that
tuple. A resumed run therefore draws exactly what an uninterrupted one would, and no draw
depends on the order in which contests finish.

The initial population is random genomes or, for a seeded species, the seed genome followed by
mutants of it. After each evaluation round of generation 0, a species with fewer individuals of
positive fitness than will survive has its zero-fitness individuals replaced by fresh ones
(new random genomes, or new mutants of its seed) and the generation is evaluated again, for at
most `RunConfig.initial_rounds` rounds; after that the run goes on with what it has.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum, StrEnum
from typing import TYPE_CHECKING

import numpy as np

from bestiary.genome.model import Genome

if TYPE_CHECKING:
    from bestiary.evolution.mutate import MutationConfig
    from bestiary.genome.random import RandomSize


class Purpose(IntEnum):
    """What a random stream is for; part of its seed, so streams never overlap."""

    INITIAL = 0  # drawing initial genomes (with the round and the individual)
    PAIRING = 1  # the competition pattern's draws (with the evaluation round)
    PLAN = 2  # choosing operators and second parents
    CHILD = 3  # the genetic operators making one child (with the child's number)
    HALL = 4  # drawing a species' hall-of-fame opponents (patterns.hall_of_fame)


def stream(seed: int, generation: int, species: int, purpose: Purpose, *more: int) -> np.random.Generator:
    """The random generator for one purpose of one species in one generation."""
    return np.random.default_rng([seed, generation, species, int(purpose), *more])


class Operator(StrEnum):
    """How an individual came to be (str-valued: run.db stores the value)."""

    RANDOM = "random"  # a random initial genome
    SEED = "seed"  # a seed genome (or a mutant of it) in generation 0
    SURVIVOR = "survivor"  # kept from the previous generation
    ASEXUAL = "asexual"  # a mutated copy of one parent
    CROSSOVER = "crossover"  # two parents crossed over, then mutated
    GRAFT = "graft"  # two parents grafted, then mutated


OPERATORS = tuple(Operator)


class Standing(StrEnum):
    """Why an individual's fitness is zero (an individual that was scored has none); the
    detail, where there is one, is `Individual.reason`."""

    NOT_VIABLE = "not viable"  # reason: why (the viability check's words)
    DISQUALIFIED = "disqualified"  # reason: the guard or error of its first disqualification
    CUT = "cut"  # a counted contest of its was cut (over budget, or among the slowest)
    NO_OPPONENT = "no opponent"  # viable, but the pattern gave it no counted contest


@dataclass
class Individual:
    """One member of a species in one generation.

    `parents` are indices into the same species' previous generation (a survivor's is its own
    former index). The viability check fills `viable`, `viability` (the reason it is not
    viable) and `parts`; evaluation fills `fitness`, `standing` (why the fitness is zero, None
    if it was scored), `reason` (the standing's detail, if any) and `contests` (how many
    counted).
    """

    genome: Genome
    operator: Operator
    parents: tuple[int | None, int | None] = (None, None)
    viable: bool | None = None  # None until checked
    viability: str | None = None
    parts: int | None = None
    fitness: float = 0.0
    standing: Standing | None = None
    reason: str | None = None
    contests: int = 0


def initial_genome(seed: int, species: int, index: int, round_: int, seed_genome: Genome | None,
                   random_size: RandomSize, mutation: MutationConfig) -> Individual:
    """The initial individual at `index` of a species, as drawn in redraw round `round_`.

    Unseeded: a random genome. Seeded: the seed itself at index 0 (in round 0), else a mutant
    of the seed.
    """
    rng = stream(seed, 0, species, Purpose.INITIAL, round_, index)
    if seed_genome is None:
        from bestiary.genome.random import random_genome

        return Individual(random_genome(rng, random_size), Operator.RANDOM)
    if index == 0 and round_ == 0:
        return Individual(seed_genome, Operator.SEED)
    from bestiary.evolution.mutate import mutate

    return Individual(mutate(seed_genome, rng, mutation), Operator.SEED)


def initial_population(seed: int, species: int, size: int, seed_genome: Genome | None,
                       random_size: RandomSize, mutation: MutationConfig) -> list[Individual]:
    """Round 0 of a species' initial population."""
    return [initial_genome(seed, species, i, 0, seed_genome, random_size, mutation) for i in range(size)]


def redraw(members: list[Individual], seed: int, species: int, round_: int, needed: int,
           seed_genome: Genome | None, random_size: RandomSize, mutation: MutationConfig) -> int:
    """Replace, in place, the zero-fitness members if fewer than `needed` have positive
    fitness; returns how many were replaced (0 when the species already has enough)."""
    if sum(m.fitness > 0 for m in members) >= needed:
        return 0
    replaced = 0
    for i, m in enumerate(members):
        if m.fitness <= 0:
            members[i] = initial_genome(seed, species, i, round_, seed_genome, random_size, mutation)
            replaced += 1
    return replaced
