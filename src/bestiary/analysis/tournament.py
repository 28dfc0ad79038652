"""The tournament of champions (paper §8): a round robin between any creatures.

    result = tournament(["example:worm", "champ.json", "runs/demo"], ContestConfig(seconds=8.0))
    result.standings[0].label, result.fitness        # plain data; result.to_dict() for JSON

Entrants come from genome files, packaged examples (`example:NAME`) and run directories; a run
contributes the champion (fittest member) of each species of its last complete generation, or,
with `every=K`, of generations 0, K, 2K, ... and the last. Every pair of entrants meets from both
starting sides and from every start of the referee (see `referee`), an entrant never meets
itself. Standings: wins, draws and losses over all contests, mean fitness, and a Bradley–Terry
rating on the Elo scale with its standard error (see `rating`), ranked by rating.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from bestiary.analysis.rating import bradley_terry, elo
from bestiary.analysis.referee import ProgressCallback, Referee, thin
from bestiary.contest import ContestConfig
from bestiary.genome.io import is_example
from bestiary.genome.io import load as load_genome
from bestiary.genome.model import Genome
from bestiary.viz.plot import SPECIES_NAMES

RUN_FILE = "run.db"


@dataclass(frozen=True)
class Entrant:
    """One creature of a tournament and the label tables and figures show for it."""

    label: str
    genome: Genome


@dataclass(frozen=True)
class Standing:
    """An entrant's line of the ranking: counts over its contests, mean fitness, rating ± error
    (Elo points, mean 0 over the field)."""

    label: str
    contests: int
    wins: int
    draws: int
    losses: int
    fitness: float
    rating: float
    rating_error: float


@dataclass(frozen=True)
class TournamentResult:
    """A round robin's results. `fitness[i][j]`: entrant i's mean fitness against j (None on the
    diagonal); `wins[i][j]`, `draws[i][j]`: i's counts against j. standings: best rating first.
    played: contests run for this call (the rest came from the cache)."""

    labels: tuple[str, ...]
    fitness: tuple[tuple[float | None, ...], ...]
    wins: tuple[tuple[int, ...], ...]
    draws: tuple[tuple[int, ...], ...]
    standings: tuple[Standing, ...]
    contests: int
    played: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"labels": list(self.labels), "fitness": [list(r) for r in self.fitness],
                "wins": [list(r) for r in self.wins], "draws": [list(r) for r in self.draws],
                "standings": [vars(s) for s in self.standings], "contests": self.contests,
                "played": self.played}


def is_run(source: str | os.PathLike[str]) -> bool:
    """Whether `source` names a run directory (one holding run.db)."""
    return not is_example(source) and (Path(source) / RUN_FILE).is_file()


def run_champions(path: str | os.PathLike[str], every: int | None = None) -> list[Entrant]:
    """The champions a run contributes: per species, its last complete generation's, or every
    `every`-th generation's and the last's. Labels are RUNNAME:<species letter><generation>."""
    from bestiary.evolution.run import open_run

    run = open_run(Path(path))
    count = run.generations
    if count == 0:
        raise ValueError(f"{path}: no generation is complete yet")
    generations = thin(count, every) if every else (count - 1,)
    name = Path(path).resolve().name
    return [Entrant(f"{name}:{SPECIES_NAMES[s]}{g}", run.best(g, s))
            for s in range(run.config.species) for g in generations]


Source = str | os.PathLike[str] | Entrant


def entrants(sources: Sequence[Source], every: int | None = None) -> list[Entrant]:
    """Entrants from genome files, `example:NAME`s, run directories (and Entrants, kept), in
    order; a label that repeats gets "#2", "#3", ... GenomeError for a bad genome file,
    ValueError or StoreError for a run that cannot be read."""
    out: list[Entrant] = []
    for source in sources:
        if isinstance(source, Entrant):
            out.append(source)
        elif is_run(source):
            out += run_champions(source, every)
        else:
            out.append(Entrant(os.fspath(source), load_genome(source)))
    seen: dict[str, int] = {}
    unique = []
    for e in out:
        seen[e.label] = seen.get(e.label, 0) + 1
        unique.append(e if seen[e.label] == 1 else Entrant(f"{e.label}#{seen[e.label]}", e.genome))
    return unique


def round_robin(field: Sequence[Entrant], referee: Referee,
                progress: ProgressCallback | None = None) -> TournamentResult:
    """Play every pair of `field` (through `referee`) and rank the entrants."""
    if len(field) < 2:
        raise ValueError(f"a tournament needs at least 2 entrants, got {len(field)}")
    size = len(field)
    pairs = [(i, j) for i in range(size) for j in range(i + 1, size)]
    played = referee.play(((field[i].genome, field[j].genome) for i, j in pairs), progress)
    fitness: list[list[float | None]] = [[None] * size for _ in range(size)]
    wins = np.zeros((size, size), dtype=int)
    draws = np.zeros((size, size), dtype=int)
    games = np.zeros((size, size))
    mean_sum = np.zeros(size)
    for i, j in pairs:
        record = referee.record(field[i].genome, field[j].genome)
        fitness[i][j], fitness[j][i] = record.fitness, record.opponent_fitness
        wins[i, j], wins[j, i] = record.wins, record.losses
        draws[i, j] = draws[j, i] = record.draws
        games[i, j] = games[j, i] = record.contests
        mean_sum[i] += record.fitness * record.contests
        mean_sum[j] += record.opponent_fitness * record.contests
    strength, error = bradley_terry(wins + 0.5 * draws, games)
    rating, rating_error = elo(strength), elo(error)
    contests = games.sum(axis=1)
    standings = [Standing(e.label, int(contests[i]), int(wins[i].sum()), int(draws[i].sum()),
                          int(wins[:, i].sum()), float(mean_sum[i] / contests[i]),
                          float(rating[i]), float(rating_error[i]))
                 for i, e in enumerate(field)]
    standings.sort(key=lambda s: (-round(s.rating, 6), -s.fitness, s.label))
    return TournamentResult(
        labels=tuple(e.label for e in field),
        fitness=tuple(tuple(r) for r in fitness),
        wins=tuple(tuple(int(x) for x in r) for r in wins),
        draws=tuple(tuple(int(x) for x in r) for r in draws),
        standings=tuple(standings),
        contests=int(games.sum() / 2),
        played=played,
    )


def tournament(sources: Sequence[Source], config: ContestConfig = ContestConfig(),
               jitters: int = 0, every: int | None = None, cache: str | Path | None = None,
               workers: int = 0, evaluator: Any = None, progress: ProgressCallback | None = None,
               heatmap: str | Path | None = None) -> TournamentResult:
    """The round robin of `sources` (Entrants, genome files, example:NAMEs, run directories).

    Contests: each pair from both sides, from the exact start and `jitters` seeded jitters of
    it, under `config`. `cache`: the SQLite results file (None: in memory), so that a repeated
    or interrupted tournament plays only what is missing. `evaluator` (default: a pool of
    `workers` processes, 0 = one per CPU, made only if something is left to play). `heatmap`:
    also write the fitness matrix as an image there.
    """
    field = entrants(sources, every)
    with Referee(config, jitters, cache, evaluator, workers) as referee:
        result = round_robin(field, referee, progress)
    if heatmap is not None:
        draw_matrix(result, heatmap)
    return result


def draw_matrix(result: TournamentResult, out: str | Path) -> Path:
    """The fitness matrix of a tournament as a heatmap image (the format from the suffix)."""
    from bestiary.analysis.figures import heatmap

    return heatmap(result.fitness, result.labels, result.labels, out,
                   title=f"Tournament: {len(result.labels)} creatures, {result.contests} contests",
                   xlabel="opponent")



def draw_montage(result: TournamentResult, field: Sequence[Entrant], config: ContestConfig, out: str | Path,
                 top: int = 3, size: tuple[int, int] = (320, 240)) -> Path:
    """The contests among the `top` best-rated entrants (each pair once, the better-rated as
    creature a, from the exact start), recorded and tiled side by side into one video at `out`
    (.mp4 or .gif), each tile titled "a vs b"."""
    from bestiary.contest import Recording, run_contest
    from bestiary.viz.render import VideoOptions, montage

    by_label = {e.label: e for e in field}
    best = [by_label[s.label] for s in result.standings[: max(2, top)]]
    recordings, titles = [], []
    for i, a in enumerate(best):
        for b in best[i + 1:]:
            record = Recording()
            run_contest(a.genome, b.genome, replace(config, placement_seed=None), record=record)
            if record.frames:
                recordings.append(record)
                titles.append(f"{a.label} vs {b.label}")
    if not recordings:
        raise ValueError("montage: none of the top entrants' contests could start")
    return montage(recordings, out, titles=titles, tile=VideoOptions(width=size[0], height=size[1]))
