"""Contests between fixed creatures, played once: the judge behind tournaments and analyses.

A `Referee` plays each pair of genomes from both starting sides (each creature once as `a`, the
side placed first, and once as `b`, turned by 180°) and from every start it is given: the
paper's exact start, and optionally `jitters` seeded jitters of it (`ContestConfig.placement_seed`
0, 1, ..., as `bestiary contest --seed`). The contests run on the evaluators evolution uses
(`bestiary.compute`), so they run in parallel and each is a deterministic function of its two
genomes and its configuration: the number of workers never changes a result.

Results are kept in a SQLite file (the cache), keyed by the SHA-256 of each genome's canonical
JSON and of the contest configuration with the physics version, so a second tournament, or one
that was interrupted, plays only what is missing. The contests are played in chunks and each
chunk is committed when it finishes. Schema:

    configs(hash TEXT PRIMARY KEY, config TEXT)    the ContestConfig (JSON) and physics version
    genomes(hash TEXT PRIMARY KEY, genome TEXT)    genome JSON (the genome file format, compact)
    contests(a TEXT, b TEXT, config TEXT, fitness_a REAL, fitness_b REAL, result TEXT)
        PRIMARY KEY (a, b, config): genome hashes, `a` on the first side; result is
        ContestResult.to_dict() as JSON

A contest's outcome for a side is a win when its fitness exceeds the other's by more than
`DRAW_MARGIN`, a loss when it falls short by more, else a draw (two disqualified creatures, a
cut contest, or scoring distances within about half a percent of each other).
"""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Protocol

from bestiary.compute import Match, make_evaluator
from bestiary.contest import ContestConfig, ContestResult
from bestiary.genome.io import to_dict
from bestiary.genome.model import Genome
from bestiary.store import write_reason
from bestiary.versions import PHYSICS_VERSION

DRAW_MARGIN = 0.01  # fitness difference (of 2) within which a contest is a draw
CHUNK = 32  # contests per committed chunk (an interrupted tournament loses at most one chunk)
MAX_JITTERS = 100

ProgressCallback = Callable[[int, int], None]  # (contests done, contests to play)


class Evaluates(Protocol):
    """What a Referee needs of an evaluator (`bestiary.compute`'s all qualify)."""

    def evaluate(self, tasks: Sequence[Any], progress: ProgressCallback | None = None) -> list[Any]: ...

    def close(self) -> None: ...


def genome_key(genome: Genome) -> str:
    """The SHA-256 (hex) of a genome's canonical JSON: equal genomes, equal keys."""
    return _digest(to_dict(genome))


def config_key(config: ContestConfig) -> str:
    """The SHA-256 (hex) of a contest configuration together with the physics version."""
    return _digest(_config_record(config))


# Fields added to ContestConfig after caches were first written, left out of the key at these
# defaults, so a cache keeps its keys across the addition.
_ADDED_LATER = {"target_shift": 0.0}


def _config_record(config: ContestConfig) -> dict[str, Any]:
    fields = {k: v for k, v in asdict(config).items() if not (k in _ADDED_LATER and v == _ADDED_LATER[k])}
    return {"physics": PHYSICS_VERSION, "config": fields}


def _digest(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def thin(count: int, every: int = 1) -> tuple[int, ...]:
    """Generations 0, every, 2 * every, ... below `count`, and always the last one."""
    if count <= 0:
        return ()
    kept = list(range(0, count, every))
    if kept[-1] != count - 1:
        kept.append(count - 1)
    return tuple(kept)


def outcome(mine: float, theirs: float, margin: float = DRAW_MARGIN) -> int:
    """+1 a win, -1 a loss, 0 a draw, for the side with fitness `mine`."""
    if mine - theirs > margin:
        return 1
    if theirs - mine > margin:
        return -1
    return 0


@dataclass(frozen=True)
class Record:
    """How one creature fared against another over every contest of the pair (both sides,
    every start): counts, and the mean fitness of each side (0 to 2, 1 is even)."""

    contests: int
    wins: int
    draws: int
    losses: int
    fitness: float
    opponent_fitness: float

    @property
    def margin(self) -> int:
        """Wins minus losses: positive when the creature beat its opponent."""
        return self.wins - self.losses


class ResultStore:
    """The cache: a SQLite file of contest results (see the module docstring), or memory."""

    def __init__(self, path: str | Path | None) -> None:
        self.path = None if path is None else Path(path)
        try:
            self._db = sqlite3.connect(":memory:" if path is None else str(path), isolation_level=None)
            self._db.execute("PRAGMA busy_timeout=10000")
            if path is not None:
                self._db.execute("PRAGMA journal_mode=WAL")
            self._db.executescript(
                "CREATE TABLE IF NOT EXISTS configs(hash TEXT PRIMARY KEY, config TEXT NOT NULL);"
                "CREATE TABLE IF NOT EXISTS genomes(hash TEXT PRIMARY KEY, genome TEXT NOT NULL);"
                "CREATE TABLE IF NOT EXISTS contests(a TEXT NOT NULL, b TEXT NOT NULL, config TEXT NOT NULL,"
                " fitness_a REAL NOT NULL, fitness_b REAL NOT NULL, result TEXT NOT NULL,"
                " PRIMARY KEY (a, b, config));"
            )
        except sqlite3.Error as e:
            raise OSError(f"{path}: cannot open the results file ({e})") from None

    def fitness(self, a: str, b: str, config: str) -> tuple[float, float] | None:
        """The two fitnesses of a stored contest, or None if it was never played."""
        row = self._db.execute("SELECT fitness_a, fitness_b FROM contests WHERE a = ? AND b = ? AND config = ?",
                               (a, b, config)).fetchone()
        return None if row is None else (row[0], row[1])

    def result(self, a: str, b: str, config: str) -> ContestResult | None:
        """The whole stored result of a contest, or None."""
        row = self._db.execute("SELECT result FROM contests WHERE a = ? AND b = ? AND config = ?",
                               (a, b, config)).fetchone()
        return None if row is None else _decode(json.loads(row[0]))

    def add(self, played: Iterable[tuple[Match, str, str, str, ContestResult]]) -> None:
        """Store contests (task, key of a, key of b, config key, result) in one transaction; a
        failed write (a full disk, ...) is an OSError naming the file."""
        try:
            self._add(played)
        except sqlite3.Error as e:
            raise OSError(f"{self.path}: cannot write the results file ({write_reason(e)})") from None

    def _add(self, played: Iterable[tuple[Match, str, str, str, ContestResult]]) -> None:
        with self._db:
            self._db.execute("BEGIN")
            for task, a, b, c, result in played:
                self._db.execute("INSERT OR IGNORE INTO configs VALUES (?, ?)",
                                 (c, json.dumps(_config_record(task.config), sort_keys=True)))
                for key, genome in ((a, task.a), (b, task.b)):
                    assert genome is not None  # a Referee plays no solo trials
                    self._db.execute("INSERT OR IGNORE INTO genomes VALUES (?, ?)",
                                     (key, json.dumps(to_dict(genome), separators=(",", ":"))))
                self._db.execute("INSERT OR REPLACE INTO contests VALUES (?, ?, ?, ?, ?, ?)",
                                 (a, b, c, result.fitness[0], result.fitness[1], json.dumps(result.to_dict())))

    def count(self) -> int:
        """How many contests are stored."""
        return int(self._db.execute("SELECT COUNT(*) FROM contests").fetchone()[0])

    def close(self) -> None:
        self._db.close()


def _decode(data: dict[str, Any]) -> ContestResult:
    """A ContestResult from its to_dict() form (None distances back to infinity)."""
    fixed = dict(data)
    for key in ("distance", "reach"):
        fixed[key] = tuple(math.inf if x is None else x for x in fixed[key])
    for key in ("fitness", "disqualified", "control"):
        fixed[key] = tuple(fixed[key])
    return ContestResult(**fixed)


class Referee:
    """Plays pairs of genomes from both sides and every start, through the cache.

    `cache` is the SQLite file of results (None: kept in memory only). `evaluator` runs the
    contests; if None, a process pool of `workers` (0: one per CPU) is made the first time
    something is left to play, so a fully cached call starts no process. `played` counts the
    contests this referee actually ran. Close it (or use `with`) to release the pool and file.
    """

    def __init__(self, config: ContestConfig = ContestConfig(), jitters: int = 0,
                 cache: str | Path | None = None, evaluator: Evaluates | None = None, workers: int = 0,
                 margin: float = DRAW_MARGIN) -> None:
        self.config, self.jitters, self.margin = config, jitters, margin
        self.starts: tuple[int | None, ...] = (None, *range(jitters))
        self._configs = [replace(config, placement_seed=s) for s in self.starts]
        self._config_keys = [config_key(c) for c in self._configs]
        self.store = ResultStore(cache)
        self._evaluator, self._own_evaluator, self._workers = evaluator, evaluator is None, workers
        self.played = 0
        self._keys: dict[int, tuple[Genome, str]] = {}  # id -> (the genome, kept alive; its key)

    def contests(self, a: Genome, b: Genome) -> list[tuple[Match, str, str, str]]:
        """Every contest of the pair: both sides, each start (task, key of a, key of b, config key)."""
        ka, kb = self._key(a), self._key(b)
        return [task for config, c in zip(self._configs, self._config_keys)
                for task in ((Match(a, b, config), ka, kb, c), (Match(b, a, config), kb, ka, c))]

    def play(self, pairs: Iterable[tuple[Genome, Genome]], progress: ProgressCallback | None = None) -> int:
        """Play every contest of `pairs` not in the cache (each distinct contest once); return
        how many were played."""
        todo: dict[tuple[str, str, str], tuple[Match, str, str, str]] = {}
        for a, b in pairs:
            for task in self.contests(a, b):
                key = task[1:]
                if key not in todo and self.store.fitness(*key) is None:
                    todo[key] = task
        tasks = list(todo.values())
        if progress is not None:
            progress(0, len(tasks))
        for start in range(0, len(tasks), CHUNK):
            chunk = tasks[start:start + CHUNK]

            def forward(done: int, total: int, start: int = start) -> None:
                if progress is not None:
                    progress(start + done, len(tasks))

            results = self.evaluator.evaluate([t[0] for t in chunk], forward)
            self.store.add((*t, r) for t, r in zip(chunk, results))
            self.played += len(chunk)
        return len(tasks)

    def record(self, a: Genome, b: Genome) -> Record:
        """How `a` fared against `b` over the pair's contests; every one must have been played."""
        mine: list[float] = []
        theirs: list[float] = []
        for k, (_, ka, kb, c) in enumerate(self.contests(a, b)):
            fitness = self.store.fitness(ka, kb, c)
            if fitness is None:
                raise RuntimeError("record() of a pair whose contests were not all played")
            first = k % 2 == 0  # contests() alternates: a first, then b first
            mine.append(fitness[0] if first else fitness[1])
            theirs.append(fitness[1] if first else fitness[0])
        results = [outcome(m, t, self.margin) for m, t in zip(mine, theirs)]
        n = len(results)
        return Record(n, results.count(1), results.count(0), results.count(-1), sum(mine) / n, sum(theirs) / n)

    def results(self, a: Genome, b: Genome) -> list[ContestResult]:
        """The pair's stored contests in `contests()` order (a first, then b first, per start);
        every one must have been played."""
        found = [self.store.result(ka, kb, c) for _, ka, kb, c in self.contests(a, b)]
        if any(r is None for r in found):
            raise RuntimeError("results() of a pair whose contests were not all played")
        return [r for r in found if r is not None]

    def _key(self, genome: Genome) -> str:
        """genome_key, remembered per genome object (a champion meets many opponents)."""
        known = self._keys.get(id(genome))
        if known is None or known[0] is not genome:
            known = self._keys[id(genome)] = (genome, genome_key(genome))
        return known[1]

    @property
    def evaluator(self) -> Evaluates:
        """The evaluator, made on first use when none was given."""
        if self._evaluator is None:
            self._evaluator = make_evaluator(self._workers)
        return self._evaluator

    def close(self) -> None:
        """Release the evaluator (if this referee made it) and the cache file."""
        if self._own_evaluator and self._evaluator is not None:
            self._evaluator.close()
            self._evaluator = None
        self.store.close()

    def __enter__(self) -> Referee:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
