"""`bestiary contest` and `bestiary export`: pit genomes against each other, watch, export MJCF."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.table import Table

from bestiary.commands.genome import load_or_exit

GenomeArg = Annotated[Path, typer.Argument(help="A genome JSON file.", show_default=False)]


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("contest")(contest_command)
    app.command("export")(export_command)


def contest_command(
    a: GenomeArg,
    b: Annotated[Optional[Path], typer.Argument(help="The opponent's genome file (leave out with --solo).",
                                                show_default=False)] = None,
    solo: Annotated[bool, typer.Option(help="One creature alone with the cube.")] = False,
    seconds: Annotated[float, typer.Option(help="Simulated contest time, seconds.")] = 8.0,
    seed: Annotated[Optional[int], typer.Option(help="Turn and shift each start a little, seeded, to test "
                                                "a strategy's robustness (default: the exact start).")] = None,
    video: Annotated[Optional[Path], typer.Option(help="Render the contest to this .mp4 or .gif "
                                                  "(30 frames per second, headless).")] = None,
) -> None:
    """Run the contest for the cube between two creatures (or one, with --solo) and print the scores."""
    from bestiary.contest import ContestConfig, Recording, run_contest
    from bestiary.viz.render import RenderError, check_suffix

    if solo == (b is not None):
        raise typer.BadParameter("give two genome files, or one with --solo", param_hint="B")
    config = ContestConfig(seconds=seconds, placement_seed=seed)
    if problems := config.problems():
        raise typer.BadParameter("; ".join(problems), param_hint="--seconds" if "seconds" in problems[0] else "--seed")
    if video:
        try:
            check_suffix(video)
        except RenderError as e:
            typer.echo(str(e), err=True)
            raise typer.Exit(1) from None
    genomes = [load_or_exit(a, err=True)] + ([] if b is None else [load_or_exit(b, err=True)])
    record = Recording() if video else None
    result = run_contest(genomes[0], genomes[1] if b is not None else None, config, record=record)
    _print_result(result, [a] if b is None else [a, b])
    if video:
        _write_video(record, video)


def _print_result(result, paths: list[Path]) -> None:
    table = Table(title="solo" if result.solo else "contest")
    for column in ("side", "genome", "fitness", "distance (m)", "disqualified"):
        table.add_column(column, justify="right" if column in ("fitness", "distance (m)") else "left")
    for k, path in enumerate(paths):
        d = result.distance[k]
        table.add_row("ab"[k], str(path), f"{result.fitness[k]:.3f}",
                      f"{d:.3f}" if math.isfinite(d) else "-", result.disqualified[k] or "")
    console = Console(highlight=False)
    console.print(table)
    console.print(f"ended: {result.ended} after {result.sim_time:.2f} s simulated ({result.steps} steps)")


def _write_video(record, path: Path) -> None:
    from bestiary.viz.render import RenderError, render_video

    if record.model is None or not record.frames:
        typer.echo("video: nothing to render (the contest never started)", err=True)
        raise typer.Exit(1)
    try:
        out = render_video(record.model, record.qpos, path, fps=record.fps)
    except RenderError as e:
        typer.echo(str(e), err=True)
        raise typer.Exit(1) from None
    typer.echo(f"video: wrote {out} ({len(record.frames)} frames)")


def export_command(
    a: GenomeArg,
    b: Annotated[Optional[Path], typer.Argument(help="A second genome: export the whole arena.",
                                                show_default=False)] = None,
    mjcf: Annotated[Path, typer.Option(help="The MJCF (XML) file to write.")] = Path("creature.xml"),
) -> None:
    """Write an MJCF model that stock MuJoCo loads (one creature, or the arena for two).

    One genome: the creature on the ground in its developed pose. Two: the whole arena
    (ground, cube, both creatures relaxed and placed; the starting state is keyframe "start").
    """
    from bestiary.develop import develop
    from bestiary.export import arena_xml, creature_xml

    genomes = [load_or_exit(p, err=True) for p in ([a] if b is None else [a, b])]
    try:
        xml = creature_xml(develop(genomes[0])) if b is None else arena_xml(*genomes)
    except ValueError as e:
        typer.echo(f"export: {e}", err=True)
        raise typer.Exit(1) from None
    mjcf.write_text(xml)
    typer.echo(f"wrote {mjcf}")
