"""`bestiary report RUN -o DIR`: a run's report as a folder that opens from disk (bestiary.viz.report)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from bestiary.commands import common

RUN, CONTEST, OUTPUT = common.RUN_PANEL, common.CONTEST_PANEL, common.OUTPUT_PANEL
REFRESH = 10.0  # s: how often a page written with --follow reloads itself while the run goes on


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.command("report")(report_command)


def report_command(
    run: Annotated[Path, typer.Argument(help="A run directory (holding run.db).", show_default=False)],
    follow: Annotated[bool, common.follow_option("Keep the report up to date while the run goes on (the page "
                                                 "reloads itself)", panel=RUN)] = False,
    interval: Annotated[float, common.interval_option(panel=RUN)] = common.DEFAULT_INTERVAL,
    seconds: Annotated[Optional[float], typer.Option(help="Simulated seconds of each champions' contest.",
                                                     show_default="the run's", rich_help_panel=CONTEST)] = None,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="The report folder (made if missing; "
                                                   "an earlier report there is brought up to date).",
                                                   show_default="RUN/report", rich_help_panel=OUTPUT)] = None,
    every: Annotated[Optional[int], typer.Option(help="Show the champions of every K-th generation (and the "
                                                 "last).", show_default="about 10 shown", rich_help_panel=OUTPUT)] = None,
    size: Annotated[str, typer.Option(help="Video size, WIDTHxHEIGHT in pixels.", rich_help_panel=OUTPUT)] = "320x240",
    videos: Annotated[bool, typer.Option(help="Render a video of each champions' contest (the 3D replay "
                                         "and the diagrams are always there).", rich_help_panel=OUTPUT)] = True,
) -> None:
    """Write a run's report: index.html with its configuration and table, figures, the champions'
    videos and genomes, a 3D replay of their contests, and the analyses if there are any.

    The folder is self-contained: it opens from disk in a browser, with no server and no internet.
    """
    from dataclasses import replace

    from bestiary.checks import Invalid
    from bestiary.contest import ContestConfig
    from bestiary.store import StoreError
    from bestiary.viz.render import RenderError, parse_size
    from bestiary.viz.report import ReportError, ReportOptions, write_report
    from bestiary.viz.report import follow as follow_run

    if every is not None and every < 1:
        raise typer.BadParameter(f"{every} is outside [1, inf)", param_hint="--every")
    try:
        width, height = parse_size(size)
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="--size") from None
    if seconds is not None:
        try:
            replace(ContestConfig(), seconds=seconds)
        except Invalid as e:
            raise typer.BadParameter("; ".join(m for _, m in e.problems), param_hint="--seconds") from None
    out = output if output is not None else run / "report"
    options = ReportOptions(every=every, width=width, height=height, seconds=seconds, videos=videos,
                            refresh=REFRESH if follow else None)
    common.say_if_compiling()
    try:
        with common.Bar("report", "champions") as bar:
            def step(text: str, done: int, total: int) -> None:  # a count and the time left, on a terminal
                bar(done, total, label=text)

            if not follow:
                index = write_report(run, out, options, progress=step)
            else:
                for opened, metrics in follow_run(run, interval):
                    if not metrics:
                        common.note(f"{run}: waiting for the first generation")
                        continue
                    index = write_report(run, out, options, progress=step)  # reloading while the run goes on
                    common.note(f"wrote {index} ({len(metrics)} of {opened.config.generations} generations)")
                return
    except ReportError as e:
        raise common.fail(f"--output: {e}" if e.folder else str(e)) from None
    except (StoreError, RenderError, ValueError) as e:
        raise common.fail(str(e)) from None
    except OSError as e:
        raise common.fail(f"--output: cannot write {out}: {e.strerror.lower() if e.strerror else e}") from None
    except KeyboardInterrupt:
        raise common.fail("interrupted", common.EXIT_INTERRUPTED) from None
    common.note(f"wrote {index}; open it in a browser (file://{index.resolve()})")
