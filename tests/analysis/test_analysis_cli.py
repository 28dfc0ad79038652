"""`bestiary tournament` and `bestiary analyze` end to end, on a real tiny run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bestiary.cli import app

runner = CliRunner(env={"COLUMNS": "200"})


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def output(result) -> str:  # type: ignore[no-untyped-def]
    return " ".join((result.output + (result.stderr if result.stderr_bytes is not None else "")).split())


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("analyze") / "tiny"
    result = run("evolve", "--population", "4", "--generations", "3", "--seconds", "0.5", "--species", "2",
                 "--workers", "1", "--seed", "2", "--out", out)
    assert result.exit_code == 0, output(result)
    return out


def test_analyze_draws_five_figures_and_a_second_call_plays_nothing(tiny_run: Path) -> None:
    first = run("analyze", tiny_run, "--workers", "1")
    assert first.exit_code == 0, output(first)
    for name in ("ciao", "master", "dominance", "panel", "strategies"):
        assert (tiny_run / "analysis" / f"{name}.png").stat().st_size > 1000
    data = json.loads((tiny_run / "analysis" / "analysis.json").read_text())
    assert [[p["generation"] for p in line] for line in data["strategies"]] == [[0, 1, 2], [0, 1, 2]]
    assert all(p["contests"] > 0 for line in data["strategies"] for p in line)  # the run's own contests
    assert "A did" in first.stdout and "B did" in first.stdout
    for change in data["lead_changes"]:
        assert change["says"] in output(first)
    tested = [(a["generation"], a["species"]) for a in data["adaptivity"]]
    assert sorted(tested) == [(g, s) for g in (0, 1, 2) for s in (0, 1)]
    assert all(a["home"] == 4 and a["moved"] == 8 for a in data["adaptivity"])  # 2 opponents, 2 sides, 2 shifts
    assert "adaptive champions" in first.stdout
    assert data["ciao"]["generations"] == [0, 1, 2] and len(data["ciao"]["fitness"]) == 3
    assert data["dominance"][0]["level"] == 1 and data["dominance"][0]["generation"] == 0
    assert "dominance tournament" in first.stdout and "champions by generation" in first.stdout
    assert " 0 contests played" not in first.stderr
    second = run("analyze", tiny_run, "--workers", "1")
    assert second.exit_code == 0, output(second)
    assert "up to date:" in second.stderr and " 0 contests played" in second.stderr
    assert second.stdout == first.stdout


def test_tournament_of_a_run_and_an_example(tiny_run: Path, tmp_path: Path) -> None:
    image = tmp_path / "t.png"
    result = run("tournament", tiny_run, "example:still", "--seconds", "0.5", "--workers", "1", "-o", image)
    assert result.exit_code == 0, output(result)
    rows = [line.split("│") for line in result.stdout.splitlines() if line.count("│") == 9]
    labels = sorted(r[2].strip() for r in rows)
    assert labels == ["example:still", "tiny:A2", "tiny:B2"]
    assert [r[1].strip() for r in rows] == ["1", "2", "3"]
    assert image.stat().st_size > 1000 and (tmp_path / "tournament.db").is_file()
    assert "6 contests, 6 played" in result.stderr


@pytest.mark.parametrize("args, message", [
    (["analyze", "RUN", "--every", "0"], "error: --every: 0 is outside [1, 100000]"),
    (["analyze", "RUN", "--species", "0", "5"], "error: --species: 5 is outside [0, 1]"),
    (["analyze", "RUN", "--seconds", "0"], "error: --seconds: 0.0 is outside (0, 600]"),
    (["tournament", "example:worm"], "error: SOURCES: a tournament needs at least 2 creatures, got 1"),
    (["tournament", "example:worm", "example:still", "--jitters", "-1"], "error: --jitters: -1 is outside [0, 100]"),
])
def test_bad_input_is_one_line(tiny_run: Path, args: list[str], message: str) -> None:
    result = run(*[tiny_run if a == "RUN" else a for a in args])
    assert result.exit_code == 2, output(result)
    assert result.stderr.startswith(message) and len(result.stderr.strip().splitlines()) == 1


def test_tournament_montage_tiles_the_contests_among_the_best_rated(tmp_path: Path) -> None:
    import imageio.v2 as imageio
    import numpy as np

    video = tmp_path / "top.mp4"
    result = run("tournament", "example:reacher", "example:still", "example:worm", "example:legs_mirrored",
                 "--seconds", "0.3", "--workers", "1", "-o", tmp_path / "t.png", "--montage", video,
                 "--montage-top", "3")
    assert result.exit_code == 0, output(result)
    reader = imageio.get_reader(video)
    frame = np.asarray(reader.get_data(reader.count_frames() - 1))
    assert frame.shape[:2] == (480, 640)  # 3 contests among the top 3: 2 x 2 tiles of 320 x 240
    tiles = [frame[r:r + 240, c:c + 320] for r in (0, 240) for c in (0, 320)]
    assert all(t.std() > 5 for t in tiles[:3])  # three drawn
    assert tiles[3].max() <= 8  # the fourth empty: black, but for the codec's bleeding at its edge
    bad = run("tournament", "example:reacher", "example:still", "-o", tmp_path / "t.png", "--montage", tmp_path / "x.avi")
    assert bad.exit_code == 2 and "--montage" in output(bad)
