"""Reading a run: `Run` (a run directory, read afresh from its run.db at every call) and the
rows it is made of, as the driver and every reader of a run take them back.

    run = open_run("runs/first")         # read only; checks run.db whole first
    run.metrics[-1]["best_fitness"]      # per species
    run.best(species=1)                  # a Genome
    run.frame()                          # the metrics as a pandas DataFrame (with pandas installed)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.population import Individual, Operator, Standing
from bestiary.genome.model import Genome
from bestiary.store import Store, StoreError


class Run:
    """A run directory, read from its run.db (each call reads afresh, so it follows a run in
    progress). `metrics` has one dict per complete generation. Opening it checks the whole file
    (`Store.check`) unless `check` is False: a damaged run.db is a StoreError, not a partial answer."""

    def __init__(self, path: str | Path, check: bool = True) -> None:
        self.path = Path(path)
        with Store.open(self.path, check=check) as store:
            self.config = stored_config(store)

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
            return read_metrics(store)

    def frame(self) -> Any:  # -> pandas.DataFrame
        """`metrics` as a pandas DataFrame (`metrics_frame`): one row per generation and species.
        Needs pandas (`pip install pandas`, or the `notebook` extra); ImportError saying so without."""
        return metrics_frame(self.metrics)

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



def open_run(path: str | Path, check: bool = True) -> Run:
    """Open a run directory for reading (checking run.db whole first, unless `check` is False)."""
    return Run(path, check)



def load_population(store: Store, generation: int, config: RunConfig,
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


def read_metrics(store: Store, generation: int | None = None) -> list[dict[str, Any]]:
    """Run.metrics from an open run.db: one entry per complete generation (or of one)."""
    species_rows: dict[int, list[dict[str, Any]]] = {}
    for row in store.table("species_metrics", generation):
        species_rows.setdefault(row["generation"], []).append(row)
    return [metrics_entry(g, species_rows.get(g["generation"], []))
            for g in store.table("generations", generation)]


SPECIES_KEYS = ("best_index", "best_fitness", "best_distance", "mean_fitness", "mean_parts", "viable",
                "disqualified", "cut_individuals")  # Run.metrics' lists, one entry per species
GENERATION_KEYS = ("generation", "contests", "cut", "cost", "rounds", "wall_seconds")


def metrics_frame(metrics: Sequence[Mapping[str, Any]]) -> Any:  # -> pandas.DataFrame
    """Run.metrics as a pandas DataFrame in long form: one row per generation and species, with
    the columns generation, species (its letter: A, B, ...), the generation's contests, cut,
    cost, rounds and wall_seconds, and the species' best_index, best_fitness, best_distance
    (None where it never scored: NaN), mean_fitness, mean_parts, viable, disqualified and
    cut_individuals. `frame.pivot(index="generation", columns="species", values="best_fitness")`
    gives one column per species. ImportError, saying how to install it, without pandas."""
    try:
        import pandas
    except ImportError:
        raise ImportError("Run.frame() needs pandas, which is not installed: pip install pandas "
                          "(or bestiary's notebook extra, pip install 'bestiary[notebook]')") from None
    rows = [{"generation": m["generation"], "species": "ABCDEFGHIJKLMNOP"[s],
             **{k: m[k] for k in GENERATION_KEYS[1:]}, **{k: m[k][s] for k in SPECIES_KEYS}}
            for m in metrics for s in range(len(m["best_fitness"]))]
    frame = pandas.DataFrame(rows, columns=["generation", "species", *GENERATION_KEYS[1:], *SPECIES_KEYS])
    frame["best_distance"] = frame["best_distance"].astype(float)  # a score never reached (None) is NaN
    return frame


def metrics_entry(gen_row: dict[str, Any], species_rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One generation's entry of Run.metrics, from its generations row and its species_metrics
    rows (in species order)."""
    entry = {k: gen_row[k] for k in GENERATION_KEYS}
    for key in ("best_index", "best_fitness", "best_distance", "mean_fitness", "mean_parts",
                "viable", "disqualified"):
        entry[key] = [r[key] for r in species_rows]
    entry["cut_individuals"] = [r["cut"] for r in species_rows]
    return entry


def stored_config(store: Store) -> RunConfig:
    """The run's configuration as run.db stores it (the one resume uses); StoreError if missing or invalid."""
    text = store.meta("config")
    if text is None:
        raise StoreError(f"{store.path}: no configuration stored")
    try:
        return config_io.loads(text, name=f"{store.path} (stored config)")
    except ConfigError as e:
        raise StoreError(f"{store.path}: the stored configuration is not valid here: {e}") from None
