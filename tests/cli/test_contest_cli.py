"""The `contest` and `export` commands, end to end through the CLI."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.contest import ContestConfig, build_arena
from bestiary.genome.io import load

EXAMPLES = Path(__file__).parents[2] / "examples" / "genomes"
REACHER, STILL, WORM = (str(EXAMPLES / f"{n}.json") for n in ("reacher", "still", "worm"))
runner = CliRunner()


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) for i in range(count)]


def test_contest_prints_both_sides_and_the_reacher_wins():
    result = runner.invoke(app, ["contest", REACHER, STILL, "--seconds", "3"])
    assert result.exit_code == 0, result.output
    rows = {line.split("│")[1].strip(): line for line in result.output.splitlines() if line.count("│") >= 5}
    fitness_a = float(rows["a"].split("│")[3])
    fitness_b = float(rows["b"].split("│")[3])
    assert fitness_a > 1.0 > fitness_b
    assert fitness_a + fitness_b == pytest.approx(2.0, abs=2e-3)
    assert "ended:" in result.output


def _fitness_a(output: str) -> float:
    row = next(line for line in output.splitlines() if line.count("│") >= 5 and line.split("│")[1].strip() == "a")
    return float(row.split("│")[3])


def test_seed_jitters_the_start_reproducibly():
    runs = {seed: runner.invoke(app, ["contest", REACHER, WORM, "--seconds", "1", *seed]) for seed in ((), ("--seed", "1"))}
    again = runner.invoke(app, ["contest", REACHER, WORM, "--seconds", "1", "--seed", "1"])
    assert all(r.exit_code == 0 for r in (*runs.values(), again))
    assert _fitness_a(runs[("--seed", "1")].output) == _fitness_a(again.output)
    assert _fitness_a(runs[()].output) != _fitness_a(runs[("--seed", "1")].output)
    assert runner.invoke(app, ["contest", REACHER, WORM, "--seed", "-3"]).exit_code != 0


def test_solo_needs_exactly_one_genome():
    assert runner.invoke(app, ["contest", REACHER, STILL, "--solo"]).exit_code != 0
    assert runner.invoke(app, ["contest", REACHER]).exit_code != 0
    solo = runner.invoke(app, ["contest", REACHER, "--solo", "--seconds", "0.5"])
    assert solo.exit_code == 0, solo.output
    assert "solo" in solo.output


def test_a_broken_genome_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": 1, "nodes": [{"dimensions": [0.4, 0.2, 9.0]}]}')
    result = runner.invoke(app, ["contest", str(bad), STILL])
    assert result.exit_code == 1
    assert "nodes[0].dimensions" in result.output


def test_out_of_range_seconds_names_the_option():
    result = runner.invoke(app, ["contest", REACHER, STILL, "--seconds", "-1"])
    assert result.exit_code != 0
    assert "seconds" in result.output


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_video_has_30_frames_per_second_and_shows_something(tmp_path, suffix):
    out = tmp_path / f"contest{suffix}"
    result = runner.invoke(app, ["contest", REACHER, WORM, "--seconds", "0.5", "--video", str(out)])
    assert result.exit_code == 0, result.output
    frames = imageio.mimread(out) if suffix == ".gif" else [f for f in imageio.get_reader(str(out), format="FFMPEG")]
    assert len(frames) == 16  # the start, then one frame per 1/30 s of 0.5 s
    first = np.asarray(frames[0], float)
    assert first.std() > 5.0  # not a blank image: ground, cube and creatures are in view


def test_video_rejects_unknown_formats(tmp_path):
    result = runner.invoke(app, ["contest", REACHER, STILL, "--seconds", "0.2", "--video", str(tmp_path / "v.avi")])
    assert result.exit_code == 1
    assert ".avi" in result.output


def test_exported_arena_loads_in_stock_mujoco_with_the_same_model(tmp_path):
    out = tmp_path / "arena.xml"
    result = runner.invoke(app, ["export", REACHER, WORM, "--mjcf", str(out)])
    assert result.exit_code == 0, result.output
    exported = mujoco.MjModel.from_xml_path(str(out))
    built = build_arena(load(REACHER), load(WORM), ContestConfig()).model
    for obj, count in ((mujoco.mjtObj.mjOBJ_BODY, "nbody"), (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
                       (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu")):
        assert _names(exported, obj, getattr(exported, count)) == _names(built, obj, getattr(built, count))
    np.testing.assert_allclose(exported.actuator_gear[:, 0], built.actuator_gear[:, 0])
    data = mujoco.MjData(exported)
    mujoco.mj_resetDataKeyframe(exported, data, exported.key("start").id)
    for _ in range(200):
        mujoco.mj_step(exported, data)
    assert np.isfinite(data.qpos).all()


def test_exported_creature_has_its_parts_joints_and_motors(tmp_path):
    out = tmp_path / "worm.xml"
    assert runner.invoke(app, ["export", WORM, "--mjcf", str(out)]).exit_code == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    worm = load(WORM)
    from bestiary.develop import develop

    body = develop(worm).body
    assert model.nbody == 1 + len(body.parts)  # the world body, then one per part
    assert model.nu == body.dofs
    assert model.njnt == 1 + body.dofs  # the free root joint, then one hinge per DOF
