"""Placeholder: replaced by the module's real commands."""

import typer


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
