"""What evolved, generation by generation: each species' strategy timeline and the lead changes
between two species, with what beat what (the paper's §7.3 in the tools).

A champion's strategies in a generation come from the contests the run itself played in that
generation (run.db's behaviour descriptors, named by `bestiary.analysis.strategy`): a strategy
is the champion's when it shows in at least half of them (`SHARE`), so one odd contest does not
relabel a champion. No contest is replayed.

The lead at a generation belongs to the species whose champion beat the other's champion of the
same generation (the diagonal of the CIAO matrix: more wins than losses over both sides and every
start); a draw leaves the lead where it was. A lead change names what each champion did in those
very contests (`pair_strategies`: a strategy held in at least SHARE of them): "B's push the
opponent beats A's reach from generation 37", and is a counter-strategy when the new leader's
strategies differ from those its champion showed when it last lost the lead.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from bestiary.analysis.strategy import strategies
from bestiary.trial import Behaviour
from bestiary.viz.plot import SPECIES_NAMES

SHARE = 0.5  # a strategy is the champion's when its rule holds in at least this share of its contests
NONE = "no named strategy"
NEVER = "never touched the cube"  # strategy.strategies' name for a creature that followed no rule, untouched
UNSEEN = "no scored contest"  # its opponents disqualified or its contests cut (or no descriptors stored)


@dataclass(frozen=True)
class Point:
    """One species' champion in one generation: its index, its strategies (the rules that held in
    at least SHARE of its `contests` that generation), and those contests' count."""

    generation: int
    species: int
    index: int
    strategies: tuple[str, ...]
    contests: int

    @property
    def label(self) -> str:
        """The strategies in words ("fall forward + cover"), NONE, or UNSEEN without a contest."""
        return label(self.strategies, self.contests)


@dataclass(frozen=True)
class LeadChange:
    """From `generation` on, `leader`'s champion beats the other's: each side's strategies then,
    and whether the leader's differ from those it showed when it last lost the lead."""

    generation: int
    leader: int
    leader_strategies: str
    beaten_strategies: str
    counter: bool

    def sentence(self) -> str:
        """"B's push the opponent beats A's reach from generation 37"."""
        won, lost = SPECIES_NAMES[self.leader], SPECIES_NAMES[1 - self.leader]
        new = " (a new strategy)" if self.counter else ""
        return (f"{won}'s {self.leader_strategies} beats {lost}'s {self.beaten_strategies} "
                f"from generation {self.generation}{new}")


def held(seen: Sequence[tuple[str, ...]]) -> tuple[str, ...]:
    """The strategies that hold in at least SHARE of the contests whose strategies are `seen`
    (never touching the cube gives way when it touched the cube in enough of them too)."""
    names = dict.fromkeys(n for labels in seen for n in labels)
    kept = tuple(n for n in names if sum(n in labels for labels in seen) >= SHARE * len(seen))
    return tuple(n for n in kept if n != NEVER) if len(kept) > 1 else kept


def label(names: Sequence[str], contests: int) -> str:
    """Strategies in words ("fall forward + cover"), NONE, or UNSEEN without a scored contest."""
    return " + ".join(names) if names else NONE if contests else UNSEEN


def pair_strategies(results: Sequence[Any]) -> tuple[str, str]:
    """What each of two creatures did over their contests (ContestResults in Referee.results
    order: the first creature as side a, then as side b, per start), in words."""
    seen: tuple[list[tuple[str, ...]], list[tuple[str, ...]]] = ([], [])
    for k, result in enumerate(results):
        if not result.behaviour:
            continue
        for creature in (0, 1):
            side = creature if k % 2 == 0 else 1 - creature
            seen[creature].append(strategies(result.behaviour[side], result.distance[side]))
    return label(held(seen[0]), len(seen[0])), label(held(seen[1]), len(seen[1]))


def champion_strategies(rows: Sequence[dict[str, Any]], species: int, index: int) -> tuple[tuple[str, ...], int]:
    """(the strategies, the contest count) of one member from a generation's contest rows: each
    row it played (as side a, or as side b of its own generation) with behaviour recorded."""
    seen: list[tuple[str, ...]] = []
    for row in rows:
        for side in "ab":
            if row[f"species_{side}"] != species or row[f"index_{side}"] != index:
                continue
            if side == "b" and row.get("generation_b") is not None:
                continue
            described = row.get(f"behaviour_{side}")
            if row.get("cut") or not described:
                continue
            distance = row[f"distance_{side}"]
            seen.append(strategies(Behaviour(**json.loads(described)),
                                   float("inf") if distance is None else float(distance)))
    return held(seen), len(seen)


def timeline(run: Any, species: int) -> tuple[Point, ...]:
    """The strategy timeline of one species of a run (a Run or its directory): one Point per
    complete generation."""
    from bestiary.analysis.arms import _open

    run = _open(run)
    points = []
    for m in run.metrics:
        g = m["generation"]
        index = m["best_index"][species]
        names, count = champion_strategies(run.contests(g), species, index)
        points.append(Point(g, species, index, names, count))
    return tuple(points)


def lead_changes(margin: Sequence[Sequence[int]], generations: Sequence[int],
                 did: Sequence[tuple[str, str]], species: tuple[int, int] = (0, 1)) -> tuple[LeadChange, ...]:
    """The lead changes along the CIAO diagonal (`margin[i][i]` > 0: species[0]'s champion of
    generations[i] beat species[1]'s), named with what each champion did in those contests
    (`did[i]`: species[0]'s strategies, species[1]'s, in words: `pair_strategies`)."""
    changes: list[LeadChange] = []
    leader: int | None = None
    lost_with: dict[int, str] = {}  # a species' strategies when it last lost the lead
    for i, g in enumerate(generations):
        m = margin[i][i]
        now = leader if m == 0 else (species[0] if m > 0 else species[1])
        if now is None or now == leader:
            continue
        other = species[1] if now == species[0] else species[0]
        mine, theirs = did[i] if now == species[0] else did[i][::-1]
        if leader is not None:
            lost_with[other] = theirs
        counter = now in lost_with and lost_with[now] != mine
        changes.append(LeadChange(g, now, mine, theirs, counter))
        leader = now
    return tuple(changes)


def summary(timelines: Sequence[Sequence[Point]]) -> dict[str, dict[str, Any]]:
    """Per strategy: the generation each species' champion first showed it and in how many
    generations it did ({name: {"A": {"first": g, "generations": n}, ...}})."""
    out: dict[str, dict[str, Any]] = {}
    for points in timelines:
        for p in points:
            for name in p.strategies or (p.label,):
                entry = out.setdefault(name, {}).setdefault(SPECIES_NAMES[p.species], {"first": p.generation, "generations": 0})
                entry["generations"] += 1
    return out
