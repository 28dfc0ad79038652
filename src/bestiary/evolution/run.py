"""Evolution runs, the driver: the generation loop, its run directory, and the Python API.

    run = evolve(RunConfig(population=20), out="runs/first")
    run.metrics[-1]["best_fitness"]      # per species
    run.best(species=1)                  # a Genome
    run = resume("runs/first")           # after an interruption
    run = open_run("runs/first")         # read only
    run = evolve(config, progress="notebook")   # a progress bar in a Jupyter notebook
    run.frame()                          # Run.metrics as a pandas DataFrame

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
import html
import json
import os
import secrets
import shutil
import sqlite3
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Any, TextIO

from bestiary import tasks, versions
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

__all__ = ["CONFIG_NAME", "NotebookProgress", "Progress", "Run", "default_out", "evolve", "load_seed_genomes",
           "open_run", "resume"]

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
           progress: Progress | str | None = None) -> Run:
    """Run an evolution into a new directory `out` (default: a dated name under runs/).

    An existing non-empty `out` is refused (use `resume`). Without an evaluator, one is made
    for `config.workers` and closed at the end; a given one is left open. `progress` is told
    of the run's progress as it goes (a `Progress`: each batch of contests, the tasks done, each
    generation written); "notebook" draws a progress bar in a Jupyter notebook and plain lines
    elsewhere (`NotebookProgress`), "text" plain lines; None says nothing.
    """
    progress = _progress(progress)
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


def resume(path: str | Path, evaluator: Evaluator | None = None, progress: Progress | str | None = None,
           *, generations: int | None = None, workers: int | None = None, force: bool = False) -> Run:
    """Continue a run from its last complete generation, exactly as if never interrupted.

    `generations` extends (or shortens) the run's planned length; `workers` overrides the
    worker count (neither changes the generations already planned). A run written under another
    environment (`bestiary.versions`; a run.db that predates the record counts as another) is
    refused with a StoreError saying what differs, unless `force`: it then continues and is
    marked as no longer reproducible (Run.reproducible, Run.reproducibility_note). `progress`
    as in `evolve`.
    """
    progress = _progress(progress)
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


# --- progress ---

PROGRESS_NAMES = ("notebook", "text")


def _progress(progress: Progress | str | None) -> Progress:
    """The Progress that `progress` names (evolve's argument); ValueError for an unknown name."""
    if progress is None:
        return Progress()
    if isinstance(progress, str):
        if progress not in PROGRESS_NAMES:
            raise ValueError(f"progress: {progress!r} is neither a Progress nor one of "
                             f"{', '.join(repr(n) for n in PROGRESS_NAMES)}")
        return NotebookProgress(text=progress == "text" or None)
    return progress


def _clock(seconds: float) -> str:
    seconds = max(0, round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


class NotebookProgress(Progress):
    """A run's progress in a Jupyter notebook: `evolve(config, progress="notebook")`.

    In a notebook (an IPython kernel) it is one output that updates in place: a bar over the
    run's generations with the time elapsed and left, a bar over the batch of contests under way,
    and a line per generation written (each species' best fitness and score, the contests, the
    time taken). It is HTML (a `<progress>` element) with a plain-text twin, drawn through
    IPython's display updates, so it needs no widget library and a notebook saved or exported
    after the run still shows where it ended. Elsewhere (a script, a terminal IPython), or with
    `text=True`, it prints plain lines to `out` (default standard output): a line as each batch
    starts and one per generation. The driver tells it the generations planned (`plan`).
    `every`: seconds between two redraws while a batch runs.
    """

    def __init__(self, text: bool | None = None, out: TextIO | None = None, every: float = 0.25) -> None:
        self.text = not _in_kernel() if text is None else text
        self.out, self.every = out, every
        self.first, self.unit = 0, "m"
        self.planned: int | None = None
        self.lines: list[str] = []
        self.label, self.done, self.total = "", 0, 0
        self.complete: int | None = None  # generations complete, once one is written
        self.started: float | None = None
        self._drawn = 0.0
        self._handle: Any = None

    def plan(self, first: int, generations: int, unit: str = "m") -> None:
        """A run starts: it goes from generation `first` to `generations` - 1 and its score is in
        `unit` (the driver calls this; a NotebookProgress used again draws a new output)."""
        self.first, self.planned, self.unit = first, generations, unit
        self.lines, self.complete, self.started, self._handle = [], None, None, None
        self.label, self.done, self.total = "", 0, 0

    # Progress protocol
    def batch(self, generation: int, label: str, total: int) -> None:
        if self.started is None:
            self.started = time.perf_counter()
        self.label, self.done, self.total = f"gen {generation} {label}", 0, total
        if self.text:
            self._print(f"{self.label}: {total} tasks")
        else:
            self._draw(force=True)

    def advance(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        if not self.text:
            self._draw()

    def generation(self, metrics: dict[str, Any]) -> None:
        if self.started is None:
            self.started = time.perf_counter()
        self.lines.append(self._line(metrics))
        self.label, self.done, self.total = "", 0, 0
        self.complete = metrics["generation"] + 1
        if self.text:
            self._print(self.lines[-1])
        else:
            self._draw(force=True)

    def _line(self, m: dict[str, Any]) -> str:
        """One generation: each species' best fitness and score, the contests and the time."""
        def score(d: float | None) -> str:
            return "-" if d is None else f"{d:.2f} {self.unit}"

        species = "  ".join(f"{'ABCDEFGHIJKLMNOP'[s]} best {m['best_fitness'][s]:.3f}, {score(m['best_distance'][s])}"
                            for s in range(len(m["best_fitness"])))
        cut = f", {m['cut']} cut" if m["cut"] else ""
        return f"gen {m['generation']}: {species} ({m['contests']} contests{cut}, {m['wall_seconds']:.1f} s)"

    def _print(self, line: str) -> None:
        print(line, file=self.out or sys.stdout, flush=True)

    def _state(self) -> tuple[str, float | None]:
        """The run's line (generations, elapsed, left) and the share of it done (None: unknown)."""
        elapsed = time.perf_counter() - (self.started or time.perf_counter())
        complete = self.complete if self.complete is not None else self.first
        if self.planned is None:
            return f"{complete} generations complete, {_clock(elapsed)} elapsed", None
        todo = max(1, self.planned - self.first)
        share = min(1.0, (complete - self.first + (self.done / self.total if self.total else 0.0)) / todo)
        if complete >= self.planned:
            return f"done: {self.planned} of {self.planned} generations, {_clock(elapsed)}", 1.0
        left = f", about {_clock(elapsed * (1 - share) / share)} left" if share > 0 else ""
        return f"{complete} of {self.planned} generations complete, {_clock(elapsed)} elapsed{left}", share

    def _draw(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._drawn < self.every:
            return
        self._drawn = now
        from IPython.display import display

        head, share = self._state()
        batch = f"{self.label}: {self.done}/{self.total}" if self.label else ""
        plain = "\n".join([head, *([batch] if batch else []), *self.lines])
        escape = html.escape
        bar = (f'<progress class="run" max="1000" value="{round(1000 * share)}" style="width: 100%;"></progress>'
               if share is not None else "")
        under_way = (f'<div>{escape(batch)}</div><progress class="batch" max="{self.total}" value="{self.done}" '
                     f'style="width: 100%;"></progress>' if batch else "")
        lines = (f'<pre style="max-height: 12em; overflow: auto; margin: 4px 0;">{escape(chr(10).join(self.lines))}</pre>'
                 if self.lines else "")
        page = (f'<div class="bestiary-progress" style="font-size: 13px; max-width: 60em;">'
                f"<div>{escape(head)}</div>{bar}{under_way}{lines}</div>")
        bundle = {"text/html": page, "text/plain": plain}
        if self._handle is None:
            self._handle = display(bundle, raw=True, display_id=True)
        else:
            self._handle.update(bundle, raw=True)


def _in_kernel() -> bool:
    """Whether this runs in an IPython kernel (a notebook), whose outputs show HTML."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return shell is not None and getattr(shell, "kernel", None) is not None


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


def _continue(path: Path, evaluator: Evaluator | None, progress: Progress,
              changes: dict[str, Any] | None = None, force: bool = False) -> Run:
    with _Lock(path), Store.open(path, write=True, check=True) as store:  # never write into a damaged file
        config = stored_config(store)
        if changes:
            config = config_io.from_dict({**config_io.to_dict(config), **changes})
        last = store.last_complete()
        if isinstance(progress, NotebookProgress):
            progress.plan(last + 1, config.generations, tasks.get(config.task).score_kind.unit)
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

