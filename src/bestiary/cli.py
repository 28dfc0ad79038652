"""The `bestiary` command line: a thin layer over the Python API.

Each command group lives in its own module under `bestiary.commands` and registers itself here.
"""

from __future__ import annotations

import typer

from bestiary.commands import contest, evolve, genome

app = typer.Typer(
    name="bestiary",
    help="Evolve 3D virtual creatures that compete for a cube (Sims 1994).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
genome.register(app)
contest.register(app)
evolve.register(app)

if __name__ == "__main__":
    app()
