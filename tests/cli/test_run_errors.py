"""Run directories through the CLI: each bad command line gets one clear line and exit 1 or 2,
never a traceback; resume under another environment is refused, forced, and shown by status."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bestiary.cli import app

runner = CliRunner(env={"COLUMNS": "1000"})  # no wrapping: each message is one line
TINY = ["--population", "4", "--generations", "2", "--seconds", "0.5", "--workers", "1", "--seed", "2"]

from bestiary.versions import PHYSICS_VERSION as _P  # noqa: E402

NOW, NEXT = str(_P), str(_P + 1)  # the physics version here and a different one


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def printed(result) -> str:  # type: ignore[no-untyped-def]
    """Everything the command printed (click >= 8.2 mixes stderr into output; older keeps it apart)."""
    stderr = result.stderr if result.stderr_bytes is not None else ""
    return result.output if stderr in result.output else result.output + stderr


def error_line(result) -> str:  # type: ignore[no-untyped-def]
    """The one `error:` line a failed command printed (asserting there is exactly one)."""
    text = printed(result)
    assert "Traceback" not in text, text
    lines = [line for line in text.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, text
    return lines[0]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "tiny"
    result = run("evolve", *TINY, "--out", out)
    assert result.exit_code == 0, printed(result)
    return out


@pytest.fixture
def copy(tiny_run: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(tiny_run, tmp_path / "copy"))


# A table of bad command lines: arguments ({tmp} is a fresh directory holding a regular file
# `file`), the exit code, and the message the error line must hold.
CASES = [
    (["evolve", *TINY, "--out", "{tmp}/file/sub"], 1,
     "cannot create the run directory {tmp}/file/sub: {tmp}/file is not a directory"),
    (["evolve", *TINY, "--seconds", "0", "--out", "{tmp}/run"], 2, "contest.seconds: 0.0 is outside (0, 600]"),
    (["evolve", "--pattern", "k-random", "--opponents", "99", "--population", "4", "--out", "{tmp}/run"], 2,
     "opponents: 99 is outside [1, 4] (k-random: at most the possible opponents of an individual, "
     "the members of the other species)"),
    (["evolve", "--species", "1", "--pattern", "k-random", "--opponents", "4", "--population", "4",
      "--out", "{tmp}/run"], 2, "opponents: 4 is outside [1, 3]"),
    (["resume", "{tmp}/file"], 1, "{tmp}/file: not a directory (a run directory holds run.db)"),
    (["status", "{tmp}/file"], 1, "{tmp}/file: not a directory"),
    (["resume", "{tmp}/nope"], 1, "{tmp}/nope: no such run directory"),
]


@pytest.mark.parametrize("args, code, message", CASES)
def test_bad_command_lines_get_one_clear_line(tmp_path: Path, args: list[str], code: int, message: str) -> None:
    (tmp_path / "file").write_text("a regular file")
    result = run(*[a.format(tmp=tmp_path) for a in args])
    assert result.exit_code == code, printed(result)
    assert message.format(tmp=tmp_path) in error_line(result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # nothing left behind


def test_best_on_a_damaged_genome_names_the_run_and_the_individual(copy: Path) -> None:
    with sqlite3.connect(copy / "run.db") as db:
        index = db.execute("SELECT best_index FROM species_metrics WHERE generation = 1 AND species = 1").fetchone()[0]
        db.execute("UPDATE individuals SET genome = x'789c2062726f6b656e' WHERE generation = 1 AND species = 1 "
                   "AND idx = ?", (index,))
    result = run("best", copy, "--species", "1")
    assert result.exit_code == 1
    assert (f"error: {copy}: the stored genome of individual {index} of species 1 in generation 1 is damaged "
            "(Error -3 ") in error_line(result)


def test_resume_under_another_environment_is_refused_then_forced_and_status_says_so(
        copy: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from bestiary import versions

    real = versions.environment()
    monkeypatch.setattr(versions, "environment", lambda: {**real, "physics": NEXT, "numba": "0.1"})
    assert "reproducible" not in run("status", copy).output.lower()

    refused = run("resume", copy, "--generations", "3")
    assert refused.exit_code == 1
    line = error_line(refused)
    assert f"(physics {NOW} -> {NEXT}, numba {real['numba']} -> 0.1)" in line and f"bestiary resume {copy} --force" in line
    assert "2 of 2 generations complete" in run("status", copy).output

    forced = run("resume", copy, "--generations", "3", "--force")
    assert forced.exit_code == 0, printed(forced)
    status = run("status", copy)
    assert status.exit_code == 0 and "3 of 3 generations complete" in status.output
    (line,) = [x for x in status.output.splitlines() if "reproducible" in x.lower()]
    assert line.startswith(f"Not reproducible: generations from 2 were run with physics {NOW} -> {NEXT}, numba {real['numba']} "
                           "-> 0.1 (resumed by force on ")


def test_resume_in_the_same_environment_needs_no_force(copy: Path) -> None:
    result = run("resume", copy, "--generations", "3")
    assert result.exit_code == 0, printed(result)
    status = run("status", copy)
    assert "3 of 3 generations complete" in status.output and "reproducible" not in status.output.lower()
