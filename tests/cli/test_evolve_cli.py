"""`bestiary evolve|resume|status|best|plot` through the real CLI app, on real (tiny) contests."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.genome.io import load

runner = CliRunner(env={"COLUMNS": "200"})
narrow = CliRunner(env={"COLUMNS": "40"})  # a pipe (not a terminal) with a narrow COLUMNS
TINY = ["--population", "4", "--generations", "2", "--seconds", "0.5", "--workers", "1", "--seed", "2"]


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def output(result) -> str:  # type: ignore[no-untyped-def]
    """Everything printed, with line wrapping undone."""
    return " ".join((result.output + (result.stderr if result.stderr_bytes is not None else "")).split())


GENERATION_LINE = re.compile(r"gen +(\d+)  A: best \d\.\d{3} \d+\.\d{2} m \d+\.\d parts  "
                             r"B: best \d\.\d{3} \d+\.\d{2} m \d+\.\d parts  \d+ contests( \d+ cut)? "
                             r"\d+(\.\d)? s")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "tiny"
    result = narrow.invoke(app, ["evolve", *TINY, "--out", str(out)])
    assert result.exit_code == 0, output(result)
    # One whole line per generation on standard output, however narrow COLUMNS is (a pipe is
    # never wrapped); the banner and the closing note on standard error.
    assert [GENERATION_LINE.fullmatch(line) is not None for line in result.stdout.splitlines()] == [True, True]
    assert [GENERATION_LINE.fullmatch(line)[1] for line in result.stdout.splitlines()] == ["0", "1"]
    assert result.stderr.splitlines()[0] == (f"Evolving into {out}: task cube, 2 species x 4, 2 generations, all-vs-best, "
                                             "0.5 s contests, seed 2. Each line: per species, \"best\" is its best "
                                             "fitness, relative to the other species (1 = even, at most 2: it falls "
                                             "when the other species gets better, which is not failure), then its "
                                             "best distance to the cube (m) and its mean parts; then the contests "
                                             "and the time.")
    assert result.stderr.splitlines()[-1].startswith(f"Done: 2 generations in {out}.")
    return out


def test_evolve_writes_a_run_directory(tiny_run: Path) -> None:
    assert (tiny_run / "config.toml").is_file() and (tiny_run / "run.db").is_file()
    text = (tiny_run / "config.toml").read_text()
    assert "population = 4" in text and "seconds = 0.5" in text


def test_status_shows_a_table_per_generation(tiny_run: Path) -> None:
    result = narrow.invoke(app, ["status", str(tiny_run)])
    assert result.exit_code == 0, output(result)
    assert "2 of 2 generations complete" in result.stdout
    lines = [line.split() for line in result.stdout.splitlines()]
    header = ["gen", "contests", "cut", "A", "fit", "A", "dist", "A", "parts", "A", "ok", "B", "fit", "B", "dist", "B", "parts", "B", "ok", "time", "s"]
    assert header in lines  # one line, not wrapped at COLUMNS=40: a pipe
    rows = [cells for cells in lines if cells and cells[0] in ("0", "1")]
    assert [cells[0] for cells in rows] == ["0", "1"] and all(len(cells) == 12 for cells in rows)
    assert "fit: best relative fitness; dist: best distance to the cube (m); parts: mean parts of the viable; " \
           "ok: viable members" in result.stdout.splitlines()


def test_best_writes_a_loadable_genome(tiny_run: Path, tmp_path: Path) -> None:
    result = run("best", tiny_run, "--gen", "1", "--species", "1", "-o", tmp_path / "g.json")
    assert result.exit_code == 0, output(result)
    from bestiary.evolution.run import open_run

    assert load(tmp_path / "g.json") == open_run(tiny_run).best(1, 1)
    named = run("best", tiny_run, "--gen", "1", "--species", "B", "-o", tmp_path / "b.json")  # B is species 1
    assert named.exit_code == 0, output(named)
    assert load(tmp_path / "b.json") == load(tmp_path / "g.json")
    assert run("best", tiny_run, "-s", "b").output == run("best", tiny_run, "-s", "1").output
    printed = run("best", tiny_run)
    assert printed.exit_code == 0 and '"format"' in printed.output


def test_plot_writes_a_two_panel_png(tiny_run: Path, tmp_path: Path) -> None:
    result = run("plot", tiny_run, "-o", tmp_path / "fitness.png")
    assert result.exit_code == 0, output(result)
    import matplotlib.image

    image = matplotlib.image.imread(tmp_path / "fitness.png")
    assert image.shape[0] > 400 and image.shape[1] > 600
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_resume_of_a_complete_run_has_nothing_to_do_and_can_extend(tiny_run: Path, tmp_path: Path) -> None:
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(tiny_run, copy)
    result = run("resume", copy)
    assert result.exit_code == 0 and "nothing to do" in output(result)
    result = run("resume", copy, "--generations", "3")
    assert result.exit_code == 0, output(result)
    assert "3 of 3 generations complete" in run("status", copy).output


@pytest.mark.parametrize("command", ["evolve", "resume", "status", "best", "plot"])
def test_help(command: str) -> None:
    result = run(command, "--help")
    assert result.exit_code == 0 and "Usage" in result.output


def test_evolve_help_shows_the_run_config_defaults() -> None:
    from bestiary.evolution.config import RunConfig

    text = " ".join(run("evolve", "--help").output.split())
    d = RunConfig()
    for value in (d.population, d.generations, d.pattern, d.survival, d.contest.seconds):
        assert f"[default: {value}]" in text


@pytest.mark.parametrize("args, message", [
    (["--population", "1"], "population: 1 is outside [2, 10000]"),
    (["--survival", "1.5"], "survival: 1.5 is outside (0, 1)"),
    (["--pattern", "tournament"], "pattern: 'tournament' needs species = 1"),
    (["--seconds", "-2"], "contest.seconds: -2.0 is outside (0, 600]"),
    (["--species", "1", "--seed-genome", "a.json", "--seed-genome", "b.json"], "seed_genomes: 2 files for 1 species"),
])
def test_bad_options_are_named_and_nothing_is_written(tmp_path: Path, args: list[str], message: str) -> None:
    result = run("evolve", *args, "--out", tmp_path / "run")
    assert result.exit_code == 2
    assert message in output(result)
    assert not (tmp_path / "run").exists()


def test_bad_config_file_is_named_and_nothing_is_written(tmp_path: Path) -> None:
    (tmp_path / "run.toml").write_text("population = 8\ngenerashuns = 3\n")
    result = run("evolve", "--config", tmp_path / "run.toml", "--out", tmp_path / "run")
    assert result.exit_code == 2
    assert "generashuns: unknown key (did you mean generations?)" in output(result)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("setting, named", [("species = 2", "runs 1 species, but {file} sets species = 2"),
                                             ('pattern = "all-vs-best"',
                                              "runs the solo pattern, but {file} sets pattern = 'all-vs-best'")])
def test_an_option_that_contradicts_the_file_is_refused_naming_both(tmp_path: Path, setting: str, named: str) -> None:
    file = tmp_path / "c.toml"
    file.write_text(f"{setting}\npopulation = 4\n")
    result = run("evolve", "--config", file, "--task", "walk", "--out", tmp_path / "run")
    assert result.exit_code == 2
    assert f"--task walk (one creature per trial) {named.format(file=file)}: give --" in output(result)
    assert not (tmp_path / "run").exists()


def test_a_config_file_with_a_byte_order_mark_is_read(tmp_path: Path) -> None:
    from bestiary.evolution import config as config_io

    file = tmp_path / "c.toml"
    file.write_bytes("\ufeffpopulation = 7\n".encode())
    assert config_io.load(file).population == 7


def test_missing_seed_genome_is_named(tmp_path: Path) -> None:
    result = run("evolve", "--seed-genome", tmp_path / "nope.json", "--out", tmp_path / "run")
    assert result.exit_code == 2 and "seed_genomes[0]" in output(result) and "no such file" in output(result)
    assert not (tmp_path / "run").exists()


def test_existing_directory_is_refused_before_any_banner(tiny_run: Path) -> None:
    before = (tiny_run / "run.db").read_bytes()
    result = run("evolve", *TINY, "--out", tiny_run)
    assert result.exit_code == 1
    [line] = result.stderr.splitlines()  # the error alone, no "Evolving into ..." before it
    assert line.startswith(f"error: {tiny_run} already exists")
    assert result.stdout == ""
    assert (tiny_run / "run.db").read_bytes() == before


@pytest.mark.parametrize("command", [["status"], ["best"], ["plot"], ["resume"]])
def test_damaged_run_db_is_reported_without_a_traceback(tmp_path: Path, command: list[str]) -> None:
    (tmp_path / "run.db").write_bytes(b"\x00garbage" * 1000)
    result = run(*command, tmp_path)
    assert result.exit_code == 1
    assert "damaged or not a Bestiary run database" in output(result)
    assert "Traceback" not in output(result)


def test_not_a_run_directory(tmp_path: Path) -> None:
    result = run("status", tmp_path)
    assert result.exit_code == 1 and "not a run directory" in output(result)
