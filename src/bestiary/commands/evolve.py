"""`bestiary evolve|resume|status|best|plot`: run an evolution and look at its results.

The defaults (see RunConfig) are a two-species all-vs-best run, 2 x 30 for 20 generations,
that shows evolution happening in about 2 minutes on a 2-core machine. Values come from RunConfig's defaults, then a
`--config` TOML file, then the options given.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Optional

import typer
from rich import box
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.progress import Progress as RichBar
from rich.table import Table
from rich.text import Text

from bestiary.evolution.config import RunConfig
from bestiary.evolution.patterns import Pattern



def _err() -> Console:
    # Made when used, so each command sees the terminal (and COLUMNS) it runs in.
    return Console(stderr=True)


def _out() -> Console:
    return Console()


RunDir = Annotated[Path, typer.Argument(help="A run directory (holding run.db).", show_default=False)]


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("evolve")(evolve_command)
    app.command("resume")(resume_command)
    app.command("status")(status_command)
    app.command("best")(best_command)
    app.command("plot")(plot_command)


def _fail(message: str, code: int = 1) -> typer.Exit:
    _err().print(f"[red]error:[/red] {escape(message)}")
    return typer.Exit(code)


def _option(help: str, default: object, *names: str) -> Any:
    """An option whose value is None unless given, showing the RunConfig default."""
    return typer.Option(*names, help=help, show_default=str(default))


_D = RunConfig()


def evolve_command(
    config: Annotated[Optional[Path], typer.Option("--config", "-c", help="A run configuration TOML file "
                                                   "(options given here override it).",
                                                   show_default=False)] = None,
    out: Annotated[Optional[Path], _option("The new run directory.", "runs/<date>-<time>", "--out", "-o")] = None,
    species: Annotated[Optional[int], _option("Number of species.", _D.species)] = None,
    population: Annotated[Optional[int], _option("Individuals per species.", _D.population)] = None,
    generations: Annotated[Optional[int], _option("Generations to run.", _D.generations)] = None,
    pattern: Annotated[Optional[Pattern], _option("Competition pattern.", _D.pattern)] = None,
    opponents: Annotated[Optional[int], _option("k, the opponents per individual for k-random.",
                                                _D.opponents)] = None,
    survival: Annotated[Optional[float], _option("Fraction surviving each generation.", _D.survival)] = None,
    asexual: Annotated[Optional[float], _option("Chance a child is a mutated copy.", _D.asexual)] = None,
    crossover: Annotated[Optional[float], _option("Chance a child is a crossover.", _D.crossover)] = None,
    graft: Annotated[Optional[float], _option("Chance a child is a graft.", _D.graft)] = None,
    seed: Annotated[Optional[int], _option("Random seed.", _D.seed)] = None,
    seconds: Annotated[Optional[float], _option("Simulated seconds per contest.", _D.contest.seconds)] = None,
    workers: Annotated[Optional[int], _option("Worker processes, 0 for one per CPU; never changes results.",
                                              _D.workers)] = None,
    seed_genome: Annotated[Optional[list[Path]], _option(
        "Seed a species from a genome file (repeat: the i-th seeds species i).", "random", "--seed-genome")] = None,
    straggler_fraction: Annotated[Optional[float], _option(
        "Fraction of each generation's contests, the costliest, that are cut.", _D.straggler_fraction)] = None,
    max_cost: Annotated[Optional[int], _option("Work budget per contest; contests over it are cut.",
                                               "none")] = None,
    initial_rounds: Annotated[Optional[int], _option("At most this many rounds redraw generation 0.",
                                                     _D.initial_rounds)] = None,
) -> None:
    """Evolve creatures by competition into a new run directory."""
    from bestiary.evolution import config as config_io
    from bestiary.evolution.config import ConfigError
    from bestiary.evolution.run import default_out, evolve
    from bestiary.genome.io import is_example
    from bestiary.store import StoreError

    options: dict[str, Any] = {
        "species": species, "population": population, "generations": generations,
        "pattern": pattern.value if pattern is not None else None, "opponents": opponents,
        "survival": survival, "asexual": asexual, "crossover": crossover, "graft": graft, "seed": seed,
        "workers": workers, "straggler_fraction": straggler_fraction, "contest_max_cost": max_cost,
        "initial_rounds": initial_rounds,
        "seed_genomes": [str(p if is_example(p) else p.resolve()) for p in seed_genome] if seed_genome else None,
    }
    try:
        base = config_io.load(config) if config is not None else RunConfig()
        data = config_io.to_dict(base)
        data.update({k: v for k, v in options.items() if v is not None})
        if seconds is not None:
            data["contest"]["seconds"] = seconds
        run_config = config_io.from_dict(data)
    except ConfigError as e:
        raise _fail(str(e), 2) from None
    out = out if out is not None else default_out()
    _err().print(f"Evolving into [bold]{escape(str(out))}[/bold]: {_summary(run_config)}")
    try:
        with _Bars() as bars:
            run = evolve(run_config, out, progress=bars)
    except (ConfigError, StoreError, ValueError) as e:
        raise _fail(str(e), 2 if isinstance(e, ConfigError) else 1) from None
    except KeyboardInterrupt:
        raise _fail(f"interrupted; continue with `bestiary resume {out}`", 130) from None
    _err().print(f"Done: {run.generations} generations in {escape(str(run.path))}. "
               f"Next: `bestiary status {run.path}`, `bestiary plot {run.path}`.")


def resume_command(
    run: RunDir,
    generations: Annotated[Optional[int], typer.Option(help="Change the planned number of generations "
                                                       "(e.g. to extend a finished run).",
                                                       show_default=False)] = None,
    workers: Annotated[Optional[int], typer.Option(help="Worker processes, 0 for one per CPU.",
                                                   show_default=False)] = None,
    force: Annotated[bool, typer.Option("--force", help="Continue even under another physics version or "
                                        "other library versions than the run was written with; the run "
                                        "is then marked as no longer reproducible.")] = False,
) -> None:
    """Continue a run from its last complete generation, exactly as if never interrupted."""
    from bestiary.evolution.config import ConfigError
    from bestiary.evolution.run import open_run, resume
    from bestiary.store import StoreError

    try:
        before = open_run(run)
        config = before.config
        if generations is not None:
            from dataclasses import replace

            config = replace(config, generations=generations)
        if before.generations >= config.generations:
            _err().print(f"{escape(str(run))} is complete ({before.generations} generations); nothing to do.")
            return
        _err().print(f"Resuming {escape(str(run))} at generation {before.generations}: {_summary(config)}")
        with _Bars() as bars:
            done = resume(run, progress=bars, generations=generations, workers=workers, force=force)
    except (ConfigError, StoreError, ValueError) as e:
        raise _fail(str(e), 2 if isinstance(e, ConfigError) else 1) from None
    except KeyboardInterrupt:
        raise _fail(f"interrupted; continue with `bestiary resume {run}`", 130) from None
    _err().print(f"Done: {done.generations} generations in {escape(str(done.path))}.")


def status_command(run: RunDir) -> None:
    """Show a run's configuration and a table of its generations."""
    from bestiary.evolution.run import open_run
    from bestiary.store import StoreError

    try:
        opened = open_run(run)
        metrics = opened.metrics
        not_reproducible = opened.reproducibility_note
    except (StoreError, ValueError) as e:
        raise _fail(str(e)) from None
    config = opened.config
    _out().print(f"[bold]{escape(str(run))}[/bold]: {_summary(config)}")
    _out().print(f"{len(metrics)} of {config.generations} generations complete.")
    if not_reproducible is not None:
        _out().print(f"Not reproducible: {escape(not_reproducible)}.")
    table = Table(box=None, padding=(0, 1), collapse_padding=True, pad_edge=False,
                  caption="fit: best relative fitness; dist: best distance to the cube (m); "
                          "parts: mean parts of the viable; ok: viable members")
    for name in ("gen", "contests", "cut"):
        table.add_column(name, justify="right", no_wrap=True)
    for s in range(config.species):
        for name in ("fit", "dist", "parts", "ok"):
            table.add_column(f"{_letter(s)} {name}", justify="right", no_wrap=True)
    table.add_column("time s", justify="right", no_wrap=True)
    for m in metrics:
        cells = [str(m["generation"]), str(m["contests"]), str(m["cut"])]
        for s in range(config.species):
            cells += [f"{m['best_fitness'][s]:.3f}", _number(m["best_distance"][s], 2),
                      _number(m["mean_parts"][s], 1), str(m["viable"][s])]
        cells.append(f"{m['wall_seconds']:.0f}")
        table.add_row(*cells)
    _out().print(table)


def best_command(
    run: RunDir,
    gen: Annotated[Optional[int], typer.Option("--gen", "-g", help="Generation [default: the last complete].",
                                               show_default=False)] = None,
    species: Annotated[int, typer.Option("--species", "-s", help="Species (0 = A).")] = 0,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="Genome file to write; standard "
                                                   "output if left out.", show_default=False)] = None,
) -> None:
    """Write the genome of the fittest individual of a species in a generation."""
    from bestiary.evolution.run import open_run
    from bestiary.genome.io import dumps, save
    from bestiary.store import StoreError

    try:
        genome = open_run(run).best(gen, species)
    except (StoreError, ValueError) as e:
        raise _fail(str(e)) from None
    if output is None:
        typer.echo(dumps(genome))
    else:
        save(genome, output)
        _err().print(f"Wrote {escape(str(output))}.")


def plot_command(
    run: RunDir,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="Image file "
                                                   "[default: RUN/fitness.png].", show_default=False)] = None,
) -> None:
    """Plot each species' best relative fitness (the paper's Figure 8) and best distance to the cube."""
    from bestiary.evolution.run import open_run
    from bestiary.store import StoreError
    from bestiary.viz.plot import plot_fitness

    try:
        opened = open_run(run)
        metrics = opened.metrics
    except (StoreError, ValueError) as e:
        raise _fail(str(e)) from None
    if not metrics:
        raise _fail(f"{run}: no generation is complete yet")
    output = output if output is not None else run / "fitness.png"
    plot_fitness(metrics, output, title=f"{run.name}: best of each species")
    _err().print(f"Wrote {escape(str(output))}.")


# --- display ---


def _letter(species: int) -> str:
    from bestiary.viz.plot import SPECIES_NAMES

    return SPECIES_NAMES[species]


def _number(value: float | None, digits: int = 3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _summary(config: Any) -> str:
    return (f"{config.species} species x {config.population}, {config.generations} generations, "
            f"{config.pattern}, {config.contest.seconds:g} s contests, seed {config.seed}")


class _Rate(ProgressColumn):
    """Tasks per second of the current batch."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("" if speed is None else f"{speed:.1f}/s", style="progress.data.speed")


class _Bars:
    """Draws the run's progress: a bar for the batch under way and one line per generation."""

    def __init__(self) -> None:
        self.bar = RichBar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), _Rate(),
                           TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
                           console=_err(), transient=True)
        self.task: Any = None

    def __enter__(self) -> _Bars:
        self.bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.stop()

    # Progress protocol (bestiary.evolution.run.Progress)
    def batch(self, generation: int, label: str, total: int) -> None:
        if self.task is not None:
            self.bar.remove_task(self.task)
        self.task = self.bar.add_task(f"gen {generation} {label}", total=total)

    def advance(self, done: int, total: int) -> None:
        self.bar.update(self.task, completed=done)

    def generation(self, metrics: dict[str, Any]) -> None:
        if self.task is not None:
            self.bar.remove_task(self.task)
            self.task = None
        parts = []
        for s in range(len(metrics["best_fitness"])):
            parts.append(f"{_letter(s)}: best {metrics['best_fitness'][s]:.3f}, "
                         f"dist {_number(metrics['best_distance'][s])} m, "
                         f"parts {_number(metrics['mean_parts'][s], 1)}")
        cut = f", {metrics['cut']} cut" if metrics["cut"] else ""
        self.bar.console.print(f"gen {metrics['generation']:>3}  " + "  |  ".join(parts)
                               + f"  ({metrics['contests']} contests{cut}, {metrics['wall_seconds']:.1f} s)")
