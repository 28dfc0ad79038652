"""The paper's other experiments as the README writes them (tiny sizes, real contests): a
champion seeding a run against a new opponent, and a one-species tournament run."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.genome.io import load, to_dict

runner = CliRunner(env={"COLUMNS": "200"})
TINY = ["--population", "4", "--generations", "2", "--seconds", "0.5", "--workers", "1"]


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def generation0(path: Path, species: int) -> list[tuple[str, dict]]:
    """(operator, genome) of each member of `species` in generation 0, by index."""
    with sqlite3.connect(path / "run.db") as db:
        rows = db.execute("SELECT operator, genome FROM individuals WHERE generation = 0 AND species = ? "
                          "ORDER BY idx", (species,)).fetchall()
    return [(op, json.loads(genome)) for op, genome in rows]


def test_a_champion_seeds_a_species_against_a_new_opponent(tmp_path: Path) -> None:
    demo, rematch = tmp_path / "demo", tmp_path / "rematch"
    assert run("evolve", *TINY, "--out", demo).exit_code == 0
    assert run("best", demo, "--species", "1", "-o", tmp_path / "champ.json").exit_code == 0
    result = run("evolve", *TINY, "--seed-genome", tmp_path / "champ.json", "--seed", "7", "--out", rematch)
    assert result.exit_code == 0, result.output
    champion = to_dict(load(tmp_path / "champ.json"))
    seeded = generation0(rematch, 0)
    assert seeded[0] == ("seed", champion)  # the champion itself, then mutants of it
    assert all(op == "seed" for op, _ in seeded[1:]) and any(g != champion for _, g in seeded[1:])
    opponents = generation0(rematch, 1)
    assert all(op == "random" for op, _ in opponents)
    assert [g for _, g in opponents] != [g for _, g in generation0(demo, 1)]  # a new opponent: --seed 7


@pytest.fixture(scope="module")
def bracket(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("one") / "bracket"
    result = run("evolve", "--species", "1", "--pattern", "tournament", *TINY, "--population", "6", "--out", out)
    assert result.exit_code == 0, result.output
    return out


def test_a_one_species_tournament_run_plays_a_knockout(bracket: Path) -> None:
    result = run("status", bracket)
    assert result.exit_code == 0, result.output
    assert "1 species x 6, 2 generations, tournament" in result.output
    rows = [line.split() for line in result.output.splitlines() if line.split()[:1] in (["0"], ["1"])]
    assert len(rows) == 2 and all(len(cells) == 8 for cells in rows)  # gen, contests, cut, A (4), time
    assert all(int(cells[1]) <= 5 for cells in rows)  # a knockout of 6 plays at most 5 contests


def test_a_one_species_run_plots_and_enters_a_tournament(bracket: Path, tmp_path: Path) -> None:
    assert run("plot", bracket, "-o", tmp_path / "f.png").exit_code == 0
    assert (tmp_path / "f.png").stat().st_size > 0
    result = run("tournament", bracket, "--every", "1", "--seconds", "0.5", "--workers", "1",
                 "--cache", tmp_path / "t.db")
    assert result.exit_code == 0, result.output
    assert "bracket:A0" in result.output and "bracket:A1" in result.output


def test_analyze_refuses_a_one_species_run_in_one_line(bracket: Path) -> None:
    result = run("analyze", bracket)
    assert result.exit_code == 2
    assert result.output.strip() == f"error: RUN: {bracket} has 1 species; the analyses need two or more"
