"""`--task` on `bestiary contest` and `bestiary evolve`, and status/plot labelled by the task."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from bestiary.cli import app

EXAMPLES = Path(__file__).parents[2] / "examples" / "genomes"
WORM, STILL = (str(EXAMPLES / f"{n}.json") for n in ("worm", "still"))
runner = CliRunner(env={"COLUMNS": "200"})


def text(result) -> str:  # type: ignore[no-untyped-def]
    return " ".join((result.output + (result.stderr if result.stderr_bytes is not None else "")).split())


@pytest.mark.parametrize("task, label", [("walk", "distance walked (m)"), ("swim", "distance swum (m)")])
def test_contest_of_a_solo_task_takes_one_genome_and_shows_its_score(task, label):
    one = runner.invoke(app, ["contest", WORM, "--task", task, "--seconds", "0.5"])
    assert one.exit_code == 0, text(one)
    assert label in one.stdout and task in one.stdout and "distance (m)" not in one.stdout
    assert "control credit" not in one.stdout  # the cube's alone
    two = runner.invoke(app, ["contest", WORM, STILL, "--task", task])
    assert two.exit_code == 2 and f"--task {task} takes one genome file, but two were given" in two.stderr
    assert "Traceback" not in text(two)


def test_contest_for_the_cube_keeps_its_columns():
    result = runner.invoke(app, ["contest", WORM, STILL, "--task", "cube", "--seconds", "0.3"])
    assert result.exit_code == 0, text(result)
    assert "distance to the cube (m)" in result.stdout
    assert "reach (m)" in result.stdout and "control credit (m)" in result.stdout  # what the score is made of


def test_an_unknown_task_is_a_one_line_usage_error():
    result = runner.invoke(app, ["contest", WORM, "--task", "fly"])
    assert result.exit_code == 2 and "'fly' is not one of" in text(result) and "Traceback" not in text(result)
    result = runner.invoke(app, ["evolve", "--task", "fly", "--out", "never"])
    assert result.exit_code == 2 and "'fly' is not one of" in text(result)


def test_evolve_walk_defaults_to_solo_one_species_and_status_and_plot_say_walked(tmp_path):
    out = tmp_path / "walk"
    result = runner.invoke(app, ["evolve", "--task", "walk", "--population", "4", "--generations", "2",
                                 "--seconds", "0.5", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, text(result)
    assert "task walk, 1 species x 4, 2 generations, solo" in text(result)
    status = runner.invoke(app, ["status", str(out)])
    assert status.exit_code == 0, text(status)
    assert "task walk" in status.stdout and "best distance walked (m)" in text(status)
    assert "distance to the cube" not in text(status)
    plot = runner.invoke(app, ["plot", str(out), "-o", str(tmp_path / "walk.png")])
    assert plot.exit_code == 0 and (tmp_path / "walk.png").stat().st_size > 0


def test_evolve_swim_with_a_pattern_that_pairs_is_refused_with_the_fix(tmp_path):
    result = runner.invoke(app, ["evolve", "--task", "swim", "--pattern", "all-vs-best", "--out", str(tmp_path / "x")])
    assert result.exit_code == 2
    assert "task: 'swim' takes 1 creature, not 2 (pattern 'all-vs-best' pairs two; use pattern = \"solo\")" in text(result)
    assert not (tmp_path / "x").exists()


def test_plot_axes_are_labelled_by_the_task():
    from bestiary.viz.plot import fitness_figure

    metrics = [{"generation": 0, "best_fitness": [0.4], "best_distance": [0.4]}]
    swim = fitness_figure(metrics, task="swim")
    top, bottom = swim.axes
    assert bottom.get_ylabel() == "best distance swum (m)" and "swum" in top.get_ylabel()
    assert top.get_ylim()[1] != 2.0
    cube = fitness_figure(metrics)
    assert cube.axes[1].get_ylabel() == "best distance to the cube (m)" and cube.axes[0].get_ylim() == (0.0, 2.0)
