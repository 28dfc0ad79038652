"""What `evolve` and `resume` print per generation (issue 28 item 5): a line that fits 100
columns, and a first line that says what "best" is relative to."""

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

from bestiary.commands.evolve import _generation_line, _legend
from bestiary.evolution.config import RunConfig

LINE = re.compile(r"gen +\d+  A: best \d\.\d{3} \d+\.\d{2} m \d+\.\d parts  B: best \d\.\d{3} \d+\.\d{2} m "
                  r"\d+\.\d parts  \d+ contests( \d+ cut)? \d+(\.\d)? s")


def _metrics(generation: int = 999, contests: int = 999, cut: int = 99, seconds: float = 999.4,
             distance: float = 9.99, parts: float = 39.9) -> dict:
    return {"generation": generation, "best_fitness": [1.198, 0.694], "best_distance": [distance, distance],
            "mean_parts": [parts, parts], "contests": contests, "cut": cut, "wall_seconds": seconds}


def test_the_generation_line_of_two_species_fits_100_columns() -> None:
    line = _generation_line(_metrics())  # the widest numbers a long run of two species has
    assert len(line) <= 100, (len(line), line)
    assert LINE.fullmatch(line), line
    assert _generation_line(_metrics(3, 60, 0, 8.26, 0.532, 3.4)) == (
        "gen   3  A: best 1.198 0.53 m 3.4 parts  B: best 0.694 0.53 m 3.4 parts  60 contests 8.3 s")
    assert _generation_line(_metrics(12, 585, 2, 45.23)).endswith("  585 contests 2 cut 45.2 s")


def test_on_a_100_column_console_the_line_is_one_row() -> None:
    out = Console(file=io.StringIO(), width=100, color_system=None)
    out.print(_generation_line(_metrics()))
    assert len(out.file.getvalue().splitlines()) == 1


@pytest.mark.parametrize("config, says", [
    (RunConfig(), "relative to the other species (1 = even, at most 2: it falls when the other species gets "
                  "better, which is not failure)"),
    (RunConfig(species=1, pattern="tournament"), "relative to the other members it met (1 = even"),
    (RunConfig(species=1, pattern="solo"), "relative to a still opponent at the starting line"),
    (RunConfig(species=1, pattern="solo", task="walk"), '"best" is its best fitness (distance walked, m)'),
])
def test_the_legend_says_what_best_is_relative_to(config: RunConfig, says: str) -> None:
    assert says in _legend(config)


def _on_a_terminal(command: list[str], columns: int) -> str:
    """What `command` draws on a terminal of `columns` (standard output and error both on it),
    its escape sequences removed, split at carriage returns too."""
    pty = pytest.importorskip("pty")
    terminal, child = pty.openpty()
    process = subprocess.Popen(command, stdout=child, stderr=child, stdin=subprocess.DEVNULL,
                               env={**os.environ, "COLUMNS": str(columns), "LINES": "40", "MUJOCO_GL": "egl"})
    os.close(child)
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
    assert process.wait(timeout=60) == 0, drawn.decode(errors="replace")
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b\][^\x07]*\x07", "", drawn.decode(errors="replace"))
    return text.replace("\r\n", "\n").replace("\r", "\n")


def test_at_100_columns_no_generation_line_wraps(tmp_path: Path) -> None:
    """`bestiary evolve` at a 100-column terminal: each generation line whole on one row (at 120
    columns the old line of about 118 characters wrapped between a number and its unit)."""
    out = tmp_path / "run"
    text = _on_a_terminal([sys.executable, "-m", "bestiary.cli", "evolve", "--population", "4", "--generations",
                           "2", "--seconds", "0.2", "--workers", "1", "--out", str(out)], 100)
    rows = [row.strip() for row in text.split("\n")]
    generations = [row for row in rows if row.startswith("gen ") and "parts" in row]
    assert len(generations) == 2, text
    assert all(LINE.fullmatch(row) for row in generations), generations
    banner = " ".join(text[text.index("Evolving into"):].split())
    assert banner.startswith(f"Evolving into {out}: task cube, 2 species x 4"), banner
    assert '"best" is its best fitness, relative to the other species (1 = even' in banner
