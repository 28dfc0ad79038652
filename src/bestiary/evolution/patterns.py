"""Competition patterns (paper §3, Figure 2): who plays whom in a generation.

Individuals are named by (species, index). With one species everyone may meet everyone; with
several, individuals meet only members of other species. Only *eligible* (viable) individuals
take part; the others have zero fitness and spend no contest.

Contests per generation for one species of N: all-vs-all (N^2 - N)/2, one random opponent
N/2, k random opponents kN/2, tournament N - 1, all-vs-best N - 1 (each rounded up for odd N).
With S > 1 species of N each: all-vs-all C(S, 2) N^2; k random k ceil(S N / 2); all-vs-best
S (S - 1) N - C(S, 2), since the bests of two species meet once. The tournament needs one species:
as the paper says, it does not apply easily to several.

Solo: no pairing at all; every eligible individual has one trial alone (a `Pairing` whose b is
None), S N trials: the pattern of the tasks that take one creature (walking, swimming), and of the
cube against its phantom. It needs one species (with nobody to meet, species would be separate
runs).

Each pattern is one entry of `RULES` (how it pairs, how many contests it expects, which species
counts it allows, how many creatures a contest takes): adding a pattern touches that table.

Each pairing says for which side its result counts (`counts`). It counts for both sides
everywhere except in all-vs-best with several species: there a species' best of the previous
generation, the one-to-beat, is scored only by its own contest against the other species' best,
so that every member of a species is scored against the same opponents; the contests it plays
as the one-to-beat count only for the challengers. An individual's fitness is the mean of its
counted contests (`score`).

all-vs-best: the one-to-beat of a species is its member at index 0, which from generation 1 on
is the previous generation's best (survivors come first, best first). Generation 0 has no
previous best: its index 0 is a random genome like the others (or the seed genome of a seeded
species). When index 0 is not eligible, the one-to-beat is an eligible member drawn at random.

Tournament: a single-elimination bracket over the eligible individuals in random order; an odd
one out in a round gets a bye drawn at random; the higher contest fitness advances (a tie goes
to side a; a disqualified side has fitness 0); a contest that was cut eliminates both sides. The bracket only
decides who plays whom: fitness is, as in every pattern, the mean over the contests played, so
those who go further are measured against stronger opponents.

Hall of fame (Rosin & Belew 1997; `RunConfig.hall_of_fame` = K): besides (or, with
`hall_of_fame_only`, instead of) the pattern's opponents, every eligible member of species s
meets K champions of earlier generations: the hall of s holds the best of each earlier
generation of every other species (of s itself when it is the only one), and K of them are
drawn without replacement from the stream of (generation, s), the same K for every member of s
so that a species' members are scored against the same opponents (all of them while the hall
holds K or fewer). A hall contest counts for the member only: the old champion is not scored
again. `hall_of_fame` makes those pairings (`Pairing.b_generation` names the champion's
generation); the generation loop keeps the hall as the stored best of each generation, so a
resumed run has the same hall. Contests per generation g: the pattern's (none with
`hall_of_fame_only` once the hall is not empty) plus S N min(K, (S - 1) g), or N min(K, g) with
one species.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence, Set
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

Who = tuple[int, int]  # (species, index)


class Pattern(StrEnum):
    """The competition patterns of §3."""

    ALL_VS_ALL = "all-vs-all"
    RANDOM = "random"  # one random opponent
    K_RANDOM = "k-random"  # k random opponents
    TOURNAMENT = "tournament"
    ALL_VS_BEST = "all-vs-best"
    SOLO = "solo"  # no opponent: each individual alone (tasks of one creature)


@dataclass(frozen=True)
class Pairing:
    """One contest to play: side a against side b (None: a alone, a solo trial), and for which
    sides the result counts. b_generation: b's generation when b is a hall-of-fame champion of an
    earlier one (b is then (species, index) in that generation); None: the current one."""

    a: Who
    b: Who | None
    counts: tuple[bool, bool] = (True, True)
    b_generation: int | None = None


@dataclass(frozen=True)
class Outcome:
    """What the patterns need of a finished contest: the two fitnesses and whether it stood
    (False when it was cut)."""

    fitness: tuple[float, float]
    valid: bool = True


class Schedule:
    """The contests of one generation, batch by batch.

    Fixed patterns have one batch; the tournament has one batch per round, each depending on
    the outcomes of the last. Call `next_batch` with the outcomes of the previous batch (in
    its order) until it returns an empty list.
    """

    def __init__(self, pattern: Pattern | str, eligible: Sequence[Sequence[int]],
                 rng: np.random.Generator, opponents: int = 1) -> None:
        self.pattern = Pattern(pattern)
        self.rule = RULES[self.pattern]
        self.eligible = [list(e) for e in eligible]
        self.rng = rng
        self.opponents = opponents
        if problem := self.rule.species_problem(self.pattern, len(self.eligible)):
            raise ValueError(f"pattern: {problem}")
        self._started = False
        self._alive: list[Who] = []
        self._last: list[Pairing] = []
        self._bye: list[Who] = []

    def next_batch(self, outcomes: Sequence[Outcome] = ()) -> list[Pairing]:
        """The next batch of pairings given the outcomes of the last (empty: the generation is
        done)."""
        if self.rule.rounds is not None:
            return self.rule.rounds(self, outcomes)
        if self._started:
            return []
        self._started = True
        assert self.rule.pair is not None
        return self.rule.pair(self.eligible, self.rng, self.opponents)

    def _tournament_round(self, outcomes: Sequence[Outcome]) -> list[Pairing]:
        if not self._started:
            self._started = True
            alive = [(0, i) for i in self.eligible[0]]
            self._alive = [alive[j] for j in self.rng.permutation(len(alive))]
        else:
            if len(outcomes) != len(self._last):
                raise ValueError(f"expected {len(self._last)} outcomes, got {len(outcomes)}")
            winners = [p.a if o.fitness[0] >= o.fitness[1] or p.b is None else p.b
                       for p, o in zip(self._last, outcomes) if o.valid]
            self._alive = self._bye + winners
        if len(self._alive) < 2:
            self._last = []
            return []
        alive = list(self._alive)
        self._bye = []
        if len(alive) % 2:
            self._bye = [alive.pop(int(self.rng.integers(len(alive))))]
        half = len(alive) // 2
        self._last = [Pairing(alive[2 * j], alive[2 * j + 1]) for j in range(half)]
        return self._last


def all_vs_all(eligible: Sequence[Sequence[int]]) -> list[Pairing]:
    """Every pair of eligible individuals (of different species when there are several)."""
    if len(eligible) == 1:
        members = list(eligible[0])
        return [Pairing((0, x), (0, y)) for j, x in enumerate(members) for y in members[j + 1:]]
    return [Pairing((s, x), (t, y))
            for s in range(len(eligible)) for t in range(s + 1, len(eligible))
            for x in eligible[s] for y in eligible[t]]


def random_opponents(eligible: Sequence[Sequence[int]], k: int, rng: np.random.Generator) -> list[Pairing]:
    """k rounds of random pairing: in each, every eligible individual plays one contest.

    The individuals are listed species after species, each species shuffled, and position i
    plays position i + M/2 of the M listed (so two members of one species never meet when
    there are several). With M odd, the one left over plays an extra random opponent. The
    same two may meet in more than one round.
    """
    pairings: list[Pairing] = []
    for _ in range(k):
        order: list[Who] = []
        for s, members in enumerate(eligible):
            order += [(s, members[j]) for j in rng.permutation(len(members))]
        half = len(order) // 2
        if len(eligible) == 1:
            # One species: shuffling it is the whole permutation; pair neighbours.
            pairs = [(order[2 * j], order[2 * j + 1]) for j in range(half)]
        else:
            pairs = [(order[j], order[j + half]) for j in range(half)]
        rest = order[2 * half:]
        for who in rest:
            others = [o for o in order if o != who and (len(eligible) == 1 or o[0] != who[0])]
            if others:
                pairs.append((who, others[int(rng.integers(len(others)))]))
        pairings += [Pairing(a, b) for a, b in pairs]
    return pairings


def all_vs_best(eligible: Sequence[Sequence[int]], rng: np.random.Generator) -> list[Pairing]:
    """Everyone plays the one-to-beat: of its own species with one species, of each other
    species with several (see the module docstring for who the one-to-beat is)."""
    best = [champion(members, rng) for members in eligible]
    if len(eligible) == 1:
        if best[0] is None:
            return []
        b = (0, best[0])
        return [Pairing((0, i), b) for i in eligible[0] if i != best[0]]
    pairings: list[Pairing] = []
    for s in range(len(eligible)):
        for t in range(len(eligible)):
            rival = best[t]
            if t == s or rival is None:
                continue
            for i in eligible[s]:
                if i == best[s] and s > t:
                    continue  # the two bests already met as (t, s)
                both = i == best[s]
                pairings.append(Pairing((s, i), (t, rival), (True, both)))
    return pairings


def solo(eligible: Sequence[Sequence[int]]) -> list[Pairing]:
    """Every eligible individual alone, species after species, in index order."""
    return [Pairing((s, i), None, (True, False)) for s, members in enumerate(eligible) for i in members]


def hall_of_fame(eligible: Sequence[Sequence[int]], best: Sequence[Sequence[int]], k: int,
                 rngs: Sequence[np.random.Generator]) -> list[Pairing]:
    """The hall-of-fame contests of a generation (see the module docstring).

    `best[t][h]`: the index of species t's best in earlier generation h (every species has the
    same number of earlier generations); rngs[s]: species s's stream for the draw. Each eligible
    member of s is side a against each of the K champions drawn for s, counted for a only.
    """
    if len(best) != len(eligible) or len({len(b) for b in best}) > 1:
        raise ValueError("hall_of_fame: best must list the same earlier generations for every species")
    pairings: list[Pairing] = []
    for s, members in enumerate(eligible):
        others = [t for t in range(len(eligible)) if t != s] or [s]
        hall = [(t, h) for t in others for h in range(len(best[t]))]
        if not hall or not members:
            continue
        drawn = sorted(hall[j] for j in rngs[s].choice(len(hall), size=min(k, len(hall)), replace=False))
        pairings += [Pairing((s, i), (t, best[t][h]), (True, False), h) for i in members for t, h in drawn]
    return pairings


def hall_contests(species: int, population: int, k: int, generation: int) -> int:
    """The hall-of-fame contests of `generation` when everyone is eligible."""
    return species * population * min(k, max(species - 1, 1) * generation)


def champion(members: Sequence[int], rng: np.random.Generator) -> int | None:
    """The one-to-beat among eligible `members`: index 0 (the previous best) if eligible, else
    one drawn at random; None if there is nobody."""
    if not members:
        return None
    if 0 in members:
        return 0
    return members[int(rng.integers(len(members)))]


def score(pairings: Sequence[Pairing], fitness: Sequence[tuple[float, float]],
          zeroed: Set[Who] = frozenset()) -> dict[Who, float]:
    """Each individual's fitness: the mean of its counted contest fitnesses, 0 for those in
    `zeroed` (cut or disqualified); individuals without a counted contest are absent."""
    total: dict[Who, float] = {}
    count: dict[Who, int] = {}
    for p, f in zip(pairings, fitness, strict=True):
        for who, value, counted in ((p.a, f[0], p.counts[0]), (p.b, f[1], p.counts[1])):
            if counted and who is not None:
                total[who] = total.get(who, 0.0) + value
                count[who] = count.get(who, 0) + 1
    return {who: 0.0 if who in zeroed else total[who] / count[who] for who in total}


def expected_contests(pattern: Pattern | str, species: int, population: int, opponents: int = 1) -> int:
    """The number of contests a generation plays when everyone is eligible (see the docstring)."""
    return RULES[Pattern(pattern)].contests(species, population, opponents)


@dataclass(frozen=True)
class Rule:
    """One competition pattern: how it pairs, what it expects, what it allows.

    pair(eligible, rng, opponents): the pairings of a one-batch pattern; rounds(schedule,
    outcomes): the next batch of a pattern played in rounds (instead of pair); contests(species,
    population, opponents): contests of a generation when everyone is eligible; max_species:
    the most species it allows (None: any), with `why` for the error; creatures: how many
    creatures a contest takes (2, or 1 for solo trials: the task must allow that many).
    """

    contests: Callable[[int, int, int], int]
    pair: Callable[[Sequence[Sequence[int]], np.random.Generator, int], list[Pairing]] | None = None
    rounds: Callable[[Schedule, Sequence[Outcome]], list[Pairing]] | None = None
    max_species: int | None = None
    why: str = ""
    creatures: int = 2

    def species_problem(self, pattern: Pattern, species: int) -> str | None:
        """Why `species` species cannot play this pattern (without the field's name), or None."""
        if self.max_species is None or species <= self.max_species:
            return None
        return f"{pattern.value!r} needs species = {self.max_species}, not {species}{self.why}"


RULES: dict[Pattern, Rule] = {
    Pattern.ALL_VS_ALL: Rule(
        contests=lambda s, n, k: n * (n - 1) // 2 if s == 1 else s * (s - 1) // 2 * n * n,
        pair=lambda eligible, rng, k: all_vs_all(eligible)),
    Pattern.RANDOM: Rule(
        contests=lambda s, n, k: -(-s * n // 2),
        pair=lambda eligible, rng, k: random_opponents(eligible, 1, rng)),
    Pattern.K_RANDOM: Rule(
        contests=lambda s, n, k: k * -(-s * n // 2),
        pair=lambda eligible, rng, k: random_opponents(eligible, k, rng)),
    Pattern.TOURNAMENT: Rule(
        contests=lambda s, n, k: n - 1,
        rounds=Schedule._tournament_round, max_species=1,
        why=" (paper §3: it does not apply easily to several species)"),
    Pattern.ALL_VS_BEST: Rule(
        contests=lambda s, n, k: n - 1 if s == 1 else s * (s - 1) * n - s * (s - 1) // 2,
        pair=lambda eligible, rng, k: all_vs_best(eligible, rng)),
    Pattern.SOLO: Rule(
        contests=lambda s, n, k: s * n,
        pair=lambda eligible, rng, k: solo(eligible), max_species=1,
        why=" (solo trials meet nobody: separate species would be separate runs)", creatures=1),
}
