"""Arms-race analyses of a run of two or more species: progress or cycling?

    from bestiary import analysis
    ciao = analysis.ciao("runs/demo", every=5)          # plain data
    everything = analysis.analyze("runs/demo")          # all four, figures in runs/demo/analysis/

Champions are the fittest member of a species in a generation (`Run.best`), taken every
`every`-th generation (and always the last, `referee.thin`). Two species are compared, `species`
= (a, b), by default the first two. Every contest goes through one referee (both sides, every
start) whose cache is RUN/analysis.db, so repeating an analysis plays nothing.

- CIAO (Cliff & Miller 1995, "current individual vs. ancestral opponents"): the champion of
  generation i of species a against the champion of generation j of species b, all i, j.
- Master tournament (Floreano & Nolfi 1997): each generation's champion of one species against
  every champion of the other; its mean fitness over those contests, against generation. It
  reads the CIAO matrix's rows (species a) and columns (species b).
- Dominance tournament, after Stanley & Miikkulainen (2002, 2004), for two species. A creature
  "beats" another when it wins more of their contests than it loses (draws within
  `referee.DRAW_MARGIN`). The generations are walked in order. The first dominant strategy (level
  1) is the winner of generation 0's two champions (species a on a draw). From then on the
  species that does not hold the latest level is the challenger: its champion of a generation
  becomes the next level if it beats every dominant strategy of the other species so far. Within
  a generation the challenger is tried first, and then, if it took a level, the other species'
  champion of that generation against the grown list. So levels alternate between the species and
  each one beats every earlier level of the other: it is Stanley & Miikkulainen's rule (beat every
  earlier dominant strategy) restricted to the contests that co-evolution plays, between species;
  the alternation keeps a champion from adding a level by beating again the same opponents its
  own predecessor had beaten.
- Reference panel: each champion against the fixed panel of hand-built example creatures
  (`bestiary genome examples`), its mean fitness over those contests: an absolute yardstick
  that the other species' drift cannot move.

- Strategy timelines and lead changes (`bestiary.analysis.timeline`): each species' champion's
  strategies in every generation, from the contests the run played, and who leads along the
  CIAO diagonal, with what beat what.
- Adaptivity (`bestiary.analysis.adaptive`): each champion replayed with the cube moved to either
  side and against other opponents; adaptive when it still reaches the cube.

`analyze` computes them all, writes RUN/analysis/{ciao,master,dominance,panel,strategies}.png and
analysis.json (every number, with the parameters), and draws again only when the numbers changed.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from bestiary.analysis import adaptive, timeline
from bestiary.analysis.referee import DRAW_MARGIN, Evaluates, ProgressCallback, Referee, thin
from bestiary.contest import ContestConfig
from bestiary.genome.io import example_names
from bestiary.genome.io import load as load_genome
from bestiary.genome.model import Genome
from bestiary.versions import PHYSICS_VERSION
from bestiary.viz.plot import SPECIES_NAMES

CACHE_NAME = "analysis.db"
FIGURES_DIR = "analysis"
FIGURES = ("ciao", "master", "dominance", "panel", "strategies")
FIGURE_STYLE = 1  # bump when the figures' drawing changes, so cached figures are drawn again
Matrix = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Ciao:
    """generations: those compared. `fitness[i][j]`: species a's champion of generations[i]
    against species b's of generations[j], a's mean fitness; `opponent_fitness[i][j]`: b's in
    the same contests; `margin[i][j]`: a's wins minus losses there."""

    species: tuple[int, int]
    generations: tuple[int, ...]
    fitness: Matrix
    opponent_fitness: Matrix
    margin: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class Master:
    """Per species (a then b), per generation: its champion's mean fitness against every
    champion of the other species."""

    species: tuple[int, int]
    generations: tuple[int, ...]
    scores: tuple[tuple[float, ...], tuple[float, ...]]


@dataclass(frozen=True)
class Level:
    """A dominance level: the level (1, 2, ...), which species' champion, of which generation."""

    level: int
    species: int
    generation: int


@dataclass(frozen=True)
class Panel:
    """names: the panel (example names). `scores[s][k]`: mean fitness of the champion of species
    species[s] of generations[k] against the whole panel."""

    species: tuple[int, ...]
    generations: tuple[int, ...]
    names: tuple[str, ...]
    scores: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Analysis:
    """Everything `analyze` computed, and how many contests it played (the rest were cached)."""

    parameters: dict[str, Any]
    ciao: Ciao
    master: Master
    dominance: tuple[Level, ...]
    panel: Panel
    played: int
    timelines: tuple[tuple[timeline.Point, ...], ...] = ()  # per species of `species`, every generation
    lead_changes: tuple[timeline.LeadChange, ...] = ()
    adaptivity: tuple[adaptive.Adaptivity, ...] = ()  # each champion of `ciao.generations`, both species

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (without `played`, which depends on the cache, not on the run)."""
        return {"parameters": self.parameters, "ciao": asdict(self.ciao), "master": asdict(self.master),
                "dominance": [asdict(lv) for lv in self.dominance], "panel": asdict(self.panel),
                "strategies": [[asdict(p) for p in points] for points in self.timelines],
                "strategy_summary": timeline.summary(self.timelines),
                "lead_changes": [{**asdict(c), "says": c.sentence()} for c in self.lead_changes],
                "adaptivity": [{**asdict(a), "adaptive": a.adaptive} for a in self.adaptivity]}


# --- champions ---


def _open(run: Any) -> Any:
    from bestiary.evolution.run import Run, open_run

    return run if isinstance(run, Run) else open_run(run)


def champions(run: Any, species: int, every: int = 1) -> tuple[tuple[int, ...], tuple[Genome, ...]]:
    """The thinned generations of `run` and the champion of `species` in each."""
    run = _open(run)
    generations = thin(run.generations, every)
    return generations, tuple(run.best(g, species) for g in generations)


def _check(run: Any, species: tuple[int, int], every: int) -> None:
    count = run.config.species
    if count < 2:
        raise ValueError(f"{run.path}: the analyses compare species, and this run has only {count}")
    for s in species:
        if not 0 <= s < count:
            raise ValueError(f"species: {s} is outside [0, {count - 1}] (the run has {count} species)")
    if species[0] == species[1]:
        raise ValueError(f"species: {species[0]} twice; give two different species")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"every: {every!r} must be an integer >= 1")
    if run.generations == 0:
        raise ValueError(f"{run.path}: no generation is complete yet")


def referee_for(run: Any, config: ContestConfig | None = None, jitters: int = 0,
                evaluator: Evaluates | None = None, workers: int = 0) -> Referee:
    """The referee of a run's analyses: the run's contest configuration (unless `config`), its
    cache RUN/analysis.db."""
    run = _open(run)
    return Referee(config if config is not None else run.config.contest, jitters, Path(run.path) / CACHE_NAME,
                   evaluator, workers)


# --- the four analyses ---


def ciao(run: Any, every: int = 1, species: tuple[int, int] = (0, 1), referee: Referee | None = None,
         progress: ProgressCallback | None = None) -> Ciao:
    """The CIAO matrix of two species of `run` (a Run or its directory); `referee` defaults to
    `referee_for(run)` (closed afterwards)."""
    run = _open(run)
    _check(run, species, every)
    generations, a = champions(run, species[0], every)
    _, b = champions(run, species[1], every)
    own = referee is None
    referee = referee if referee is not None else referee_for(run)
    try:
        referee.play(((x, y) for x in a for y in b), progress)
        records = [[referee.record(x, y) for y in b] for x in a]
    finally:
        if own:
            referee.close()
    return Ciao(species, generations,
                tuple(tuple(r.fitness for r in row) for row in records),
                tuple(tuple(r.opponent_fitness for r in row) for row in records),
                tuple(tuple(r.margin for r in row) for row in records))


def master_from(matrix: Ciao) -> Master:
    """The master tournament read from a CIAO matrix: a's row means, b's column means."""
    rows = tuple(sum(row) / len(row) for row in matrix.fitness)
    columns = tuple(sum(row[j] for row in matrix.opponent_fitness) / len(matrix.opponent_fitness)
                    for j in range(len(matrix.generations)))
    return Master(matrix.species, matrix.generations, (rows, columns))


def master(run: Any, every: int = 1, species: tuple[int, int] = (0, 1), referee: Referee | None = None,
           progress: ProgressCallback | None = None) -> Master:
    """The master tournament of two species of `run`."""
    return master_from(ciao(run, every, species, referee, progress))


def dominance_levels(margin: Sequence[Sequence[int]], generations: Sequence[int],
                     species: tuple[int, int] = (0, 1)) -> tuple[Level, ...]:
    """The dominance levels (the module docstring's rule) from a CIAO margin matrix:
    `margin[i][j]` > 0 when species a's champion of generations[i] beat species b's of
    generations[j], < 0 when b's beat a's."""

    def beats(side: int, k: int, other: int) -> bool:
        return margin[k][other] > 0 if side == 0 else margin[other][k] < 0

    dominant: tuple[list[int], list[int]] = ([], [])  # per side: indices into generations
    levels: list[Level] = []
    challenger: int | None = None
    for k in range(len(generations)):
        if challenger is None:  # generation 0: its winner, then the other tried against it
            order = [1, 0] if margin[k][k] < 0 else [0, 1]
        else:
            order = [challenger, 1 - challenger]
        for side in order:
            if challenger not in (None, side):
                continue
            if all(beats(side, k, other) for other in dominant[1 - side]):
                dominant[side].append(k)
                levels.append(Level(len(levels) + 1, species[side], generations[k]))
                challenger = 1 - side
    return tuple(levels)


def dominance(run: Any, every: int = 1, species: tuple[int, int] = (0, 1), referee: Referee | None = None,
              progress: ProgressCallback | None = None) -> tuple[Level, ...]:
    """The dominance tournament of two species of `run`: its levels, in order."""
    matrix = ciao(run, every, species, referee, progress)
    return dominance_levels(matrix.margin, matrix.generations, matrix.species)


def panel_genomes() -> tuple[tuple[str, ...], tuple[Genome, ...]]:
    """The reference panel: every packaged example creature, by name."""
    names = example_names()
    return names, tuple(load_genome(f"example:{n}") for n in names)


def panel(run: Any, every: int = 1, species: Sequence[int] | None = None, referee: Referee | None = None,
          progress: ProgressCallback | None = None) -> Panel:
    """Each champion of `species` (default: all) against the reference panel."""
    run = _open(run)
    chosen = tuple(range(run.config.species)) if species is None else tuple(species)
    names, members = panel_genomes()
    field = [champions(run, s, every) for s in chosen]
    generations = field[0][0]
    own = referee is None
    referee = referee if referee is not None else referee_for(run)
    try:
        referee.play(((c, m) for _, genomes in field for c in genomes for m in members), progress)
        scores = tuple(tuple(sum(referee.record(c, m).fitness for m in members) / len(members) for c in genomes)
                       for _, genomes in field)
    finally:
        if own:
            referee.close()
    return Panel(chosen, generations, names, scores)


# --- everything, cached in the run directory ---


def analyze(run: Any, every: int = 1, species: tuple[int, int] = (0, 1), config: ContestConfig | None = None,
            jitters: int = 0, workers: int = 0, evaluator: Evaluates | None = None,
            progress: ProgressCallback | None = None, figures: bool = True) -> Analysis:
    """CIAO, master, dominance and panel of two species of `run`, through one cache
    (RUN/analysis.db). With `figures`, write RUN/analysis/*.png and analysis.json, unless
    analysis.json already holds these very numbers and every figure exists."""
    run = _open(run)
    _check(run, species, every)
    contest = config if config is not None else run.config.contest
    with referee_for(run, contest, jitters, evaluator, workers) as referee:
        matrix = ciao(run, every, species, referee, progress)
        yardstick = panel(run, every, species, referee, progress)
        played = referee.played
        tested, more = adaptive.adaptivity(
            [(g, s, run.best(g, s), run.best(g, species[1 - k])) for g in matrix.generations for k, s in enumerate(species)],
            contest, Path(run.path) / CACHE_NAME, referee.evaluator, progress=progress)
        played += more
        did = [timeline.pair_strategies(referee.results(run.best(g, species[0]), run.best(g, species[1])))
               for g in matrix.generations]  # what the champions did in the contests that decide the lead
    parameters = {"every": every, "species": list(species), "jitters": jitters, "generations": run.generations,
                  "contest": asdict(contest), "physics": PHYSICS_VERSION, "draw_margin": DRAW_MARGIN,
                  "panel": list(yardstick.names), "figure_style": FIGURE_STYLE}
    timelines = tuple(timeline.timeline(run, s) for s in species)
    result = Analysis(parameters, matrix, master_from(matrix),
                      dominance_levels(matrix.margin, matrix.generations, species), yardstick, played,
                      timelines, timeline.lead_changes(matrix.margin, matrix.generations, did, species), tested)
    if figures:
        write(result, Path(run.path) / FIGURES_DIR, name=Path(run.path).resolve().name)
    return result


def figure_paths(directory: str | os.PathLike[str]) -> dict[str, Path]:
    """Where `analyze` writes each figure, and the JSON of the numbers ("json")."""
    directory = Path(directory)
    return {**{f: directory / f"{f}.png" for f in FIGURES}, "json": directory / "analysis.json"}


def write(result: Analysis, directory: Path, name: str = "run") -> bool:
    """Write the figures and JSON of `result` into `directory`; False (nothing written) if
    they are there already with these numbers."""
    from bestiary.analysis import figures as draw

    paths = figure_paths(directory)
    data = result.to_dict()
    text = json.dumps(data, indent=1, allow_nan=False)
    try:
        if paths["json"].read_text(encoding="utf-8") == text and all(p.is_file() for p in paths.values()):
            return False
    except OSError:
        pass
    directory.mkdir(parents=True, exist_ok=True)
    a, b = (SPECIES_NAMES[s] for s in result.ciao.species)
    gens = result.ciao.generations
    draw.heatmap(result.ciao.fitness, [str(g) for g in gens], [str(g) for g in gens], paths["ciao"],
                 title=f"{name}: CIAO, champion of {a} (row) vs champion of {b} (column)",
                 xlabel=f"generation of {b}'s champion", ylabel=f"generation of {a}'s champion",
                 colorbar=f"mean fitness of {a}'s champion (1 = even)")
    draw.curves(gens, {f"species {a}": result.master.scores[0], f"species {b}": result.master.scores[1]},
                paths["master"], title=f"{name}: master tournament",
                ylabel="mean fitness vs the other's champions")
    draw.staircase([(lv.level, lv.generation, SPECIES_NAMES[lv.species]) for lv in result.dominance],
                   gens[-1], paths["dominance"], title=f"{name}: dominance tournament")
    draw.curves(result.panel.generations,
                {f"species {SPECIES_NAMES[s]}": scores for s, scores in zip(result.panel.species, result.panel.scores)},
                paths["panel"], title=f"{name}: champions against the reference panel of "
                f"{len(result.panel.names)} examples", ylabel="mean fitness vs the panel")
    draw.timeline({SPECIES_NAMES[t[0].species]: [(p.generation, p.strategies or (p.label,)) for p in t] for t in result.timelines if t},
                  [(c.generation, SPECIES_NAMES[c.leader]) for c in result.lead_changes], paths["strategies"],
                  title=f"{name}: what each species' champion did (strategies by generation)")
    partial = paths["json"].with_suffix(".json.partial")
    partial.write_text(text, encoding="utf-8")
    os.replace(partial, paths["json"])
    return True


