"""run.db: one SQLite database per run, holding everything a run produced.

WAL mode, one transaction per generation: a generation is written whole, after all its
contests, or not at all, so a run killed at any moment leaves a database whose complete
generations are exactly those of an uninterrupted run. Users may query it with any SQLite tool:
genomes are stored as JSON text (the genome file format of `bestiary.genome.io`, compact), so
SQLite's JSON functions read them, e.g.

    sqlite3 run.db "SELECT json_extract(genome, '$.nodes[0].dimensions') FROM individuals LIMIT 3"

Schema (version 5):

    meta(key TEXT PRIMARY KEY, value TEXT)
        schema, created (UTC, ISO 8601), config (the resolved TOML, its `task` included), seed_genomes (a JSON list,
        per species, of the seed genome's JSON text or null);
        physics_version, bestiary_version, mujoco_version, numba_version, numpy_version (the
        environment that wrote the run, see `bestiary.versions`);
        reproducible ("1": results are a function of the config; "0" once the run was resumed
        under a different environment by force), not_reproducible (only then: why, and from which
        generation on, one sentence per forced resume)
    generations(generation PRIMARY KEY, complete, contests, cut, cost, rounds, wall_seconds)
        contests and cut: contests played and cut; cost: their summed deterministic cost;
        rounds: evaluation rounds (more than 1 only when generation 0 was redrawn);
        wall_seconds: elapsed time (the one non-reproducible number)
    species_metrics(generation, species, best_index, best_fitness, best_distance, mean_fitness,
                    mean_parts, viable, disqualified, cut)   PRIMARY KEY (generation, species)
        best_distance: the best final score of the run's task (bestiary.tasks; the column keeps
        its first name) any member reached in a contest that stood: for the cube the smallest
        distance to the cube (metres), for walk and swim the longest distance walked or swum; mean_parts: over the viable members; viable, disqualified, cut: how
        many members were so
    individuals(generation, species, idx, genome, operator, parent_a, parent_b, fitness,
                viable, standing, reason, parts, contests)   PRIMARY KEY (generation, species, idx)
        genome: the genome as compact JSON text; operator: random | seed | survivor | asexual |
        crossover | graft; parent_a/parent_b: indices in the species' previous generation;
        viable: 1 or 0 (the viability check before contests); standing: why the fitness is zero
        (not viable | disqualified | cut | no opponent), NULL if it was scored; reason: the
        standing's detail (why not viable, which guard), else NULL;
        parts: parts grown; contests: how many contests counted for its fitness
    contests(generation, number, batch, species_a, index_a, species_b, index_b, counts_a,
             counts_b, fitness_a, fitness_b, distance_a, distance_b, disqualified_a,
             disqualified_b, ended, cost, steps, sim_time, cut, generation_b, behaviour_a, behaviour_b)
             PRIMARY KEY (generation, number)
        counts_a/counts_b: whether the result counted for that side's fitness; cut: 1 if the
        contest was cut (over budget, or among the slowest of its generation); species_b,
        index_b: NULL for a solo trial (pattern "solo"; version-2 databases written before
        tasks existed declare them NOT NULL and hold no solo trials); distance_a/distance_b:
        the task's score (the cube: distance to the cube, m); generation_b: NULL, or for a
        hall-of-fame contest the earlier generation whose champion (species_b, index_b) side b is
        (a written row may leave it out); behaviour_a/behaviour_b: what each side did, as JSON
        (`bestiary.trial.Behaviour`'s fields: first_touch, falling_at_touch, fall, travel, reach,
        cube_moved, opponent_contact, opponent_pushed, cover, and since they were measured
        opponent_impulse, ground_share, roll, roll_net: an older row lacks them, and
        `Behaviour(**json)` reads them as None), NULL when not measured (a task other than the
        cube, an unscored contest, a run written before version 5)

Version 4 is version 5 without `behaviour_a` and `behaviour_b`. Version 3 is version 4 without
`generation_b` (it held no hall-of-fame contests). Version 2 is
version 3 without `standing`: its `reason` held both, as "not viable: why",
"disqualified: why", "cut" or "no opponent". Version 1 (Bestiary 0.1.0) is version 2 with each
genome a zlib-compressed BLOB of the same JSON and no environment entries in meta. All are read
(an older database's rows come back in version 5's form); `Store.upgrade` rewrites one as
version 5 (in one transaction) before a resumed run writes to it.
"""

from __future__ import annotations

import json
import sqlite3
import zlib
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager, suppress
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from bestiary.genome.io import from_dict, to_dict
from bestiary.genome.model import Genome

SCHEMA_VERSION = 5
READABLE_SCHEMAS = (1, 2, 3, 4, 5)
DB_NAME = "run.db"

# The schema, in one place: each per-generation table's columns (name, SQLite type) in order, and
# its key. The DDL, the column lists of writes and the order of reads all come from it.
_I, _IN, _R, _RN, _T, _TN = "INTEGER", "INTEGER NOT NULL", "REAL", "REAL NOT NULL", "TEXT", "TEXT NOT NULL"
_SPECS: dict[str, tuple[tuple[tuple[str, str], ...], tuple[str, ...]]] = {
    "generations": ((("generation", _IN), ("complete", _IN), ("contests", _IN), ("cut", _IN), ("cost", _IN),
                     ("rounds", _IN), ("wall_seconds", _RN)),
                    ("generation",)),
    "species_metrics": ((("generation", _IN), ("species", _IN), ("best_index", _IN), ("best_fitness", _RN),
                         ("best_distance", _R), ("mean_fitness", _RN), ("mean_parts", _R), ("viable", _IN),
                         ("disqualified", _IN), ("cut", _IN)),
                        ("generation", "species")),
    "individuals": ((("generation", _IN), ("species", _IN), ("idx", _IN), ("genome", _TN), ("operator", _TN),
                     ("parent_a", _I), ("parent_b", _I), ("fitness", _RN), ("viable", _IN), ("standing", _T),
                     ("reason", _T), ("parts", _I), ("contests", _IN)),
                    ("generation", "species", "idx")),
    "contests": ((("generation", _IN), ("number", _IN), ("batch", _IN), ("species_a", _IN), ("index_a", _IN),
                  ("species_b", _I), ("index_b", _I), ("counts_a", _IN), ("counts_b", _IN), ("fitness_a", _RN),
                  ("fitness_b", _RN), ("distance_a", _R), ("distance_b", _R), ("disqualified_a", _T),
                  ("disqualified_b", _T), ("ended", _TN), ("cost", _IN), ("steps", _IN), ("sim_time", _RN),
                  ("cut", _IN), ("generation_b", _I), ("behaviour_a", _T), ("behaviour_b", _T)),
                 ("generation", "number")),
}
_COLUMNS = {name: tuple(c for c, _ in columns) for name, (columns, _) in _SPECS.items()}
_OPTIONAL = {"generation_b", "behaviour_a", "behaviour_b"}  # columns a written row may leave out (NULL)
_KEYS = {name: key for name, (_, key) in _SPECS.items()}
_TABLES = ("meta", *_SPECS)
_SCHEMA = ["CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)"] + [
    f"CREATE TABLE {name} ({', '.join(f'{c} {t}' for c, t in columns)}, PRIMARY KEY ({', '.join(key)}))"
    for name, (columns, key) in _SPECS.items()]


# The SQLite storage classes (typeof) each declared column type admits.
_TYPES = {_I: ("integer", "null"), _IN: ("integer",), _R: ("real", "integer", "null"), _RN: ("real", "integer"),
          _T: ("text", "null"), _TN: ("text",)}
_KINDS = {"integer": "an integer", "real": "a number", "text": "text", "null": "empty", "blob": "bytes"}


def _misfit(table: str, key: Sequence[str], allowed: Mapping[str, tuple[str, ...]], row: Sequence[Any]) -> str:
    """Which value of `row` (the key's values, then those of `allowed`'s columns) is of the wrong
    type, in words: "individuals.fitness is 'abc' (text, not a number) where generation = 3, ..."."""
    where = ", ".join(f"{k} = {v!r}" for k, v in zip(key, row))
    for (column, kinds), value in zip(allowed.items(), row[len(key):]):
        kind = {int: "integer", float: "real", str: "text", bytes: "blob"}.get(type(value), "null")
        if kind not in kinds:
            shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
            return f"{table}.{column} is {shown} ({_KINDS[kind]}, not {_KINDS[kinds[0]]}) where {where}"
    return f"a value of {table} is of the wrong type where {where}"


class StoreError(Exception):
    """A run directory or database that cannot be used, with a message for the user."""


class StoreWriteError(StoreError):
    """run.db could not be written (a full disk, a read-only file system, a quota). The
    transaction under way is rolled back: every generation written before it is intact."""


def write_reason(error: sqlite3.Error) -> str:
    """Why SQLite could not write, in words: "the disk is full", "the file is read-only", ..."""
    text = str(error)
    if "full" in text:
        return "the disk is full"
    if "readonly" in text or "read-only" in text:
        return "the file or its file system is read-only"
    return text


def write_failure(path: Path, error: sqlite3.Error) -> StoreWriteError:
    """The StoreWriteError for a failed write to `path`."""
    return StoreWriteError(f"{path}: cannot write: {write_reason(error)}")


def encode_genome(genome: Genome) -> str:
    """The genome as stored: compact JSON text of its file form."""
    return json.dumps(to_dict(genome), separators=(",", ":"))


def decode_genome(stored: str | bytes, where: str = "a stored genome") -> Genome:
    """The genome stored by encode_genome (text), or by schema 1 (zlib-compressed bytes);
    StoreError "`where` is damaged (...)" if it cannot be read back."""
    try:
        return from_dict(json.loads(_genome_text(stored)))
    # GenomeError and JSON errors are ValueErrors; absurd nesting is a RecursionError.
    except (zlib.error, ValueError, TypeError, RecursionError) as e:
        raise StoreError(f"{where} is damaged ({e})") from None


_LEGACY_REASONS = ("not viable", "disqualified", "cut", "no opponent")  # the standings of schema 3


def split_reason(reason: str | None) -> tuple[str | None, str | None]:
    """(standing, detail) of a schema-1/2 reason: "not viable: too tall" -> ("not viable",
    "too tall"), "cut" -> ("cut", None), None -> (None, None)."""
    if reason is None:
        return None, None
    for standing in _LEGACY_REASONS:
        if reason == standing:
            return standing, None
        if reason.startswith(standing + ": "):
            return standing, reason[len(standing) + 2:]
    return None, reason


def _genome_text(stored: str | bytes) -> str:
    return zlib.decompress(stored).decode() if isinstance(stored, bytes) else stored


class Store:
    """An open run.db. Use `create` for a new run and `open` for an existing one."""

    def __init__(self, path: Path, connection: sqlite3.Connection, schema: int = SCHEMA_VERSION) -> None:
        self.path = path
        self.schema = schema
        self._db = connection

    @classmethod
    def create(cls, directory: str | Path, meta: Mapping[str, str]) -> Store:
        """A new run.db in `directory` (which must not hold one) with the given meta entries."""
        path = Path(directory) / DB_NAME
        if path.exists():
            raise StoreError(f"{path} already exists")
        db = sqlite3.connect(path, isolation_level=None)
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        with _transaction(db):  # its sqlite3 errors go to the caller, who makes the directory
            for statement in _SCHEMA:
                db.execute(statement)
            entries = {"schema": str(SCHEMA_VERSION),
                       "created": datetime.now(UTC).isoformat(timespec="seconds"), **meta}
            db.executemany("INSERT INTO meta VALUES (?, ?)", entries.items())
        return cls(path, db)

    @classmethod
    def open(cls, directory: str | Path, write: bool = False, check: bool = False) -> Store:
        """Open the run.db of a run directory; StoreError if missing, damaged or foreign.

        With `check`, the whole file is checked first (`check`): what is read is then all there
        is, and nothing is written into a damaged file."""
        directory = Path(directory)
        path = directory / DB_NAME
        if not directory.exists():
            raise StoreError(f"{directory}: no such run directory")
        if not directory.is_dir():
            raise StoreError(f"{directory}: not a directory (a run directory holds {DB_NAME})")
        if not path.is_file():
            raise StoreError(f"{directory}: not a run directory (no {DB_NAME})")
        try:
            db = sqlite3.connect(f"file:{path}?mode={'rw' if write else 'ro'}", uri=True,
                                 isolation_level=None)
            names = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            missing = [t for t in _TABLES if t not in names]
            if missing:
                raise StoreError(f"{path} is not a Bestiary run database (no table {missing[0]})")
            row = db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
            schema = next((v for v in READABLE_SCHEMAS if row is not None and row[0] == str(v)), None)
            if schema is None:
                raise StoreError(f"{path}: schema version {row[0] if row else 'missing'}, this Bestiary "
                                 f"reads versions {', '.join(map(str, READABLE_SCHEMAS))}")
            if write:
                db.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.DatabaseError as e:
            raise StoreError(f"{path} is damaged or not a Bestiary run database ({e})") from None
        store = cls(path, db, schema)
        if check:
            try:
                store.check()
            except StoreError:
                store.close()
                raise
        return store

    def check(self) -> None:
        """StoreError "run.db is damaged (...)" unless every page and b-tree of the file is sound
        (SQLite's quick_check) and every value in the tables is of its column's type (a file
        edited by hand can hold text where a number belongs). Reads the whole file, twice: 0.4 s for
        a 170 MB full run with the file in the disk cache, 1.2 s without
        (benchmarks/results/storecheck.txt)."""
        try:
            problems = [row[0] for row in self._db.execute("PRAGMA quick_check(3)")]
            if problems != ["ok"]:
                raise StoreError(f"{self.path} is damaged ({'; '.join(problems)})")
            for name, (columns, key) in (("meta", ((("value", _TN),), ("key",))), *_SPECS.items()):
                present = {row[1] for row in self._db.execute(f"PRAGMA table_info({name})")}
                allowed = {c: _TYPES[t] + (("blob",) if c == "genome" and self.schema == 1 else ())
                           for c, t in columns if c in present}
                where = " OR ".join(f"typeof({c}) NOT IN ({', '.join(map(repr, kinds))})"
                                    for c, kinds in allowed.items())
                cursor = self._db.execute(f"SELECT {', '.join(key)}, {', '.join(allowed)} FROM {name} "
                                          f"WHERE {where} LIMIT 1")
                row = cursor.fetchone()
                if row is not None:
                    raise StoreError(f"{self.path} is damaged: {_misfit(name, key, allowed, row)}")
        except sqlite3.DatabaseError as e:
            raise StoreError(f"{self.path} is damaged ({e})") from None

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- reading ---

    def query(self, sql: str, params: Sequence[Any] = ()) -> list[dict[str, Any]]:
        """Rows of a read query as dicts keyed by column; damage is a StoreError."""
        try:
            cursor = self._db.execute(sql, params)
            names = [d[0] for d in cursor.description]
            return [dict(zip(names, row)) for row in cursor.fetchall()]
        except sqlite3.DatabaseError as e:
            raise StoreError(f"{self.path} is damaged ({e})") from None

    def meta(self, key: str) -> str | None:
        rows = self.query("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0]["value"] if rows else None

    def last_complete(self) -> int:
        """The last complete generation, -1 if none."""
        rows = self.query("SELECT MAX(generation) AS g FROM generations WHERE complete = 1")
        return -1 if rows[0]["g"] is None else rows[0]["g"]

    def genome(self, generation: int, species: int, index: int) -> Genome:
        rows = self.query("SELECT genome FROM individuals WHERE generation = ? AND species = ? AND idx = ?",
                          (generation, species, index))
        if not rows:
            raise StoreError(f"{self.path}: no individual {index} of species {species} in generation {generation}")
        return decode_genome(rows[0]["genome"], self._where(generation, species, index))

    def decode(self, row: Mapping[str, Any]) -> Genome:
        """The genome of a row of the individuals table; a damaged one is a StoreError naming
        the run, generation, species and individual."""
        return decode_genome(row["genome"], self._where(row["generation"], row["species"], row["idx"]))

    def _where(self, generation: int, species: int, index: int) -> str:
        return (f"{self.path.parent}: the stored genome of individual {index} of species {species} "
                f"in generation {generation}")

    def table(self, name: str, generation: int | None = None) -> list[dict[str, Any]]:
        """All rows of one of the per-generation tables (optionally of one generation), in key order."""
        if name not in _COLUMNS:
            raise ValueError(f"no table {name!r}")
        key = ", ".join(_KEYS[name])
        where = "" if generation is None else " WHERE generation = ?"
        rows = self.query(f"SELECT * FROM {name}{where} ORDER BY {key}", () if generation is None else (generation,))
        if name == "individuals" and self.schema < 3:
            for row in rows:
                row["standing"], row["reason"] = split_reason(row["reason"])
        if name == "contests" and self.schema < 4:
            for row in rows:
                row["generation_b"] = None
        if name == "contests" and self.schema < 5:
            for row in rows:
                row["behaviour_a"] = row["behaviour_b"] = None
        return rows

    # --- writing ---

    def upgrade(self) -> None:
        """Rewrite an older database as the current schema (genomes as JSON text, standing apart
        from reason, contests with generation_b and the behaviour), in one transaction; nothing to
        do for a current one."""
        if self.schema == SCHEMA_VERSION:
            return
        with _transaction(self._db, self.path):
            if self.schema < 4:
                self._db.execute("ALTER TABLE contests ADD COLUMN generation_b INTEGER")
            self._db.execute("ALTER TABLE contests ADD COLUMN behaviour_a TEXT")
            self._db.execute("ALTER TABLE contests ADD COLUMN behaviour_b TEXT")
            if self.schema < 3:
                self._upgrade_to_3()
            self._db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (str(SCHEMA_VERSION),))
        self.schema = SCHEMA_VERSION

    def _upgrade_to_3(self) -> None:
        """Schemas 1 and 2 to 3, inside upgrade's transaction: standing apart from reason, and
        (schema 1) genomes as JSON text."""
        self._db.execute("ALTER TABLE individuals ADD COLUMN standing TEXT")
        rows = self._db.execute("SELECT DISTINCT reason FROM individuals WHERE reason IS NOT NULL").fetchall()
        self._db.executemany("UPDATE individuals SET standing = ?, reason = ? WHERE reason = ? AND standing IS NULL",
                             [(*split_reason(r), r) for (r,) in rows])
        old = self.schema == 1  # genomes as zlib-compressed JSON
        generations = [r[0] for r in self._db.execute("SELECT DISTINCT generation FROM individuals")] if old else []
        for g in generations:  # a generation at a time, to bound memory
            rows = self._db.execute("SELECT species, idx, genome FROM individuals WHERE generation = ?",
                                    (g,)).fetchall()
            updates = []
            for species, idx, stored in rows:
                try:
                    updates.append((_genome_text(stored), g, species, idx))
                except (zlib.error, UnicodeDecodeError) as e:
                    raise StoreError(f"{self._where(g, species, idx)} is damaged ({e})") from None
            self._db.executemany("UPDATE individuals SET genome = ? WHERE generation = ? AND species = ? "
                                 "AND idx = ?", updates)

    def set_meta(self, entries: Mapping[str, str]) -> None:
        """Set meta entries, all in one transaction."""
        with _transaction(self._db, self.path):
            self._db.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)", entries.items())

    def write_generation(self, generation: Mapping[str, Any], species: Sequence[Mapping[str, Any]],
                         individuals: Sequence[Mapping[str, Any]], contests: Sequence[Mapping[str, Any]]) -> None:
        """Write one generation's rows (dicts keyed by column name) in one transaction,
        replacing any earlier rows of that generation."""
        if self.schema != SCHEMA_VERSION:
            raise StoreError(f"{self.path}: schema version {self.schema}; upgrade() it before writing")
        g = generation["generation"]
        with _transaction(self._db, self.path):
            for name in _COLUMNS:
                self._db.execute(f"DELETE FROM {name} WHERE generation = ?", (g,))
            for name, rows in (("individuals", individuals), ("contests", contests),
                               ("species_metrics", species), ("generations", [generation])):
                columns = _COLUMNS[name]
                self._db.executemany(
                    f"INSERT INTO {name} ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})",
                    [tuple(row[c] if c in row or c not in _OPTIONAL else None for c in columns) for row in rows])


@contextmanager
def _transaction(db: sqlite3.Connection, path: Path | None = None) -> Iterator[None]:
    """One transaction, rolled back on any failure. With `path`, a failed write (a full disk, a
    read-only file: sqlite3.OperationalError, even from COMMIT) is a StoreWriteError naming it."""
    try:
        db.execute("BEGIN IMMEDIATE")
        yield
        db.execute("COMMIT")
    except BaseException as e:
        if db.in_transaction:  # SQLite may have rolled back already (a full disk can)
            with suppress(sqlite3.Error):  # if this fails too, closing the connection rolls back
                db.execute("ROLLBACK")
        if path is not None and isinstance(e, sqlite3.OperationalError):
            raise write_failure(path, e) from None
        raise
