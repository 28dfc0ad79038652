"""The `bestiary` command line: a thin layer over the Python API.

Each command group lives in its own module under `bestiary.commands` and registers itself here.
The root command turns click's usage errors (a value that is not a number, an unknown option, a
missing argument) into one line and exit status 2, for every command, `genome ...` included, and
any file or database error a command did not report itself into one line and exit status 1.
Every command's help is made to read well in one place, here (`_readable`: common.Command).
"""

from __future__ import annotations

import sqlite3
import sys
from collections.abc import Sequence
from typing import Any

import typer
from typer.core import TyperCommand
from typer.models import DefaultPlaceholder

from bestiary.commands import common, contest, evolve, genome, report, tournament, watch


class _OneLineErrors(common.Group):
    """The root group: click's errors as one `error: ...` line instead of a usage box."""

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,  # type: ignore[override]
             complete_var: str | None = None, standalone_mode: bool = True, **extra: Any) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            status = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except common.ClickException as e:
            if type(e).__name__ == "NoArgsIsHelpError":  # the help is already shown
                sys.exit(common.EXIT_USAGE)
            common.error(common.click_error_line(e))
            sys.exit(getattr(e, "exit_code", common.EXIT_FAILURE))
        except (typer.Abort, common.Abort):
            common.error("aborted")
            sys.exit(common.EXIT_FAILURE)
        except (OSError, sqlite3.Error) as e:  # a write no command foresaw (a full disk, ...): still one line
            common.error(common.io_error_line(e))
            sys.exit(common.EXIT_FAILURE)
        sys.exit(status if isinstance(status, int) else 0)


app = typer.Typer(
    name="bestiary",
    cls=_OneLineErrors,
    help="Evolve 3D virtual creatures that compete for a cube (Sims 1994).",
    epilog=common.EXIT_STATUS_HELP,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
genome.register(app)
contest.register(app)
evolve.register(app)
tournament.register(app)
watch.register(app)
report.register(app)


def _readable(group: typer.Typer) -> None:
    """Give every command of `group` and of its subgroups the class whose help reads well
    (common.Command and common.Group: paragraphs that flow, flags as flags, defaults plain)."""
    for info in group.registered_commands:
        if info.cls in (None, TyperCommand):  # typer's default: no class chosen on purpose
            info.cls = common.Command
    for sub in group.registered_groups:
        if sub.typer_instance is not None:
            if isinstance(sub.cls, DefaultPlaceholder) and isinstance(sub.typer_instance.info.cls, DefaultPlaceholder):
                sub.cls = common.Group
            _readable(sub.typer_instance)


_readable(app)

if __name__ == "__main__":
    app()
