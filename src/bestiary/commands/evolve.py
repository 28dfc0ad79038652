"""`bestiary evolve|resume|status|best|plot`: run an evolution and look at its results.

The defaults (see RunConfig) are a two-species all-vs-best run, 2 x 30 for 20 generations,
that shows evolution happening: `make run` (the README says how long it takes). Values come from
RunConfig's defaults, then a `--config` TOML file, then the options given.
"""

from __future__ import annotations

import math
import sys
from contextlib import closing, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Optional

import typer
from rich.console import Group
from rich.live import Live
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

from bestiary.cluster import ClusterError
from bestiary.commands import common
from bestiary.commands.cluster import (
    ADDRESS_HELP,
    EVALUATOR_HELP,
    EvaluatorKind,
    cluster_options,
    preflight,
    resumed_evaluator,
)
from bestiary.commands.common import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_USAGE, fail, note
from bestiary.commands.contest import TaskName
from bestiary.evolution.config import RunConfig
from bestiary.evolution.patterns import Pattern

if TYPE_CHECKING:
    from bestiary.evolution.run import Progress
else:  # the run (and MuJoCo behind it) loads only when a command runs; _Bars has every method anyway
    Progress = object

RunDir = Annotated[Path, typer.Argument(help="A run directory (holding run.db).", show_default=False)]


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("evolve")(evolve_command)
    app.command("resume")(resume_command)
    app.command("status")(status_command)
    app.command("best")(best_command)
    app.command("plot")(plot_command)


def _option(help: str, default: object, *names: str, panel: str | None = None) -> Any:
    """An option whose value is None unless given, showing the RunConfig default."""
    return typer.Option(*names, help=help, show_default=str(default), rich_help_panel=panel)


_D = RunConfig()
RUN, EVOLUTION, CONTEST, COMPUTE = common.RUN_PANEL, common.EVOLUTION_PANEL, common.CONTEST_PANEL, common.COMPUTE_PANEL


def evolve_command(
    config: Annotated[Optional[Path], typer.Option("--config", "-c", help="A run configuration TOML file "
                                                   "(options given here override it; the repository's examples/run.toml lists "
                                                   "every setting).", show_default=False, rich_help_panel=RUN)] = None,
    out: Annotated[Optional[Path], _option("The new run directory.", "runs/<date>-<time>", "--out", "-o",
                                           panel=RUN)] = None,
    generations: Annotated[Optional[int], _option("Generations to run.", _D.generations, panel=RUN)] = None,
    seed: Annotated[Optional[int], _option("Random seed.", _D.seed, panel=RUN)] = None,
    species: Annotated[Optional[int], _option("Number of species; they are named A, B, ... (in the line per "
                                              "generation, `status`, `best --species`).", _D.species,
                                              panel=EVOLUTION)] = None,
    population: Annotated[Optional[int], _option("Individuals per species.", _D.population, panel=EVOLUTION)] = None,
    pattern: Annotated[Optional[Pattern], typer.Option(
        metavar="<pattern>", help="Competition pattern: " + ", ".join(p.value for p in Pattern) + ".",
        show_default=str(_D.pattern), rich_help_panel=EVOLUTION)] = None,
    opponents: Annotated[Optional[int], _option("k, the opponents per individual for k-random.",
                                                _D.opponents, panel=EVOLUTION)] = None,
    hall_of_fame: Annotated[Optional[int], _option(
        "K: each individual also meets K champions drawn from the other species' earlier generations "
        "(0: none).", _D.hall_of_fame, "--hall-of-fame", panel=EVOLUTION)] = None,
    hall_of_fame_only: Annotated[bool, typer.Option(
        "--hall-of-fame-only", help="Meet the hall-of-fame champions instead of the pattern's opponents "
        "(from generation 1 on).", rich_help_panel=EVOLUTION)] = False,
    survival: Annotated[Optional[float], _option("Fraction surviving each generation.", _D.survival,
                                                 panel=EVOLUTION)] = None,
    asexual: Annotated[Optional[float], _option("Chance a child is a mutated copy.", _D.asexual,
                                                panel=EVOLUTION)] = None,
    crossover: Annotated[Optional[float], _option("Chance a child is a crossover.", _D.crossover,
                                                  panel=EVOLUTION)] = None,
    graft: Annotated[Optional[float], _option("Chance a child is a graft.", _D.graft, panel=EVOLUTION)] = None,
    seed_genome: Annotated[Optional[list[Path]], typer.Option(
        "--seed-genome", metavar="<path>", help="Seed a species from a genome file or example:NAME (repeat: the "
        "first seeds species A, the second B, ...).", show_default="random", rich_help_panel=EVOLUTION)] = None,
    initial_rounds: Annotated[Optional[int], _option("At most this many rounds redraw generation 0.",
                                                     _D.initial_rounds, panel=EVOLUTION)] = None,
    task: Annotated[Optional[TaskName], _option("What a trial asks: the contest for the cube, or walking, "
                                                "swimming, jumping or following a light alone (then the pattern is solo, one species, "
                                                "unless given).", _D.task, panel=CONTEST)] = None,
    seconds: Annotated[Optional[float], _option("Simulated seconds per contest.", _D.contest.seconds,
                                                panel=CONTEST)] = None,
    straggler_fraction: Annotated[Optional[float], _option(
        "Fraction of each generation's contests, the costliest, that are cut.", _D.straggler_fraction,
        panel=CONTEST)] = None,
    max_cost: Annotated[Optional[int], _option("Work budget per contest; contests over it are cut.",
                                               "none", panel=CONTEST)] = None,
    workers: Annotated[Optional[int], _option("Worker processes, 0 for one per CPU; never changes results.",
                                              _D.workers, panel=COMPUTE)] = None,
    evaluator: Annotated[Optional[EvaluatorKind], _option(EVALUATOR_HELP, "process", panel=COMPUTE)] = None,
    address: Annotated[Optional[str], _option(ADDRESS_HELP, "local", panel=COMPUTE)] = None,
    straggler_seconds: Annotated[Optional[float], _option(
        "With Ray: cut contests unfinished this many seconds into a batch (the paper's rule; the run "
        "is then not reproducible).", "none", panel=COMPUTE)] = None,
) -> None:
    """Evolve creatures by competition into a new run directory."""
    from bestiary import tasks
    from bestiary.evolution import config as config_io
    from bestiary.evolution.config import ConfigError
    from bestiary.evolution.run import default_out, evolve
    from bestiary.genome.io import is_example
    from bestiary.store import StoreError, StoreWriteError

    options: dict[str, Any] = {
        "species": species, "population": population, "generations": generations,
        "task": task.value if task is not None else None,
        "pattern": pattern.value if pattern is not None else None, "opponents": opponents,
        "hall_of_fame": hall_of_fame, "hall_of_fame_only": hall_of_fame_only or None,
        "survival": survival, "asexual": asexual, "crossover": crossover, "graft": graft, "seed": seed,
        "workers": workers, "straggler_fraction": straggler_fraction, "contest_max_cost": max_cost,
        "initial_rounds": initial_rounds,
        "seed_genomes": [str(p if is_example(p) else p.resolve()) for p in seed_genome] if seed_genome else None,
    }
    try:
        in_file = config_io.read(config) if config is not None else {}
        base = config_io.load(config) if config is not None else RunConfig()
        data = config_io.to_dict(base)
        data.update({k: v for k, v in options.items() if v is not None})
        if task is not None and 2 not in tasks.get(task.value).creatures:  # a task of one creature
            solo = {"pattern": pattern.value if pattern is not None else Pattern.SOLO.value,
                    "species": species if species is not None else 1}
            for key, value in solo.items():
                if options[key] is None and key in in_file and in_file[key] != value:
                    runs = f"{value} species" if key == "species" else f"the {value} pattern"
                    raise fail(f"--task {task.value} (one creature per trial) runs {runs}, but {config} sets "
                               f"{key} = {in_file[key]!r}: give --{key}, or change the file", EXIT_USAGE)
            data.update(solo)
        if seconds is not None:
            data["contest"]["seconds"] = seconds
        cluster_options(data, evaluator.value if evaluator else None, address, straggler_seconds)
        run_config = config_io.from_dict(data)
    except ConfigError as e:
        raise fail(str(e), EXIT_USAGE) from None
    try:
        preflight(run_config)
    except ClusterError as e:
        raise fail(str(e)) from None
    out = out if out is not None else default_out()
    try:
        # The banner waits for the run's first event: by then every check has passed.
        with _Bars(banner=f"Evolving into {out}: {_summary(run_config)}. {_legend(run_config)}", unit=_unit(run_config),
                   compiling=common.physics_compiled() is False) as bars:
            run = evolve(run_config, out, progress=bars)
    except StoreWriteError as e:
        raise _write_failed(e, out) from None
    except (ConfigError, StoreError, ValueError) as e:
        raise fail(str(e), EXIT_USAGE if isinstance(e, ConfigError) else EXIT_FAILURE) from None
    except KeyboardInterrupt:
        raise fail(f"interrupted; continue with {common.command('resume', out)}", EXIT_INTERRUPTED) from None
    note(f"Done: {run.generations} generations in {run.path}. "
         f"Next: {common.command('status', run.path)}, {common.command('plot', run.path)}.")


def resume_command(
    run: RunDir,
    generations: Annotated[Optional[int], typer.Option(help="Change the planned number of generations "
                                                       "(e.g. to extend a finished run).",
                                                       show_default="the run's", rich_help_panel=RUN)] = None,
    force: Annotated[bool, typer.Option("--force", help="Continue even under another physics version or "
                                        "other library versions than the run was written with; the run "
                                        "is then marked as no longer reproducible.", rich_help_panel=RUN)] = False,
    workers: Annotated[Optional[int], typer.Option(help="Worker processes, 0 for one per CPU.",
                                                   show_default="the run's", rich_help_panel=COMPUTE)] = None,
    evaluator: Annotated[Optional[EvaluatorKind], typer.Option(help=EVALUATOR_HELP + " For this resumption.",
                                                           show_default="the run's", rich_help_panel=COMPUTE)] = None,
    address: Annotated[Optional[str], typer.Option(help=ADDRESS_HELP, show_default="the run's",
                                                   rich_help_panel=COMPUTE)] = None,
) -> None:
    """Continue a run from its last complete generation, exactly as if never interrupted."""
    from bestiary.evolution.config import ConfigError
    from bestiary.evolution.run import open_run, resume
    from bestiary.store import StoreError, StoreWriteError

    try:
        before = open_run(run, check=False)  # resume checks the file before it writes
        config = before.config
        if generations is not None:
            from dataclasses import replace

            config = replace(config, generations=generations)
        if before.generations >= config.generations:
            note(f"{run} is complete ({before.generations} generations); nothing to do.")
            return
        pool = resumed_evaluator(config, evaluator.value if evaluator else None, address, workers)
        with _Bars(banner=f"Resuming {run} at generation {before.generations}: {_summary(config)}. "
                          f"{_legend(config)}",
                   unit=_unit(config), compiling=common.physics_compiled() is False) as bars, \
                closing(pool) if pool is not None else nullcontext():
            done = resume(run, pool, progress=bars, generations=generations, workers=workers, force=force)
    except StoreWriteError as e:
        raise _write_failed(e, run) from None
    except (ConfigError, StoreError, ValueError) as e:
        raise fail(str(e), EXIT_USAGE if isinstance(e, ConfigError) else EXIT_FAILURE) from None
    except KeyboardInterrupt:
        raise fail(f"interrupted; continue with {common.command('resume', run)}", EXIT_INTERRUPTED) from None
    note(f"Done: {done.generations} generations in {done.path}.")


def _write_failed(e: Exception, run: Path) -> typer.Exit:
    """The one-line error of a run whose run.db could not be written (a full disk, ...)."""
    return fail(f"{e}; every complete generation is kept: {common.command('resume', run)} continues once it "
                "can be written (free some space)")


def status_command(
    run: RunDir,
    follow: Annotated[bool, common.follow_option("Keep watching: show each generation as it completes (run.db "
                                                 "read-only, while `evolve` or `resume` writes it)")] = False,
    interval: common.Interval = common.DEFAULT_INTERVAL,
) -> None:
    """Show a run's configuration and a table of its generations."""
    from bestiary.store import StoreError
    from bestiary.viz.report import follow as follow_run

    out = common.console()
    try:
        if not follow:
            from bestiary.evolution.run import open_run

            opened = open_run(run)
            out.print(_status_view(run, opened, opened.metrics))
            return
        common.leave_on_interrupt()  # status only reads run.db: nothing to finish or undo
        _follow_status(run, follow_run(run, interval), out)
    except (StoreError, ValueError) as e:
        raise fail(str(e)) from None
    except KeyboardInterrupt:
        raise fail("interrupted", EXIT_INTERRUPTED) from None


def _status_view(path: Path, opened: Any, metrics: list[dict[str, Any]], last: int | None = None) -> Group:
    """The status of a run: a line saying what it is, how far it is, and the table of its
    generations (bestiary.viz.report.status_table) with its legend; only the `last` rows if
    given (a live view keeps to the terminal's height, newest rows shown)."""
    from bestiary.viz.report import status_table

    config = opened.config
    lines: list[Any] = [Text.assemble((str(path), "bold"), f": {_summary(config)}"),
                        Text(f"{len(metrics)} of {config.generations} generations complete.")]
    if (not_reproducible := opened.reproducibility_note) is not None:
        lines.append(Text(f"Not reproducible: {not_reproducible}."))
    numbers = status_table(config, metrics)
    table = Table(box=None, padding=(0, 1), collapse_padding=True, pad_edge=False)
    for name in numbers.columns:
        table.add_column(name, justify="right", no_wrap=True)
    rows = numbers.rows if last is None or len(numbers.rows) <= last else numbers.rows[-last:]
    if len(rows) < len(numbers.rows):
        hidden = len(numbers.rows) - len(rows)
        lines.append(Text(f"... {hidden} earlier generation{'s' if hidden > 1 else ''} not shown", style="dim"))
    for row in rows:
        table.add_row(*row)
    return Group(*lines, table, Text(numbers.legend, style="dim"))


def _follow_status(path: Path, updates: Any, out: Any) -> None:
    """--follow: on a terminal the whole status redrawn in place (rich Live) as generations
    land; elsewhere (a pipe, a file) the run's line, then one line per generation as it lands
    (the lines `evolve` prints), then how many are complete."""
    if out.is_terminal:
        with Live(console=out, auto_refresh=False, transient=False) as live:
            for opened, metrics in updates:
                live.update(_status_view(path, opened, metrics, last=max(1, out.height - 8)), refresh=True)
        return
    shown, opened = 0, None
    for looks, (opened, metrics) in enumerate(updates):
        if not looks:
            out.print(Text.assemble((str(path), "bold"), f": {_summary(opened.config)}"))
        for m in metrics[shown:]:
            print(_generation_line(m, _unit(opened.config)), flush=True)
        shown = len(metrics)
    if opened is not None:
        out.print(Text(f"{shown} of {opened.config.generations} generations complete."))


def best_command(
    run: RunDir,
    gen: Annotated[Optional[int], typer.Option("--gen", "-g", help="Generation.",
                                               show_default="the last complete")] = None,
    species: Annotated[str, typer.Option("--species", "-s", metavar=common.SPECIES_METAVAR,
                                         help=f"The species: {common.SPECIES_HELP}.")] = "A",
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="Genome file to write; standard "
                                                   "output if left out.", show_default=False)] = None,
) -> None:
    """Write the genome of the fittest individual of a species in a generation."""
    from bestiary.evolution.run import open_run
    from bestiary.genome.io import dumps, save
    from bestiary.store import StoreError

    index = common.species_index(species)
    with common.OutputFile(output, "--output") if output is not None else nullcontext() as target:
        try:
            opened = open_run(run)
            common.check_species(index, species, opened.config.species)
            genome = opened.best(gen, index)
        except (StoreError, ValueError) as e:
            raise fail(str(e)) from None
        if target is None:
            typer.echo(dumps(genome))
            return
        target.write(lambda path: save(genome, path))
    note(f"wrote {output}")


def plot_command(
    run: RunDir,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="Image file; its suffix says "
                                                   "the format (.png, .svg, .pdf, ...).",
                                                   show_default="RUN/fitness.png")] = None,
) -> None:
    """Plot each species' best fitness (for the cube, the paper's Figure 8) and best score (for the
    cube, distance to the cube; distance walked or swum)."""
    from bestiary.evolution.run import open_run
    from bestiary.store import StoreError
    from bestiary.viz.plot import image_format, plot_fitness

    output = output if output is not None else run / "fitness.png"
    try:
        kind = image_format(output)
    except ValueError as e:
        raise fail(f"--output: {e}") from None
    try:
        opened = open_run(run)
        metrics = opened.metrics
    except (StoreError, ValueError) as e:
        raise fail(str(e)) from None
    if not metrics:
        raise fail(f"{run}: no generation is complete yet")
    with common.OutputFile(output, "--output") as target:
        target.write(lambda path: plot_fitness(metrics, path, title=f"{run.name}: best of each species",
                                               format=kind, task=opened.config.task))
    note(f"wrote {output}")


# --- display ---


def _letter(species: int) -> str:
    from bestiary.viz.plot import SPECIES_NAMES

    return SPECIES_NAMES[species]


def _number(value: float | None, digits: int = 3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _unit(config: Any) -> str:
    """The unit of the run's task's score ("m", "m/s")."""
    from bestiary import tasks

    return tasks.get(config.task).score_kind.unit


def _summary(config: Any) -> str:
    from bestiary.viz.report import summary

    return summary(config)


class _Rate(ProgressColumn):
    """Tasks per second of the current batch."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("" if speed is None else f"{speed:.1f}/s", style="progress.data.speed")


class _Bars(Progress):
    """Draws a run's progress: the banner and a bar for the batch under way on standard error,
    one line per generation on standard output.

    `banner` is printed at the run's first event, so it never precedes an error from the
    checks before a run starts. `compiling` (numba's cache does not hold the physics loop yet:
    common.physics_compiled) is said once, after the banner (common.COMPILING), and the bar's
    label ends in "(compiling)" until the run's first task is done. On a terminal the bar
    redraws in place, with the elapsed time and the time left labelled (not on a pipe or file:
    no bar there). Standard output goes through the bar (printed above it) only when it is the
    terminal too; redirected, it gets the generation lines and nothing else.
    """

    def __init__(self, banner: str = "", unit: str = "m", compiling: bool = False) -> None:
        self.banner, self.unit = banner, unit
        self.compiling, self._compile_noted = compiling, False
        console = common.console(stderr=True)
        self.bar = RichBar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), _Rate(),
                           TextColumn("elapsed"), TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
                           console=console, transient=True, disable=not console.is_terminal,
                           redirect_stdout=sys.stdout.isatty())
        self.task: Any = None
        self.label = ""

    def __enter__(self) -> _Bars:
        self.bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.stop()

    def _started(self) -> None:
        if self.banner:
            self.bar.console.print(Text(self.banner), soft_wrap=True)
            self.banner = ""
        if self.compiling and not self._compile_noted:
            self.bar.console.print(Text(common.COMPILING), soft_wrap=True)
            self._compile_noted = True

    def _description(self) -> str:
        return f"{self.label} (compiling)" if self.compiling else self.label

    # Progress protocol (bestiary.evolution.run.Progress)
    def batch(self, generation: int, label: str, total: int) -> None:
        self._started()
        if self.task is not None:
            self.bar.remove_task(self.task)
        self.label = f"gen {generation} {label}"
        self.task = self.bar.add_task(self._description(), total=total)

    def advance(self, done: int, total: int) -> None:
        if self.compiling and done > 0:  # the first task is done: the loop is compiled (or loaded)
            self.compiling = False
            self.bar.update(self.task, description=self._description())
        self.bar.update(self.task, completed=done)

    def generation(self, metrics: dict[str, Any]) -> None:
        self._started()
        if self.task is not None:
            self.bar.remove_task(self.task)
            self.task = None
        print(_generation_line(metrics, self.unit), flush=True)  # sys.stdout: the bar's proxy while it draws on the terminal


def _legend(config: Any) -> str:
    """What the numbers of the line per generation are: above all what "best" (the best
    fitness) is relative to, so that a best that falls does not read as failure."""
    from bestiary import tasks
    from bestiary.evolution.patterns import Pattern

    task = tasks.get(config.task)
    score = f"{task.score_kind.label} ({task.score_kind.unit})"
    if not task.relative:
        best = f"its best {task.fitness_label}"
    elif str(getattr(config.pattern, "value", config.pattern)) == Pattern.SOLO.value:
        best = ("its best fitness, relative to a still opponent at the starting line (1 = no nearer the cube "
                "than that, at most 2)")
    elif config.species > 1:
        best = ("its best fitness, relative to the other species (1 = even, at most 2: it falls when the other "
                "species gets better, which is not failure)")
    else:
        best = "its best fitness, relative to the other members it met (1 = even, at most 2)"
    return (f'Each line: per species, "best" is {best}, then its best {score} and its mean parts; then the '
            "contests and the time.")


def _seconds(value: float) -> str:
    return f"{value:.1f}" if value < 100 else f"{value:.0f}"


def _generation_line(metrics: dict[str, Any], unit: str = "m") -> str:
    """One generation of Run.metrics as a line (the banner's legend says what the numbers are):
    each species' best fitness, best distance to the cube (or the task's score, in `unit`) and
    mean parts, then the contests, the cut and the time taken, e.g. `gen   3  A: best 1.198 0.53 m
    3.4 parts  B: best 0.694 0.81 m 5.1 parts  60 contests 8.3 s`. For two species it fits 100
    columns up to generation 999, 999 contests, 99 cut, 999 s and 99.9 parts (a terminal
    would wrap a longer one between a number and its unit)."""
    parts = []
    for s in range(len(metrics["best_fitness"])):
        parts.append(f"{_letter(s)}: best {metrics['best_fitness'][s]:.3f} "
                     f"{_number(metrics['best_distance'][s], 2)} {unit} "
                     f"{_number(metrics['mean_parts'][s], 1)} parts")
    cut = f" {metrics['cut']} cut" if metrics["cut"] else ""
    return (f"gen {metrics['generation']:>3}  " + "  ".join(parts)
            + f"  {metrics['contests']} contests{cut} {_seconds(metrics['wall_seconds'])} s")
