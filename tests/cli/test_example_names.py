"""`example:NAME` works wherever a genome file is accepted: contest, export, evolve --seed-genome
and a run configuration's seed_genomes."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.evolution import config as config_io
from bestiary.evolution.run import open_run
from bestiary.genome.io import load

runner = CliRunner(env={"COLUMNS": "200"})


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def test_contest_between_examples() -> None:
    result = run("contest", "example:reacher", "example:worm", "--seconds", "0.5")
    assert result.exit_code == 0, result.output
    assert "example:reacher" in result.output and "example:worm" in result.output


def test_contest_with_an_unknown_example_names_the_choices() -> None:
    result = run("contest", "example:reacher", "example:wurm")
    assert result.exit_code == 1
    assert "example:wurm: no such example; the examples are example:legs_many" in result.output


def test_export_an_example(tmp_path: Path) -> None:
    out = tmp_path / "worm.xml"
    result = run("export", "example:worm", "--mjcf", out)
    assert result.exit_code == 0, result.output
    assert out.read_text().startswith("<mujoco")


def test_evolve_seeded_from_an_example(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = run("evolve", "--seed-genome", "example:worm", "--species", "1", "--population", "2",
                 "--generations", "1", "--seconds", "0.5", "--workers", "1", "--out", out)
    assert result.exit_code == 0, result.output
    seeded = open_run(out)
    assert seeded.config.seed_genomes == ("example:worm",)
    assert seeded.genome(0, 0, 0) == load("example:worm")  # the seed itself is individual 0


def test_a_config_file_names_examples_not_paths(tmp_path: Path) -> None:
    config = config_io.loads('seed_genomes = ["example:worm", "worm.json"]\nspecies = 2', base=tmp_path)
    assert config.seed_genomes == ("example:worm", str(tmp_path / "worm.json"))
