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
    mixed = all(line in result.output.splitlines() for line in stderr.splitlines())
    return result.output if mixed else result.output + stderr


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
        db.execute("UPDATE individuals SET genome = '{\"format\": 1, \"nod' WHERE generation = 1 AND species = 1 "
                   "AND idx = ?", (index,))
    result = run("best", copy, "--species", "1")
    assert result.exit_code == 1
    assert (f"error: {copy}: the stored genome of individual {index} of species 1 in generation 1 is damaged "
            "(Unterminated string") in error_line(result)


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


# --- a full disk, a read-only file system: one line, and nothing lost ---


def _fill_disk_at_generation(monkeypatch: pytest.MonkeyPatch, generation: int) -> None:
    """Make writing `generation` fail as SQLite fails on a full disk, inside the real transaction."""
    from bestiary import store

    real = store.Store.write_generation

    def write(self, gen_row, *rows):  # type: ignore[no-untyped-def]
        if gen_row["generation"] == generation:
            with store._transaction(self._db, self.path):
                self._db.execute("DELETE FROM generations WHERE generation = 0")  # undone by the rollback
                raise sqlite3.OperationalError("database or disk is full")
        return real(self, gen_row, *rows)

    monkeypatch.setattr(store.Store, "write_generation", write)


def test_a_full_disk_mid_run_is_one_line_that_says_resume_and_resume_continues_exactly(
        tmp_path: Path, tiny_run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "full"
    with monkeypatch.context() as m:
        _fill_disk_at_generation(m, 1)
        failed = run("evolve", *TINY, "--out", out)
    assert failed.exit_code == 1
    line = error_line(failed)
    assert line.startswith(f"error: {out / 'run.db'}: cannot write: the disk is full;")
    assert f"`bestiary resume {out}` continues" in line
    assert "1 of 2 generations complete" in run("status", out).output  # generation 0 kept whole

    with monkeypatch.context() as m:
        _fill_disk_at_generation(m, 1)
        again = run("resume", out)
    assert again.exit_code == 1 and f"`bestiary resume {out}` continues" in error_line(again)

    resumed = run("resume", out)  # space again
    assert resumed.exit_code == 0, printed(resumed)
    with sqlite3.connect(out / "run.db") as db, sqlite3.connect(tiny_run / "run.db") as whole:
        query = "SELECT generation, species, idx, genome, fitness FROM individuals ORDER BY 1, 2, 3"
        assert db.execute(query).fetchall() == whole.execute(query).fetchall()


def test_a_full_results_file_is_one_line_for_tournament_and_analyze(
        copy: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from bestiary.analysis import referee

    def full(self, played):  # type: ignore[no-untyped-def]
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(referee.ResultStore, "_add", full)
    for args in (["tournament", "example:worm", "example:legs_many", "--seconds", "0.3", "--workers", "1",
                  "--output", tmp_path / "t.png"],
                 ["analyze", copy, "--seconds", "0.3", "--workers", "1"]):
        result = run(*args)
        assert result.exit_code == 1, printed(result)
        assert "cannot write the results file (the disk is full)" in error_line(result)


@pytest.mark.parametrize("command, name, option", [("plot", "out.png", "--output"), ("best", "best.json", "--output"),
                                                   ("contest", "c.mp4", "--video"), ("report", "report", "--output")])
def test_a_full_disk_for_an_output_file_is_one_line(copy: Path, tmp_path: Path, command: str, name: str,
                                                     option: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    real = os.replace

    def full(src, dst):  # type: ignore[no-untyped-def]
        raise OSError(28, "No space left on device", str(dst))

    target = tmp_path / name
    args = {"contest": ["example:worm", "example:legs_many", "--seconds", "0.2"],
            "report": [copy, "--no-videos"]}.get(command, [copy])
    monkeypatch.setattr(os, "replace", full)
    result = run(command, *args, option, target)
    monkeypatch.setattr(os, "replace", real)
    assert result.exit_code == 1
    assert f"{option}: cannot write {target}" in error_line(result)
    assert error_line(result).endswith("no space left on device")
    if command != "report":  # (a report's folder stays, for a rerun to bring up to date)
        assert os.listdir(tmp_path) == ["copy"]  # nothing half-written left


@pytest.fixture
def small_disk(tmp_path: Path):  # type: ignore[no-untyped-def]
    """A 16 MB tmpfs (root only), unmounted after the test."""
    import subprocess

    mount = tmp_path / "disk"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(mount)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (root only): {made.stderr.decode().strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_real_full_disk_is_one_line_and_resume_continues_once_there_is_space(
        small_disk: Path, tiny_run: Path) -> None:
    import os
    import shutil as sh

    out = small_disk / "run"
    sh.copytree(tiny_run, out)
    with sqlite3.connect(out / "run.db") as db:  # back to generation 0 only: resume has one to write
        for table in ("generations", "species_metrics", "individuals", "contests"):
            db.execute(f"DELETE FROM {table} WHERE generation = 1")
    with sqlite3.connect(out / "run.db") as db:
        db.execute("VACUUM")
    filler = small_disk / "filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT)  # unbuffered: no flush left to fail at close
    try:
        for size in (65536, 4096, 1):  # fill the disk to the last byte
            try:
                while True:
                    os.write(fd, b"\0" * size)
            except OSError:
                pass
    finally:
        os.close(fd)
    failed = run("resume", out)
    assert failed.exit_code == 1, printed(failed)
    line = error_line(failed)
    assert "the disk is full" in line and f"`bestiary resume {out}` continues" in line
    assert "1 of 2 generations complete" in run("status", out).output

    filler.unlink()
    resumed = run("resume", out)
    assert resumed.exit_code == 0, printed(resumed)
    with sqlite3.connect(out / "run.db") as db, sqlite3.connect(tiny_run / "run.db") as whole:
        query = "SELECT generation, species, idx, genome, fitness FROM individuals ORDER BY 1, 2, 3"
        assert db.execute(query).fetchall() == whole.execute(query).fetchall()


# --- a damaged run.db: every reader says so, resume writes nothing into it ---


def _overwrite(db: Path, offset: int, count: int = 2048) -> None:
    with open(db, "r+b") as f:
        f.seek(offset)
        f.write(bytes((i * 37 + 11) % 256 for i in range(count)))


def test_a_damaged_run_db_is_reported_by_every_reader_and_resume_leaves_it_untouched(
        copy: Path, tmp_path: Path) -> None:
    db = copy / "run.db"
    page = 4096
    _overwrite(db, 5 * page)  # a page's header and cells: a b-tree SQLite can no longer trust
    before = db.read_bytes()
    commands = [["status", copy], ["best", copy], ["plot", copy, "--output", tmp_path / "p.png"],
                ["resume", copy, "--generations", "3"], ["analyze", copy, "--seconds", "0.3"],
                ["tournament", copy, "--seconds", "0.3", "--output", tmp_path / "t.png"],
                ["report", copy, "--output", tmp_path / "report", "--no-videos"]]
    for args in commands:
        result = run(*args)
        assert result.exit_code == 1, (args, printed(result))
        assert f"{db} is damaged" in error_line(result), args
    assert db.read_bytes() == before
    assert not (copy / "run.db-wal").exists() or (copy / "run.db-wal").stat().st_size == 0


def test_a_value_of_the_wrong_type_is_one_line_naming_the_row(copy: Path) -> None:
    with sqlite3.connect(copy / "run.db") as db:
        db.execute("UPDATE individuals SET fitness = 'abc' WHERE generation = 1 AND species = 0 AND idx = 2")
    for args in (["resume", copy, "--generations", "3"], ["status", copy]):
        result = run(*args)
        assert result.exit_code == 1, printed(result)
        assert (f"{copy / 'run.db'} is damaged: individuals.fitness is 'abc' (text, not a number) where "
                "generation = 1, species = 0, idx = 2") in error_line(result)
