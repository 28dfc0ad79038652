"""`bestiary tournament` and `bestiary analyze`: the tournament of champions, and the arms-race
analyses of a run (CIAO, master, dominance, reference panel). Both play through a results file,
so a repeated or interrupted command plays only the contests still missing."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Annotated, Any, Optional

import typer
from rich.table import Table
from rich.text import Text

from bestiary.cluster import ClusterError
from bestiary.commands import common
from bestiary.commands.cluster import ADDRESS_HELP, EVALUATOR_HELP, EvaluatorKind, chosen_evaluator
from bestiary.commands.common import EXIT_INTERRUPTED, EXIT_USAGE, fail, note

RUN, CONTEST, COMPUTE, OUTPUT = common.RUN_PANEL, common.CONTEST_PANEL, common.COMPUTE_PANEL, common.OUTPUT_PANEL
MAX_EVERY = 100_000
MAX_WORKERS = 1024


# The compute options tournament and analyze share
Workers = Annotated[int, typer.Option(help="Worker processes, 0 for one per CPU; never changes results.",
                                      rich_help_panel=COMPUTE)]
EvaluatorOption = Annotated[Optional[EvaluatorKind], typer.Option(help=EVALUATOR_HELP, show_default="process",
                                                                  rich_help_panel=COMPUTE)]
AddressOption = Annotated[Optional[str], typer.Option(help=ADDRESS_HELP, show_default="local",
                                                      rich_help_panel=COMPUTE)]


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("tournament")(tournament_command)
    app.command("analyze")(analyze_command)


def _in_range(value: int | None, option: str, low: int, high: int) -> None:
    if value is not None and not low <= value <= high:
        raise typer.BadParameter(f"{value} is outside [{low}, {high}]", param_hint=option)


def _contest_config(base: Any, seconds: float | None) -> Any:
    """`base` with `--seconds`: a bad value is a usage error naming the option."""
    from bestiary.checks import Invalid

    try:
        return base if seconds is None else replace(base, seconds=seconds)
    except Invalid as e:
        raise common.usage("; ".join(f"{'--seconds' if name == 'seconds' else name}: {message}"
                                     for name, message in e.problems)) from None


def _entrants(sources: list[Path], every: int | None) -> list[Any]:
    """The entrants of the sources, or a one-line error naming the bad one."""
    from bestiary.analysis.tournament import Entrant, is_run, run_champions
    from bestiary.commands.genome import load_or_exit
    from bestiary.genome.io import is_example
    from bestiary.store import StoreError

    field = []
    for source in sources:
        if is_run(source):
            try:
                field += run_champions(source, every)
            except (StoreError, ValueError) as e:
                raise fail(str(e)) from None
        elif not is_example(source) and source.is_dir():
            raise fail(f"{source}: a directory without run.db: neither a run nor a genome file")
        else:
            field.append(Entrant(os.fspath(source), load_or_exit(source, err=True)))
    return field


@contextmanager
def _evaluator(evaluator: EvaluatorKind | None, address: str | None) -> Iterator[Any]:
    """The evaluator --evaluator/--address ask for (None: the referee's own process pool), closed after."""
    pool = chosen_evaluator(evaluator.value if evaluator else None, address)
    try:
        yield pool
    finally:
        if pool is not None:
            pool.close()


@contextmanager
def _one_line_errors(cache: Path, writing: str, *errors: type[Exception]) -> Iterator[None]:
    """Play contests with their failures as one-line errors: any of `errors` as it says, an
    OSError after `writing` (what was being written), and Ctrl-C naming the results file `cache`
    that the same command continues from."""
    try:
        yield
    except errors as e:
        raise fail(str(e)) from None
    except OSError as e:
        raise fail(f"{writing}: {e}") from None
    except KeyboardInterrupt:
        raise fail(f"interrupted; the same command continues (results so far are in {cache})",
                   EXIT_INTERRUPTED) from None


def tournament_command(
    sources: Annotated[list[Path], typer.Argument(help="Genome files, example:NAMEs and run directories (a run "
                                                  "brings the champion of each species).", show_default=False)],
    every: Annotated[Optional[int], typer.Option(help="From runs, the champions of every K-th generation (and the "
                                                 "last), not only the last's.", show_default=False,
                                                 rich_help_panel=CONTEST)] = None,
    seconds: Annotated[float, typer.Option(help="Simulated seconds per contest.", rich_help_panel=CONTEST)] = 8.0,
    jitters: Annotated[int, typer.Option(help="Also play each pair from this many seeded jitters of the start "
                                         "(placement seeds 0, 1, ...), besides the exact start.",
                                         rich_help_panel=CONTEST)] = 0,
    workers: Workers = 0,
    evaluator: EvaluatorOption = None,
    address: AddressOption = None,
    output: Annotated[Path, typer.Option("--output", "-o", help="The fitness matrix as an image; its suffix says "
                                         "the format.", rich_help_panel=OUTPUT)] = Path("tournament.png"),
    cache: Annotated[Optional[Path], typer.Option(help="The results file (SQLite): contests already in it are not "
                                                  "played again.", show_default="tournament.db beside --output",
                                                  rich_help_panel=OUTPUT)] = None,
    montage: Annotated[Optional[Path], typer.Option(help="Also render the contests among the best-rated creatures "
                                                    "side by side into this .mp4 or .gif.", show_default=False,
                                                    rich_help_panel=OUTPUT)] = None,
    montage_top: Annotated[int, typer.Option(help="With --montage: how many of the best-rated creatures meet.",
                                             rich_help_panel=OUTPUT)] = 3,
) -> None:
    """Round robin between creatures, each pair from both starting sides: a ranking by
    Bradley–Terry rating (Elo scale, ± standard error) and the fitness matrix as a heatmap."""
    from bestiary.analysis.referee import MAX_JITTERS
    from bestiary.analysis.tournament import draw_matrix, draw_montage, tournament
    from bestiary.contest import ContestConfig
    from bestiary.viz.plot import image_format
    from bestiary.viz.render import RenderError, check_suffix

    _in_range(every, "--every", 1, MAX_EVERY)
    _in_range(jitters, "--jitters", 0, MAX_JITTERS)
    _in_range(workers, "--workers", 0, MAX_WORKERS)
    _in_range(montage_top, "--montage-top", 2, 8)
    if montage is not None:
        try:
            check_suffix(montage)
        except (RenderError, ValueError) as e:
            raise fail(f"--montage: {e}", EXIT_USAGE) from None
    config = _contest_config(ContestConfig(), seconds)
    try:
        image_format(output)
    except ValueError as e:
        raise fail(f"--output: {e}", EXIT_USAGE) from None
    field = _entrants(sources, every)
    if len(field) < 2:
        raise fail(f"SOURCES: a tournament needs at least 2 creatures, got {len(field)}", EXIT_USAGE)
    cache = cache if cache is not None else output.with_name("tournament.db")
    common.say_if_compiling()
    with common.OutputFile(output, "--output") as target:
        with (_one_line_errors(cache, "--cache", ClusterError), _evaluator(evaluator, address) as pool,
              common.Bar("contests", "contests") as bar):
            result = tournament(field, config, jitters=jitters, cache=cache, workers=workers, evaluator=pool,
                                progress=bar)
        _print_standings(result)
        target.write(lambda path: draw_matrix(result, path))
    note(f"wrote {output}; {result.contests} contests, {result.played} played, the rest from {cache}")
    if montage is not None:
        with common.OutputFile(montage, "--montage") as video:
            try:
                video.write(lambda path: draw_montage(result, field, config, path, top=montage_top))
            except (RenderError, ValueError) as e:
                raise fail(f"--montage: {e}") from None
        note(f"wrote {montage}: the contests among the {min(montage_top, len(field))} best-rated, side by side")


def _print_standings(result: Any) -> None:
    table = Table(title="tournament")
    for column in ("rank", "creature", "contests", "wins", "draws", "losses", "mean fitness", "rating"):
        table.add_column(column, justify="left" if column == "creature" else "right")
    for rank, s in enumerate(result.standings, 1):
        table.add_row(str(rank), Text(s.label), str(s.contests), str(s.wins), str(s.draws), str(s.losses),
                      f"{s.fitness:.3f}", f"{s.rating:+.0f} ± {s.rating_error:.0f}")
    out = common.console()
    out.print(table)
    out.print(Text("rating: Bradley–Terry strength on the Elo scale (400 = 10:1 odds), mean 0, "
                   "± one standard error; a draw is half a win"), style="dim")


RunDir = Annotated[Path, typer.Argument(help="A run directory (holding run.db) of two or more species.",
                                        show_default=False)]


def analyze_command(
    run: RunDir,
    every: Annotated[int, typer.Option(help="Champions of every K-th generation (and the last).",
                                       rich_help_panel=RUN)] = 1,
    species: Annotated[tuple[str, str], typer.Option(metavar="<A B>", help="The two species compared: "
                                                     f"{common.SPECIES_HELP}.", rich_help_panel=RUN)] = ("A", "B"),
    seconds: Annotated[Optional[float], typer.Option(help="Simulated seconds per contest.",
                                                     show_default="the run's", rich_help_panel=CONTEST)] = None,
    jitters: Annotated[int, typer.Option(help="Also play each pair from this many seeded jitters of the "
                                         "start, besides the exact start.", rich_help_panel=CONTEST)] = 0,
    workers: Workers = 0,
    evaluator: EvaluatorOption = None,
    address: AddressOption = None,
) -> None:
    """CIAO matrix, master tournament, dominance tournament, reference panel and strategy timelines
    (with the lead changes, what beat what) of a run, drawn into RUN/analysis/ (the contests are
    kept in RUN/analysis.db: a second call plays nothing)."""
    from bestiary.analysis.arms import CACHE_NAME, FIGURES_DIR, analyze, write
    from bestiary.analysis.referee import MAX_JITTERS
    from bestiary.evolution.run import open_run
    from bestiary.store import StoreError

    _in_range(every, "--every", 1, MAX_EVERY)
    _in_range(jitters, "--jitters", 0, MAX_JITTERS)
    _in_range(workers, "--workers", 0, MAX_WORKERS)
    pair = (common.species_index(species[0]), common.species_index(species[1]))
    try:
        opened = open_run(run)
        count = opened.config.species
    except (StoreError, ValueError) as e:
        raise fail(str(e)) from None
    if count < 2:
        raise fail(f"RUN: {run} has {count} species; the analyses need two or more", EXIT_USAGE)
    for s, given in zip(pair, species):
        common.check_species(s, given, count)
    if pair[0] == pair[1]:
        raise fail(f"--species: {common.SPECIES_NAMES[pair[0]]} twice; give two different species", EXIT_USAGE)
    config = _contest_config(opened.config.contest, seconds)
    common.say_if_compiling()
    with _one_line_errors(run / CACHE_NAME, f"{run}: cannot write the analysis", StoreError, ValueError):
        with _evaluator(evaluator, address) as pool, common.Bar("contests", "contests") as bar:  # a ClusterError is a ValueError
            result = analyze(opened, every, pair, config, jitters, workers, evaluator=pool, progress=bar,
                             figures=False)
        drawn = write(result, run / FIGURES_DIR, name=run.resolve().name)
    _print_analysis(result)
    done = "wrote" if drawn else "up to date:"
    note(f"{done} {run / FIGURES_DIR}/ (ciao, master, dominance, panel, strategies .png; analysis.json); "
         f"{result.played} contests played, the rest from {run / CACHE_NAME}")


def _print_analysis(result: Any) -> None:
    from bestiary.analysis.adaptive import SHIFTS
    from bestiary.viz.plot import SPECIES_NAMES

    a, b = (SPECIES_NAMES[s] for s in result.ciao.species)
    out = common.console()
    table = Table(title="champions by generation")
    for column in ("gen", f"{a} master", f"{b} master", f"{a} panel", f"{b} panel"):
        table.add_column(column, justify="right")
    for column in (f"{a} did", f"{b} did"):
        table.add_column(column, justify="left")
    panel = dict(zip(result.panel.species, result.panel.scores))
    did = [{p.generation: p.label for p in points} for points in result.timelines] or [{}, {}]
    for k, g in enumerate(result.ciao.generations):
        table.add_row(str(g), f"{result.master.scores[0][k]:.3f}", f"{result.master.scores[1][k]:.3f}",
                      f"{panel[result.ciao.species[0]][k]:.3f}", f"{panel[result.ciao.species[1]][k]:.3f}",
                      did[0].get(g, "-"), did[1].get(g, "-"))
    out.print(table)
    out.print(Text("master: mean fitness against every champion of the other species; panel: mean fitness "
                   "against the example creatures (" + ", ".join(result.panel.names) + "); did: the "
                   "champion's strategies in the run's contests (bestiary.analysis.strategy)"), style="dim")
    if result.lead_changes:
        out.print(Text("lead changes (the champions of a generation, one against the other):", style="bold"))
        for change in result.lead_changes:
            out.print(Text("  " + change.sentence()))
    found = [a for a in result.adaptivity if a.adaptive]
    out.print(Text(f"adaptive champions (still reach the cube moved {max(SHIFTS):g} m to either side): "
                   + (", ".join(f"{SPECIES_NAMES[a.species]} gen {a.generation} ({a.reached_moved} of {a.moved})"
                                for a in found) or "none") + f" of {len(result.adaptivity)} tested"))
    levels = Table(title="dominance tournament")
    for column in ("level", "species", "generation"):
        levels.add_column(column, justify="right")
    for lv in result.dominance:
        levels.add_row(str(lv.level), SPECIES_NAMES[lv.species], str(lv.generation))
    out.print(levels)
    out.print(Text("a level: a champion that beat (won more contests than it lost against) every earlier "
                   "level of the other species; levels alternate between the species"), style="dim")
