"""Evolution runs: the generation loop, its run directory, and the Python API.

    run = evolve(RunConfig(population=20), out="runs/first")
    run.metrics[-1]["best_fitness"]      # per species
    run.best(species=1)                  # a Genome
    run = resume("runs/first")           # after an interruption
    run = open_run("runs/first")         # read only

A run directory holds `config.toml` (the resolved configuration, for people) and `run.db` (the
record, see `bestiary.store`; its copy of the configuration is the one resume uses). It appears
whole: both files are written into a hidden sibling directory that is then renamed into place, so
an interrupted `evolve` leaves either a run directory or none. run.db records the environment
(`bestiary.versions`); `resume` refuses another one unless forced, which marks the run as no
longer reproducible.

Each generation: check the viability of members not yet checked (zero fitness, no contest,
for those that fail); pair the viable ones by the competition pattern; play the contests on
the evaluator; cut the slowest `straggler_fraction` of them by deterministic cost, and any that
hit `contest_max_cost`; score; write the generation to run.db in one transaction; breed the
next. A run killed at any moment resumes from its last complete generation and produces
exactly what an uninterrupted run would: every random draw comes from a stream named by
(seed, generation, species, purpose) and every contest is a deterministic function of its two
genomes and the contest configuration.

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

import errno
import json
import math
import os
import secrets
import shutil
import sqlite3
import time
from collections.abc import Mapping, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from bestiary import tasks, versions
from bestiary.cluster import evaluator_for
from bestiary.compute import CachingEvaluator, Check, Evaluator, Match, stragglers
from bestiary.contest import Ended
from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.patterns import Outcome, Pairing, Pattern, Schedule, hall_of_fame, score
from bestiary.evolution.population import Individual, Operator, Purpose, Standing, initial_population, redraw, stream
from bestiary.evolution.reproduce import next_generation, rank, survivor_count
from bestiary.genome.io import dumps as genome_dumps
from bestiary.genome.io import load as genome_load
from bestiary.genome.io import loads as genome_loads
from bestiary.genome.model import Genome
from bestiary.genome.validate import GenomeError
from bestiary.store import Store, StoreError, encode_genome, write_reason

CONFIG_NAME = "config.toml"


class Progress:
    """Receives a run's events (the CLI draws progress bars from them); these do nothing."""

    def batch(self, generation: int, label: str, total: int) -> None:
        """A batch of `total` tasks of `generation` starts (`label` says what it is)."""

    def advance(self, done: int, total: int) -> None:
        """`done` of the current batch's `total` tasks have finished."""

    def generation(self, metrics: dict[str, Any]) -> None:
        """A generation was written; `metrics` as in Run.metrics."""


# --- the Python API ---


class Run:
    """A run directory, read from its run.db (each call reads afresh, so it follows a run in
    progress). `metrics` has one dict per complete generation. Opening it checks the whole file
    (`Store.check`) unless `check` is False: a damaged run.db is a StoreError, not a partial answer."""

    def __init__(self, path: str | Path, check: bool = True) -> None:
        self.path = Path(path)
        with Store.open(self.path, check=check) as store:
            self.config = _stored_config(store)

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r}, generations={self.generations}/{self.config.generations})"

    @property
    def generations(self) -> int:
        """How many generations are complete."""
        with Store.open(self.path) as store:
            return store.last_complete() + 1

    @property
    def complete(self) -> bool:
        """Whether every configured generation is written."""
        return self.generations >= self.config.generations

    @property
    def reproducible(self) -> bool:
        """False once the run was resumed under another environment by force."""
        with Store.open(self.path) as store:
            return store.meta("reproducible") != "0"

    @property
    def reproducibility_note(self) -> str | None:
        """Why the run is no longer reproducible (from which generation, what changed); None
        while it is."""
        with Store.open(self.path) as store:
            return None if store.meta("reproducible") != "0" else store.meta("not_reproducible") or "unknown"

    @property
    def metrics(self) -> list[dict[str, Any]]:
        """Per complete generation: generation, contests, cut, cost, rounds, wall_seconds, and
        per species (lists indexed by species) best_index, best_fitness, best_distance (the best
        of the task's score: `tasks.get(run.config.task).score_kind`, e.g. distance to the cube,
        m), mean_fitness, mean_parts, viable, disqualified, cut_individuals."""
        with Store.open(self.path) as store:
            return _metrics(store)

    def best(self, generation: int | None = None, species: int = 0) -> Genome:
        """The genome of the fittest member of `species` in `generation` (default: the last
        complete one)."""
        with Store.open(self.path) as store:
            g = self._generation(store, generation)
            self._species(species)
            row = store.query("SELECT best_index FROM species_metrics WHERE generation = ? AND species = ?",
                              (g, species))
            return store.genome(g, species, row[0]["best_index"])

    def genome(self, generation: int, species: int, index: int) -> Genome:
        """The genome of one individual."""
        with Store.open(self.path) as store:
            g = self._generation(store, generation)
            self._species(species)
            if not 0 <= index < self.config.population:
                raise ValueError(f"index: {index} is outside [0, {self.config.population - 1}]")
            return store.genome(g, species, index)

    def individuals(self, generation: int | None = None) -> list[dict[str, Any]]:
        """Rows of the individuals table (without the genome), of one or all generations."""
        with Store.open(self.path) as store:
            rows = store.table("individuals", generation)
        for row in rows:
            del row["genome"]
        return rows

    def contests(self, generation: int | None = None) -> list[dict[str, Any]]:
        """Rows of the contests table, of one or all generations."""
        with Store.open(self.path) as store:
            return store.table("contests", generation)

    def _generation(self, store: Store, generation: int | None) -> int:
        last = store.last_complete()
        if last < 0:
            raise ValueError(f"{self.path}: no generation is complete yet")
        if generation is None:
            return last
        if not 0 <= generation <= last:
            raise ValueError(f"generation: {generation} is outside the complete generations [0, {last}]")
        return generation

    def _species(self, species: int) -> None:
        if not 0 <= species < self.config.species:
            raise ValueError(f"species: {species} is outside [0, {self.config.species - 1}]")


def default_out(root: str | Path = "runs") -> Path:
    """A new dated run directory name under `root`: runs/20250101-120000 (then -2, -3, ...)."""
    base = Path(root) / datetime.now().strftime("%Y%m%d-%H%M%S")
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    return path


def evolve(config: RunConfig, out: str | Path | None = None, evaluator: Evaluator | None = None,
           progress: Progress | None = None) -> Run:
    """Run an evolution into a new directory `out` (default: a dated name under runs/).

    An existing non-empty `out` is refused (use `resume`). Without an evaluator, one is made
    for `config.workers` and closed at the end; a given one is left open.
    """
    out = Path(out) if out is not None else default_out()
    if _occupied(out):
        raise StoreError(f"{out} already exists; use `bestiary resume {out}` to continue a run there")
    seeds = load_seed_genomes(config)
    meta = {"config": config_io.dumps(config), "reproducible": "1",
            "seed_genomes": json.dumps([None if g is None else genome_dumps(g) for g in seeds]),
            **_version_entries(versions.environment())}
    own = evaluator is None
    evaluator = evaluator_for(config) if evaluator is None else evaluator  # first: a cluster that fails leaves nothing
    try:
        _create(out, config, meta)
        return _continue(out, evaluator, progress)
    finally:
        if own:
            evaluator.close()


def resume(path: str | Path, evaluator: Evaluator | None = None, progress: Progress | None = None,
           *, generations: int | None = None, workers: int | None = None, force: bool = False) -> Run:
    """Continue a run from its last complete generation, exactly as if never interrupted.

    `generations` extends (or shortens) the run's planned length; `workers` overrides the
    worker count (neither changes the generations already planned). A run written under another
    environment (`bestiary.versions`; a run.db that predates the record counts as another) is
    refused with a StoreError saying what differs, unless `force`: it then continues and is
    marked as no longer reproducible (Run.reproducible, Run.reproducibility_note).
    """
    changes: dict[str, Any] = {}
    if generations is not None:
        changes["generations"] = generations
    if workers is not None:
        changes["workers"] = workers
    return _continue(Path(path), evaluator, progress, changes, force)


def open_run(path: str | Path, check: bool = True) -> Run:
    """Open a run directory for reading (checking run.db whole first, unless `check` is False)."""
    return Run(path, check)


def load_seed_genomes(config: RunConfig) -> list[Genome | None]:
    """The seed genome of each species (None: random), read from config.seed_genomes."""
    seeds: list[Genome | None] = [None] * config.species
    for i, name in enumerate(config.seed_genomes):
        if name:
            try:
                seeds[i] = genome_load(name)
            except GenomeError as e:
                raise ConfigError(f"seed_genomes[{i}]: {e}") from None
    return seeds


# --- the run directory ---


def _occupied(out: Path) -> bool:
    """Whether `out` exists as anything but an empty directory."""
    try:
        return out.exists() and (not out.is_dir() or any(out.iterdir()))
    except OSError:
        return True


def _create(out: Path, config: RunConfig, meta: dict[str, str]) -> None:
    """Make the run directory `out` (an empty directory there is replaced) holding config.toml
    and run.db, atomically: both are written into a hidden sibling that is renamed to `out` once
    complete. On failure, a StoreError naming the path; nothing is left behind (not even the
    missing parent directories this made)."""
    final = out.resolve() if out.is_symlink() else out  # a link to an empty directory: fill the target
    made = [p for p in (final.parent, *final.parent.parents) if not p.exists()]  # deepest first
    partial: Path | None = None
    try:
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            partial = final.parent / f".{final.name}.{os.getpid()}-{secrets.token_hex(4)}.creating"
            partial.mkdir()  # not tempfile.mkdtemp: the run directory gets the umask's permissions
            config_io.save(config, partial / CONFIG_NAME)
            Store.create(partial, meta).close()
            os.rename(partial, final)
            partial = None
        except (OSError, sqlite3.Error) as e:
            raise StoreError(_cannot_create(out, e)) from None
    except BaseException:
        if partial is not None:
            shutil.rmtree(partial, ignore_errors=True)
        for directory in made:
            try:
                directory.rmdir()
            except OSError:
                break
        raise


def _cannot_create(out: Path, error: OSError | sqlite3.Error) -> str:
    """A one-line reason why the run directory `out` could not be made."""
    code = error.errno if isinstance(error, OSError) else None
    if code in (errno.EEXIST, errno.ENOTEMPTY) and _occupied(out):
        return f"{out} already exists; use `bestiary resume {out}` to continue a run there"
    blocking = next((p for p in (*reversed(out.parents), out) if p.exists() and not p.is_dir()), None)
    nearest = next((p for p in out.parents if p.is_dir()), Path("."))
    if blocking is not None:
        reason = f"{blocking} is not a directory"
    elif code in (errno.EACCES, errno.EPERM):
        reason = f"no permission to write in {nearest}"
    elif code == errno.EROFS:
        reason = f"{nearest} is on a read-only file system"
    else:
        reason = (error.strerror if isinstance(error, OSError) else write_reason(error)) or str(error)
    return f"cannot create the run directory {out}: {reason}"


def _version_entries(environment: dict[str, str]) -> dict[str, str]:
    """run.db's meta entries for an environment: physics_version, bestiary_version, ..."""
    return {f"{name}_version": value for name, value in environment.items()}


def _environment_changes(store: Store, force: bool) -> str:
    """What differs between the environment that wrote the run and this one ("" if nothing);
    unless `force`, a difference is a StoreError saying what it is."""
    current = versions.environment()
    recorded = {name: store.meta(key) for name, key in zip(current, _version_entries(current))}
    differs = ", ".join(versions.differences(recorded, current))
    if differs and not force:
        run = store.path.parent
        raise StoreError(f"{run} was written under another environment ({differs}); `bestiary resume {run} "
                         "--force` (or resume(..., force=True)) continues it, marked as no longer reproducible")
    return differs


def _mark_not_reproducible(store: Store, generation: int, differs: str, how: str = "resumed by force") -> None:
    """Record that generations from `generation` on run under this environment, which differs
    from the recorded one by `differs` (or under a rule that depends on timing, `how` says), and
    make this one the recorded environment."""
    note = f"generations from {generation} were run with {differs} ({how} on " \
           f"{datetime.now().date().isoformat()})"
    earlier = store.meta("not_reproducible")
    store.set_meta({"reproducible": "0", "not_reproducible": f"{earlier}; {note}" if earlier else note,
                    **_version_entries(versions.environment())})


# --- the generation loop ---


def _continue(path: Path, evaluator: Evaluator | None, progress: Progress | None,
              changes: dict[str, Any] | None = None, force: bool = False) -> Run:
    progress = progress or Progress()
    with _Lock(path), Store.open(path, write=True, check=True) as store:  # never write into a damaged file
        config = _stored_config(store)
        if changes:
            config = config_io.from_dict({**config_io.to_dict(config), **changes})
        last = store.last_complete()
        if last + 1 < config.generations:  # generations will be written: checked before any change
            differs = _environment_changes(store, force)
            store.upgrade()
            if differs:
                _mark_not_reproducible(store, last + 1, differs)
        if changes:
            store.set_meta({"config": config_io.dumps(config)})
            config_io.save(config, path / CONFIG_NAME)
        stored_seeds = store.meta("seed_genomes")
        if stored_seeds is None:
            raise StoreError(f"{path}: run.db is damaged: its meta table has no seed_genomes entry")
        seeds = [None if text is None else genome_loads(text) for text in json.loads(stored_seeds)]
        own = evaluator is None
        inner = evaluator or evaluator_for(config)
        if last + 1 < config.generations and (rule := getattr(inner, "not_reproducible", None)):
            _mark_not_reproducible(store, last + 1, rule, "evolved" if last < 0 else "resumed")
        evaluator = CachingEvaluator(inner)
        try:
            members = _load_population(store, last, config) if last >= 0 else None
            hall = _Hall(config)
            for g in range(last + 1):
                hall.add(store, g)
            for g in range(last + 1, config.generations):
                started = time.perf_counter()
                if members is None:
                    members, contests, rounds = _first_generation(config, seeds, evaluator, progress)
                else:
                    members = [next_generation(members[s], seed=config.seed, generation=g, species=s,
                                               survival=config.survival, ratios=config.ratios,
                                               mutation=config.mutation)
                               for s in range(config.species)]
                    contests, rounds = _evaluate(g, members, config, evaluator, progress, 0, hall), 1
                rows = _rows(g, members, contests, rounds, time.perf_counter() - started, config.task)
                store.write_generation(*rows)
                # Breed from what was stored, so an uninterrupted run and a resumed one read
                # the same data. The genomes just encoded are reused rather than decoded again
                # (a second a generation at 2 x 300): decoding their text gives them back
                # exactly (tests/evolution/test_reproduce.py).
                encoded = {row["genome"]: m.genome for row, m in zip(rows[2], (m for sp in members for m in sp))}
                members = _load_population(store, g, config, encoded)
                hall.add(store, g)
                progress.generation(_metrics_entry(rows[0], rows[1]))
        finally:
            if own:
                evaluator.close()
    return Run(path, check=False)


def _first_generation(config: RunConfig, seeds: Sequence[Genome | None], evaluator: Evaluator,
                      progress: Progress) -> tuple[list[list[Individual]], list[dict[str, Any]], int]:
    """Generation 0, redrawn until each species has enough members of positive fitness to
    survive, for at most config.initial_rounds evaluation rounds."""
    members = [initial_population(config.seed, s, config.population, seeds[s], config.random, config.mutation)
               for s in range(config.species)]
    needed = survivor_count(config.population, config.survival)
    for round_ in range(config.initial_rounds):
        contests = _evaluate(0, members, config, evaluator, progress, round_)
        if round_ + 1 == config.initial_rounds:
            break
        replaced = [redraw(members[s], config.seed, s, round_ + 1, needed, seeds[s], config.random,
                           config.mutation) for s in range(config.species)]
        if not any(replaced):
            break
    return members, contests, round_ + 1


class _Hall:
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


def _evaluate(generation: int, members: list[list[Individual]], config: RunConfig, evaluator: Evaluator,
              progress: Progress, round_: int, hall: _Hall | None = None) -> list[dict[str, Any]]:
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


def _side_b(p: Pairing, members: list[list[Individual]], hall: _Hall | None) -> Genome | None:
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
    }


def _real(value: Any) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _rows(generation: int, members: list[list[Individual]], contests: list[dict[str, Any]], rounds: int,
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


def _load_population(store: Store, generation: int, config: RunConfig,
                     decoded: Mapping[str, Genome] | None = None) -> list[list[Individual]]:
    """The evaluated members of a stored generation, as the loop left them. `decoded`: genomes
    already known by their stored text, used instead of decoding it again."""
    members: list[list[Individual]] = [[] for _ in range(config.species)]
    decoded = decoded or {}
    for row in store.table("individuals", generation):
        viable = bool(row["viable"])
        standing = None if row["standing"] is None else Standing(row["standing"])
        genome = decoded.get(row["genome"]) if isinstance(row["genome"], str) else None
        members[row["species"]].append(Individual(
            genome or store.decode(row), Operator(row["operator"]), (row["parent_a"], row["parent_b"]),
            viable=viable, viability=None if viable else row["reason"], parts=row["parts"],
            fitness=row["fitness"], standing=standing, reason=row["reason"], contests=row["contests"]))
    if any(len(m) != config.population for m in members):
        raise StoreError(f"{store.path}: generation {generation} does not hold "
                         f"{config.species} species of {config.population}")
    return members


def _metrics(store: Store, generation: int | None = None) -> list[dict[str, Any]]:
    species_rows: dict[int, list[dict[str, Any]]] = {}
    for row in store.table("species_metrics", generation):
        species_rows.setdefault(row["generation"], []).append(row)
    return [_metrics_entry(g, species_rows.get(g["generation"], []))
            for g in store.table("generations", generation)]


def _metrics_entry(gen_row: dict[str, Any], species_rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One generation's entry of Run.metrics, from its generations row and its species_metrics
    rows (in species order)."""
    entry = {k: gen_row[k] for k in ("generation", "contests", "cut", "cost", "rounds", "wall_seconds")}
    for key in ("best_index", "best_fitness", "best_distance", "mean_fitness", "mean_parts",
                "viable", "disqualified"):
        entry[key] = [r[key] for r in species_rows]
    entry["cut_individuals"] = [r["cut"] for r in species_rows]
    return entry


def _stored_config(store: Store) -> RunConfig:
    text = store.meta("config")
    if text is None:
        raise StoreError(f"{store.path}: no configuration stored")
    try:
        return config_io.loads(text, name=f"{store.path} (stored config)")
    except ConfigError as e:
        raise StoreError(f"{store.path}: the stored configuration is not valid here: {e}") from None


class _Lock:
    """An exclusive advisory lock on the run directory, so two processes never write one run."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd: int | None = None

    def __enter__(self) -> _Lock:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock
            return self
        if not self.path.is_dir():
            return self  # Store.open reports it
        self._fd = os.open(self.path, os.O_RDONLY)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._fd)
            self._fd = None
            raise StoreError(f"{self.path} is being written by another process") from None
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

