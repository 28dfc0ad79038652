"""Evolution runs, the driver: the generation loop, its run directory, and the Python API.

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

Each generation is evaluated and scored by `bestiary.evolution.generation`, written to run.db in
one transaction, and bred from what was stored. A run killed at any moment resumes from its last
complete generation and produces exactly what an uninterrupted one would: every random draw
comes from a stream named by (seed, generation, species, purpose) and every contest is a
deterministic function of its two genomes and the contest configuration. `Run` and `open_run`
(reading a run) live in `bestiary.evolution.record` and are imported here too.
"""

from __future__ import annotations

import errno
import json
import os
import secrets
import shutil
import sqlite3
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from bestiary import versions
from bestiary.cluster import evaluator_for
from bestiary.compute import CachingEvaluator, Evaluator
from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.generation import Hall, Progress, evaluate, first_generation, generation_rows
from bestiary.evolution.record import Run, load_population, metrics_entry, open_run, stored_config
from bestiary.evolution.reproduce import next_generation
from bestiary.genome.io import dumps as genome_dumps
from bestiary.genome.io import load as genome_load
from bestiary.genome.io import loads as genome_loads
from bestiary.genome.model import Genome
from bestiary.genome.validate import GenomeError
from bestiary.store import Store, StoreError, write_reason

__all__ = ["CONFIG_NAME", "Progress", "Run", "default_out", "evolve", "load_seed_genomes", "open_run", "resume"]

CONFIG_NAME = "config.toml"


# --- the Python API ---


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
        config = stored_config(store)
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
            members = load_population(store, last, config) if last >= 0 else None
            hall = Hall(config)
            for g in range(last + 1):
                hall.add(store, g)
            for g in range(last + 1, config.generations):
                started = time.perf_counter()
                if members is None:
                    members, contests, rounds = first_generation(config, seeds, evaluator, progress)
                else:
                    members = [next_generation(members[s], seed=config.seed, generation=g, species=s,
                                               survival=config.survival, ratios=config.ratios,
                                               mutation=config.mutation)
                               for s in range(config.species)]
                    contests, rounds = evaluate(g, members, config, evaluator, progress, 0, hall), 1
                rows = generation_rows(g, members, contests, rounds, time.perf_counter() - started, config.task)
                store.write_generation(*rows)
                # Breed from what was stored, so an uninterrupted run and a resumed one read
                # the same data. The genomes just encoded are reused rather than decoded again
                # (a second a generation at 2 x 300): decoding their text gives them back
                # exactly (tests/evolution/test_reproduce.py).
                encoded = {row["genome"]: m.genome for row, m in zip(rows[2], (m for sp in members for m in sp))}
                members = load_population(store, g, config, encoded)
                hall.add(store, g)
                progress.generation(metrics_entry(rows[0], rows[1]))
        finally:
            if own:
                evaluator.close()
    return Run(path, check=False)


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

