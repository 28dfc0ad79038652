"""What a person reads: every command's help, the progress bar, and which stream gets what."""

from __future__ import annotations

import io
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rich.console import Console
from typer.main import get_command
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.commands.evolve import _Bars

runner = CliRunner(env={"COLUMNS": "200"})


def _commands(command, path=()):  # type: ignore[no-untyped-def]
    """(path, click command) of every command and group of the app."""
    yield path, command
    for name, sub in getattr(command, "commands", {}).items():
        yield from _commands(sub, (*path, name))


COMMANDS = list(_commands(get_command(app)))


def _flat(text: str) -> str:
    """Help text without its boxes and line breaks."""
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", text).split())


def test_all_commands_are_walked() -> None:
    names = {" ".join(path) for path, _ in COMMANDS}
    assert {"evolve", "best", "plot", "contest", "export", "genome random"} <= names


@pytest.mark.parametrize("path, command", COMMANDS, ids=[" ".join(p) or "bestiary" for p, _ in COMMANDS])
def test_help_shows_every_option_help_and_default_whole(path: tuple[str, ...], command) -> None:  # type: ignore[no-untyped-def]
    """Text in square brackets in a help string used to be eaten as rich markup
    (`Generation [default: the last complete].` showed as `Generation .`)."""
    result = runner.invoke(app, [*path, "--help"])
    assert result.exit_code == 0, result.output
    shown = _flat(result.stdout)
    for param in command.params:
        if param.help:
            assert _flat(param.help) in shown, f"{param.name}: {param.help!r}"
        if isinstance(getattr(param, "show_default", None), str):
            assert f"[default: {param.show_default}]" in shown, param.name  # plain: no parentheses
    for bracketed in re.findall(r"\[[^\]]*\]", command.help or ""):
        assert _flat(bracketed) in shown


@pytest.mark.parametrize("path, default", [(("best",), "the last complete"), (("plot",), "RUN/fitness.png"),
                                           (("contest",), "the exact start")])
def test_defaults_said_in_words_are_shown(path: tuple[str, ...], default: str) -> None:
    assert f"[default: {default}]" in _flat(runner.invoke(app, [*path, "--help"]).stdout)


def test_the_app_help_documents_the_exit_status() -> None:
    shown = _flat(runner.invoke(app, ["--help"]).stdout)
    assert "Exit status: 0 done; 1 the command failed while running" in shown
    assert "2 usage: a bad option, argument or configuration value; 130 interrupted." in shown


def test_the_progress_bar_labels_elapsed_and_remaining_time() -> None:
    bars = _Bars()
    bars.bar.add_task("gen 19 contests", total=57, completed=31)
    console = Console(file=io.StringIO(), width=160, color_system=None)
    console.print(bars.bar.make_tasks_table(bars.bar.tasks))
    line = console.file.getvalue().strip()
    # the two times carry their own labels, in that order, after the count (the labels are read,
    # never a time)
    labels = ("elapsed", "left")
    assert line.startswith("gen 19 contests") and "31/57" in line, line
    assert tuple(w for w in line.split() if w in labels) == labels, line
    assert line.index("31/57") < line.index(labels[0]) < line.index(labels[1]), line


def test_generation_lines_reach_a_redirected_stdout_while_the_bar_draws_on_a_terminal(tmp_path: Path) -> None:
    """`bestiary evolve > log` at a terminal: the bar on stderr (the terminal), and every
    generation line in the log, not drawn through the bar onto the terminal."""
    pty = pytest.importorskip("pty")
    terminal, stderr = pty.openpty()
    out = tmp_path / "run"
    command = [sys.executable, "-m", "bestiary.cli", "evolve", "--population", "4", "--generations", "2",
               "--seconds", "0.2", "--workers", "1", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=stderr, stdin=subprocess.DEVNULL,
                               env={**os.environ, "COLUMNS": "60", "MUJOCO_GL": "egl"})
    os.close(stderr)
    drawn = b""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        ready, _, _ = select.select([terminal], [], [], 0.1)
        if ready:
            try:
                chunk = os.read(terminal, 4096)
            except OSError:  # the other end closed
                break
            if not chunk:
                break
            drawn += chunk
        elif process.poll() is not None:
            break
    os.close(terminal)
    logged = process.stdout.read().decode()
    assert process.wait(timeout=60) == 0, drawn.decode(errors="replace")
    assert [line.split()[:2] for line in logged.splitlines()] == [["gen", "0"], ["gen", "1"]], logged
    text = drawn.decode(errors="replace")
    assert f"Evolving into {out}" in text and "Done: 2 generations" in text
    assert "A: best" not in text  # the data went to the log only
