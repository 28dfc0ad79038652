"""Adaptivity, tested as the paper describes (§8: "the arm that follows the cube with its
photosensors wherever it moves"): a champion replayed with the cube started elsewhere, and
against other opponents, is adaptive when it still reaches it.

Each champion meets two opponents, the other species' champion of the same generation and the
passive example `still` (the cube as good as unopposed), from both sides, with the cube at the
paper's place and moved sideways by each of `SHIFTS` (across the line between the starting zones:
`ContestConfig.target_shift`). It "reaches" the cube in a contest when it touches it
(`Behaviour.first_touch`). It is adaptive when it reaches the cube at the paper's place and in at
least `SHARE` of the contests with the cube moved. A creature that falls or reaches straight
ahead misses a cube moved `SHIFTS` to one side (the cube is 0.5 m wide); one that steers by its
photosensors follows it. The contests go through the analyses' cache like the others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from bestiary.analysis.referee import Evaluates, ProgressCallback, Referee
from bestiary.compute import make_evaluator
from bestiary.contest import ContestConfig
from bestiary.genome.io import load as load_genome
from bestiary.genome.model import Genome

SHIFTS = (-0.75, 0.75)  # m: the cube's start moved this far sideways (its edge is 0.5 m)
SHARE = 0.75  # of the contests with the cube moved, reached in at least this share: adaptive
OPPONENT = "still"  # the example creature that stands in for no opponent


@dataclass(frozen=True)
class Adaptivity:
    """One champion's test: of the `home` contests with the cube at the paper's place, how many it
    reached the cube in (`reached_home`); of the `moved` with the cube moved, `reached_moved`."""

    generation: int
    species: int
    home: int
    reached_home: int
    moved: int
    reached_moved: int

    @property
    def adaptive(self) -> bool:
        """It reaches the cube where the paper puts it, and wherever the test moves it."""
        return self.reached_home > 0 and self.reached_moved >= SHARE * self.moved


def reached(referee: Referee, champion: Genome, opponents: Sequence[Genome]) -> tuple[int, int]:
    """(contests in which `champion` touched the cube, contests) over both sides against each of
    `opponents`, from the referee's stored results (all must have been played)."""
    touched = total = 0
    for opponent in opponents:
        for k, result in enumerate(referee.results(champion, opponent)):
            side = k % 2  # results() alternates: the champion first, then second
            if result.behaviour:
                total += 1
                touched += result.behaviour[side].first_touch is not None
    return touched, total


def adaptivity(champions: Sequence[tuple[int, int, Genome, Genome]], config: ContestConfig,
               cache: Any = None, evaluator: Evaluates | None = None, workers: int = 0,
               progress: ProgressCallback | None = None) -> tuple[tuple[Adaptivity, ...], int]:
    """The test for each (generation, species, champion, the other species' champion of that
    generation), through the cache file `cache` (the analyses' file; None: memory), and how many
    contests were played (the rest were cached)."""
    still = load_genome(f"example:{OPPONENT}")
    own = evaluator is None
    pool = make_evaluator(workers) if evaluator is None else evaluator
    referees = [Referee(replace(config, target_shift=s), cache=cache, evaluator=pool) for s in (0.0, *SHIFTS)]
    try:
        pairs = [(c, o) for _, _, c, other in champions for o in (other, still)]
        for referee in referees:
            referee.play(pairs, progress)
        out = []
        for generation, species, champion, other in champions:
            home = reached(referees[0], champion, (other, still))
            moved = [reached(r, champion, (other, still)) for r in referees[1:]]
            out.append(Adaptivity(generation, species, home[1], home[0],
                                  sum(m[1] for m in moved), sum(m[0] for m in moved)))
        return tuple(out), sum(r.played for r in referees)
    finally:
        for referee in referees:
            referee.close()
        if own:
            pool.close()
