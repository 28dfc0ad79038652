"""`bestiary watch`: a contest live in MuJoCo's viewer, the brains driving (bestiary.viz.watch)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from bestiary.commands import common
from bestiary.commands.contest import TaskName
from bestiary.commands.genome import load_or_exit

CONTEST, OUTPUT = common.CONTEST_PANEL, common.OUTPUT_PANEL
_OPTIONS = {"seconds": "--seconds", "placement_seed": "--seed", "task": "--task"}  # ContestConfig fields set here


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("watch")(watch_command)


def watch_command(
    a: Annotated[Path, typer.Argument(help='A genome file, "example:NAME", or a run directory (with --gen: '
                                      "its two champions).", show_default=False)],
    b: Annotated[Optional[Path], typer.Argument(help="The opponent's genome file or example:NAME (leave out "
                                                "with --solo).", show_default=False)] = None,
    solo: Annotated[bool, typer.Option("--solo", help="One creature alone with the cube.",
                                       rich_help_panel=CONTEST)] = False,
    task: Annotated[Optional[TaskName], typer.Option(help="What the trial asks: the contest for the cube, or "
                                                     "walking, swimming, jumping or following a light alone (one genome).",
                                                     show_default="cube, or the run's",
                                                     rich_help_panel=CONTEST)] = None,
    gen: Annotated[Optional[int], typer.Option("--gen", "-g", help="With a run directory: the generation "
                                               "whose champions meet.", show_default="the last complete",
                                               rich_help_panel=CONTEST)] = None,
    seconds: Annotated[Optional[float], typer.Option(help="Simulated contest time, seconds.",
                                                     show_default="8, or the run's",
                                                     rich_help_panel=CONTEST)] = None,
    seed: Annotated[Optional[int], typer.Option(help="Turn and shift each start a little, seeded.",
                                                show_default="the exact start", rich_help_panel=CONTEST)] = None,
    frames: Annotated[Optional[int], typer.Option(help="Close the viewer after this many frames (30 a second; "
                                                  "for demos and scripts).",
                                                  show_default=False, rich_help_panel=OUTPUT)] = None,
) -> None:
    """Watch a contest in MuJoCo's interactive viewer, in real time, the brains driving.

    Keys: space pauses, the right arrow steps one frame while paused, - and = halve and double
    the speed, backspace restarts. The mouse turns, pans and zooms as in MuJoCo's viewer.
    The overlay shows who is who, their distances to the cube, the time, and the result at the end.
    Needs a display (without one, `bestiary contest ... --video` renders the contest headless).
    """
    from dataclasses import replace

    from bestiary import tasks
    from bestiary.checks import Invalid
    from bestiary.contest import ContestConfig
    from bestiary.viz.render import label
    from bestiary.viz.watch import NoDisplay, display_problem, watch

    if frames is not None and frames < 1:
        raise typer.BadParameter(f"{frames} is outside [1, inf)", param_hint="--frames")
    if solo and b is not None:
        raise common.usage("--solo takes one genome file, but two were given")
    overrides: dict[str, Any] = {name: value for name, value in (("seconds", seconds), ("placement_seed", seed),
                                                               ("task", task.value if task else None))
                                 if value is not None}
    if a.is_dir():
        if b is not None:
            raise common.usage("a run directory brings its own champions: give no second genome")
        genomes, labels, config = _champions(a, gen, solo, overrides.get("task"))
    else:
        if gen is not None:
            raise typer.BadParameter("is for a run directory, but A is a genome", param_hint="--gen")
        alone = 2 not in tasks.get(overrides.get("task", tasks.DEFAULT)).creatures
        if alone and b is not None:
            raise common.usage(f"--task {overrides['task']} takes one genome file, but two were given")
        if not solo and not alone and b is None:
            raise typer.BadParameter("the opponent's genome file is missing (or give --solo for one creature "
                                     "alone)", param_hint="B")
        paths = [a] if b is None else [a, b]
        genomes, labels, config = [load_or_exit(p, err=True) for p in paths], [label(p) for p in paths], ContestConfig()
    try:
        config = replace(config, **overrides)
    except Invalid as e:
        raise common.usage("; ".join(f"{_OPTIONS.get(name, name)}: {message}" for name, message in e.problems)) from None
    if problem := display_problem():
        raise common.fail(problem)
    try:
        result = watch(genomes[0], genomes[1] if len(genomes) > 1 else None, config, labels, frames=frames)
    except NoDisplay as e:
        raise common.fail(str(e)) from None
    except ValueError as e:  # a creature that cannot enter the contest
        raise common.fail(f"cannot hold the contest: {e}") from None
    except KeyboardInterrupt:
        raise common.fail("interrupted", common.EXIT_INTERRUPTED) from None
    if result is not None:
        common.note(f"ended: {common.describe_end(result.ended, result.solo)} after {result.sim_time:.2f} s; "
                    + ", ".join(f"{n} {f:.3f}" for n, f in zip(labels, result.fitness)))


def _champions(run: Path, gen: int | None, solo: bool, task: str | None):  # -> (genomes, labels, ContestConfig)
    """The fittest of each species in generation `gen` of a run (the first two species; one
    species, --solo or a task of one creature: the first species' champion alone), their
    labels and the run's contest configuration."""
    from bestiary import tasks
    from bestiary.evolution.run import open_run
    from bestiary.store import StoreError

    try:
        opened = open_run(run)
        config = opened.config.contest_config
        alone = solo or 2 not in tasks.get(task or config.task).creatures
        species = 1 if alone else min(2, opened.config.species)
        generation = gen if gen is not None else opened.generations - 1
        genomes = [opened.best(gen, s) for s in range(species)]
    except (StoreError, ValueError) as e:
        text = str(e)
        raise common.fail("--gen:" + text.removeprefix("generation:") if text.startswith("generation:") else text) from None
    if len(genomes) == 1 and not alone:
        common.note(f"{run} has one species: its champion alone with the cube")
    labels = [f"{'ABCDEFGH'[s]} gen {generation}" for s in range(species)]
    return genomes, labels, config
