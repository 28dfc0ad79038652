"""`bestiary contest` and `bestiary export`: pit genomes against each other, watch, export MJCF."""

from __future__ import annotations

import math
from contextlib import nullcontext
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table
from rich.text import Text

from bestiary.commands import common
from bestiary.commands.genome import GenomePath, load_or_exit
from bestiary.tasks import DEFAULT, NAMES

_OPTIONS = {"seconds": "--seconds", "placement_seed": "--seed", "task": "--task", "target_shift": "--cube-shift"}  # ContestConfig fields set by options


CONTEST, OUTPUT = common.CONTEST_PANEL, common.OUTPUT_PANEL

TaskName = Enum("TaskName", {name: name for name in NAMES}, type=str)  # type: ignore[misc]
"""The tasks' names as a CLI choice."""


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("contest")(contest_command)
    app.command("export")(export_command)


def contest_command(
    a: GenomePath,
    b: Annotated[Optional[Path], typer.Argument(help="The opponent's genome file or example:NAME (leave out "
                                                "with --solo, or for --task walk or swim).",
                                                show_default=False)] = None,
    solo: Annotated[bool, typer.Option("--solo", help="One creature alone with the cube.",
                                       rich_help_panel=CONTEST)] = False,
    task: Annotated[TaskName, typer.Option(help="What the trial asks: the contest for the cube, or walking, "
                                           "swimming, jumping or following a light alone (one genome).",
                                           rich_help_panel=CONTEST)] = TaskName(DEFAULT),
    seconds: Annotated[float, typer.Option(help="Simulated contest time, seconds.", rich_help_panel=CONTEST)] = 8.0,
    seed: Annotated[Optional[int], typer.Option(help="Turn and shift each start a little, seeded, to test "
                                                "a strategy's robustness.", show_default="the exact start",
                                                rich_help_panel=CONTEST)] = None,
    cube_shift: Annotated[float, typer.Option(help="Start the cube this many metres to one side (across the "
                                              "line between the starting zones), to see whether a creature "
                                              "still finds it.", rich_help_panel=CONTEST)] = 0.0,
    video: Annotated[Optional[Path], typer.Option(help="Render the contest to this .mp4 (30 frames per "
                                                  "second) or .gif (15), headless.", show_default=False,
                                                  rich_help_panel=OUTPUT)] = None,
    size: Annotated[str, typer.Option(help="With --video: its WIDTHxHEIGHT in pixels (even numbers).",
                                      rich_help_panel=OUTPUT)] = "640x480",
    overlay: Annotated[bool, typer.Option(help="With --video: the time and each creature's distance to the "
                                          "cube on screen (the colour legend is always there).",
                                          rich_help_panel=OUTPUT)] = True,
    camera: Annotated[str, typer.Option(help="With --video: 'still' (frames the cube and the nearer "
                                        "creature for the whole contest) or 'follow'.",
                                        rich_help_panel=OUTPUT)] = "still",
) -> None:
    """Run the contest for the cube between two creatures (or one, with --solo), or a walking or
    swimming trial of one (--task), and print the scores."""
    from bestiary import tasks
    from bestiary.checks import Invalid
    from bestiary.contest import ContestConfig, Recording, run_contest
    from bestiary.viz.render import RenderError, frame_rate

    alone = 2 not in tasks.get(task.value).creatures
    if alone and b is not None:
        raise common.usage(f"--task {task.value} takes one genome file, but two were given")
    if solo and b is not None:
        raise common.usage("--solo takes one genome file, but two were given")
    if not solo and not alone and b is None:
        raise typer.BadParameter("the opponent's genome file is missing (or give --solo for one creature alone)",
                                 param_hint="B")
    try:
        config = ContestConfig(seconds=seconds, placement_seed=seed, task=task.value, target_shift=cube_shift)
    except Invalid as e:
        raise common.usage("; ".join(f"{_OPTIONS.get(name, name)}: {message}" for name, message in e.problems)) from None
    try:
        fps = frame_rate(video) if video else None
    except RenderError as e:
        raise common.fail(f"--video: {e}") from None
    try:
        options = _video_options(size, overlay, camera, [a] if b is None else [a, b])
    except ValueError as e:  # "--size: ..." or "--camera: ..."
        raise common.usage(str(e)) from None
    genomes = [load_or_exit(a, err=True)] + ([] if b is None else [load_or_exit(b, err=True)])
    with common.OutputFile(video, "--video") if video else nullcontext() as target:
        record = Recording(fps=fps) if fps else None
        common.say_if_compiling()
        result = run_contest(genomes[0], genomes[1] if b is not None else None, config, record=record)
        _print_result(result, [a] if b is None else [a, b])
        if target is not None:
            _write_video(record, target, options)


def _video_options(size: str, overlay: bool, camera: str, paths: list[Path]):  # -> VideoOptions
    """The --video options checked (ValueError "--size: ..." / "--camera: ..."), the legend
    labelled with the genomes' names."""
    from bestiary.viz.render import CAMERAS, VideoOptions, label, parse_size

    try:
        width, height = parse_size(size)
    except ValueError as e:
        raise ValueError(f"--size: {e}") from None
    if camera not in CAMERAS:
        raise ValueError(f"--camera: {camera!r} is not one of {', '.join(CAMERAS)}")
    return VideoOptions(width=width, height=height, labels=tuple(label(p) for p in paths), overlay=overlay,
                        camera=camera)


def _print_result(result, paths: list[Path]) -> None:
    from bestiary import tasks

    scored = tasks.get(result.task).score_kind.title
    title = result.task if result.task != tasks.DEFAULT else "solo" if result.solo else "contest"
    # the cube's score is the reach less the control credit: both shown, as a video's overlay
    # shows the reach alone
    cube = result.task == tasks.DEFAULT
    work = "contacts & limits (J)"  # their net work on the creature: the constraint audit's
    numbers = ("fitness", "reach (m)", "control credit (m)", scored, work) if cube else ("fitness", scored, work)
    table = Table(title=title)
    for column in ("side", "genome", *numbers, "disqualified"):
        table.add_column(column, justify="right" if column in numbers else "left")

    def metres(x: float) -> str:
        return f"{x:.3f}" if math.isfinite(x) else "-"

    for k, path in enumerate(paths):
        cells = [metres(result.reach[k]), metres(result.control[k])] if cube else []
        table.add_row("ab"[k], Text(str(path)), f"{result.fitness[k]:.3f}", *cells, metres(result.distance[k]),
                      f"{result.constraint_work[k]:+.1f}", Text(result.disqualified[k] or ""))
    out = common.console()
    out.print(table)
    if result.behaviour:
        out.print(_behaviour_table(result, paths))
    out.print(Text(f"ended: {common.describe_end(result.ended, result.solo)}, "
                   f"after {result.sim_time:.2f} s simulated ({result.steps} steps)"))


def _behaviour_table(result, paths: list[Path]) -> Table:
    """What each creature did (bestiary.trial.Behaviour), a row a side, and its strategies in the
    caption (bestiary.analysis.strategy)."""
    from bestiary.analysis.strategy import strategies

    table = Table(title="behaviour")
    columns = ("first touch (s)", "falling then", "fall (m)", "travel (m)", "reach (m)", "cube moved (m)",
               "touching opponent (s)", "opponent pushed (m)", "impulse with it (N s)", "root down",
               "rolled over (rad)", "cover")
    for column in ("side", *columns):
        table.add_column(column, justify="right")

    def cell(x: float | None, form: str) -> str:
        return "-" if x is None else format(x, form)

    for k, b in enumerate(result.behaviour):
        table.add_row("ab"[k], cell(b.first_touch, ".2f"),
                      "-" if b.falling_at_touch is None else ("yes" if b.falling_at_touch else "no"),
                      f"{b.fall:.2f}", f"{b.travel:.2f}", f"{b.reach:.2f}", f"{b.cube_moved:.2f}",
                      f"{b.opponent_contact:.2f}", f"{b.opponent_pushed:.2f}", cell(b.opponent_impulse, ".1f"),
                      cell(b.ground_share, ".0%"), cell(b.roll_net, ".2f"),
                      f"{b.cover:.0%}")
    table.caption = "; ".join(f"{'ab'[k]} did: {' + '.join(strategies(b, d)) or 'no named strategy'}"
                              for k, (b, d) in enumerate(zip(result.behaviour, result.distance)))
    return table


def _write_video(record, target: common.OutputFile, options) -> None:
    from bestiary.viz.render import RenderError, render_recording

    if record.model is None or not record.frames:
        raise common.fail("--video: nothing to render (the contest never started)")
    try:
        with common.Bar(f"rendering {target.path.name}", "frames") as bar:
            target.write(lambda path: render_recording(record, path, options, progress=bar))
    except RenderError as e:
        raise common.fail(f"--video: {e}") from None
    common.note(f"wrote {target.path} ({len(record.frames)} frames, {record.fps:g} per second)")


def export_command(
    a: GenomePath,
    b: Annotated[Optional[Path], typer.Argument(help="A second genome file or example:NAME: export the "
                                                "whole trial world.",
                                                show_default=False)] = None,
    mjcf: Annotated[Path, typer.Option(help="The MJCF (XML) file to write.")] = Path("creature.xml"),
) -> None:
    """Write an MJCF model that stock MuJoCo loads (one creature, or the trial world for two).

    One genome: the creature on the ground in its developed pose. Two: the whole trial world
    (ground, cube, both creatures relaxed and placed; the starting state is keyframe "start").
    The model is passive: MuJoCo's viewer shows the bodies, joints and motors, but no brain
    drives them (`bestiary contest --video` shows the creatures moving).
    """
    from bestiary.develop import develop
    from bestiary.export import creature_xml, world_xml

    genomes = [load_or_exit(p, err=True) for p in ([a] if b is None else [a, b])]
    with common.OutputFile(mjcf, "--mjcf") as target:
        try:
            xml = creature_xml(develop(genomes[0])) if b is None else world_xml(genomes[0], genomes[1])
        except ValueError as e:
            raise common.fail(f"cannot export: {e}") from None
        target.write(lambda path: path.write_text(xml, encoding="utf-8"))
    common.note(f"wrote {mjcf}")
