"""The `contest` and `export` commands, end to end through the CLI."""

from __future__ import annotations

import enum
import re
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from bestiary import checks
from bestiary.cli import app
from bestiary.commands.common import describe_end
from bestiary.contest import ContestConfig, build_world
from bestiary.genome.io import load

EXAMPLES = Path(__file__).parents[2] / "examples" / "genomes"
REACHER, STILL, WORM = (str(EXAMPLES / f"{n}.json") for n in ("reacher", "still", "worm"))
runner = CliRunner()
narrow = CliRunner(env={"COLUMNS": "40"})  # a pipe (not a terminal) with a narrow COLUMNS


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) for i in range(count)]


def test_contest_prints_both_sides_and_the_reacher_wins():
    result = narrow.invoke(app, ["contest", REACHER, STILL, "--seconds", "5"])
    assert result.exit_code == 0, result.output
    rows: dict[str, str] = {}
    for line in result.stdout.splitlines():  # the first table's rows (the behaviour table follows it)
        if line.count("│") >= 5:
            rows.setdefault(line.split("│")[1].strip(), line)
    assert REACHER in rows["a"] and STILL in rows["b"]  # whole rows: a pipe is not wrapped at COLUMNS
    fitness_a = float(rows["a"].split("│")[3])
    fitness_b = float(rows["b"].split("│")[3])
    assert fitness_a > 1.0 > fitness_b
    assert fitness_a + fitness_b == pytest.approx(2.0, abs=2e-3)
    # The reacher reaches out and stops; the still box never moves: both come to rest early.
    assert re.search(r"^ended: both creatures came to rest, after \d+\.\d\d s simulated \(\d+ steps\)$",
                     result.stdout, re.M), result.stdout
    assert result.stderr == ""  # the table and the end are data: all on standard output


def test_a_contest_that_lasts_its_time_says_time_up():
    result = runner.invoke(app, ["contest", REACHER, WORM, "--seconds", "0.5"])
    assert result.exit_code == 0, result.output
    steps = round(0.5 / ContestConfig().timestep)
    assert f"ended: time up, after {steps * ContestConfig().timestep:.2f} s simulated ({steps} steps)" in result.stdout


class _Ended(enum.Enum):  # the typed values the core's `ended` is to become
    STILL = "still"


def test_every_way_a_contest_ends_has_words_a_person_understands():
    words = {e: describe_end(e) for e in ("still", "time", "disqualified", "not-viable", "cut")}
    assert words == {"still": "both creatures came to rest", "time": "time up",
                     "disqualified": "a creature was disqualified", "not-viable": "a creature is not viable",
                     "cut": "cut (over the cost budget)"}
    assert describe_end("still", solo=True) == "the creature came to rest"
    assert describe_end("time", solo=True) == "time up"
    assert describe_end(_Ended.STILL) == "both creatures came to rest"
    assert describe_end("something-new") == "something-new"  # shown as it is, never a KeyError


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
    two = runner.invoke(app, ["contest", REACHER, STILL, "--solo"])
    assert two.exit_code == 2 and "--solo takes one genome file, but two were given" in two.stderr
    one = runner.invoke(app, ["contest", REACHER])
    assert one.exit_code == 2 and "B: the opponent's genome file is missing (or give --solo" in one.stderr
    solo = runner.invoke(app, ["contest", REACHER, "--solo", "--seconds", "0.5"])
    assert solo.exit_code == 0, solo.output
    assert "solo" in solo.stdout and "ended: time up" in solo.stdout


def test_a_broken_genome_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": 1, "nodes": [{"dimensions": [0.4, 0.2, 9.0]}]}')
    result = runner.invoke(app, ["contest", str(bad), STILL])
    assert result.exit_code == 1
    assert "nodes[0].dimensions" in result.output


def test_out_of_range_seconds_names_the_option():
    result = runner.invoke(app, ["contest", REACHER, STILL, "--seconds", "-1"])
    assert result.exit_code == 2
    problem = checks.bound_of(ContestConfig, "seconds").problem(-1.0)  # "-1.0 is outside ...", the core's words
    assert result.stderr.startswith(f"error: --seconds: {problem} (see bestiary contest --help)")


def test_mp4_has_30_frames_per_second_and_shows_something(tmp_path):
    out = tmp_path / "contest.mp4"
    result = runner.invoke(app, ["contest", REACHER, WORM, "--seconds", "0.5", "--video", str(out)])
    assert result.exit_code == 0, result.output
    reader = imageio.get_reader(str(out), format="FFMPEG")
    assert reader.get_meta_data()["fps"] == 30
    frames = [frame for frame in reader]  # (list() asks the reader its length: inf)
    assert len(frames) == 16  # the start, then one frame per 1/30 s of 0.5 s
    assert np.asarray(frames[0], float).std() > 5.0  # not a blank image: ground, cube and creatures are in view
    assert f"wrote {out} (16 frames, 30 per second)" in result.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["contest.mp4"]  # no partial file left beside it


def test_gif_has_15_frames_per_second_and_stays_small(tmp_path):
    out = tmp_path / "contest.gif"
    result = runner.invoke(app, ["contest", REACHER, WORM, "--seconds", "0.5", "--video", str(out)])
    assert result.exit_code == 0, result.output
    with Image.open(out) as gif:
        assert gif.n_frames == 9  # the start, one frame per 1/15 s of 0.5 s, and the end at 0.5 s
        delays = []
        for k in range(gif.n_frames):
            gif.seek(k)
            delays.append(gif.info["duration"])
    assert set(delays) <= {60, 70} and sum(delays) == 600  # whole hundredths adding up to 9 / 15 s
    first = np.asarray(imageio.mimread(out)[0], float)
    assert first.std() > 5.0  # not a blank image
    # With a camera following the scene, every pixel changed every frame: this GIF was 695 kB
    # (30 frames per second) and 8 s of contest 11.6 MB. A still camera and one palette: ~44 kB.
    assert out.stat().st_size < 120_000


def test_video_rejects_unknown_formats(tmp_path):
    result = runner.invoke(app, ["contest", REACHER, STILL, "--seconds", "0.2", "--video", str(tmp_path / "v.avi")])
    assert result.exit_code == 1
    assert ".avi" in result.output


def test_exported_arena_loads_in_stock_mujoco_with_the_same_model(tmp_path):
    out = tmp_path / "arena.xml"
    result = runner.invoke(app, ["export", REACHER, WORM, "--mjcf", str(out)])
    assert result.exit_code == 0, result.output
    exported = mujoco.MjModel.from_xml_path(str(out))
    built = build_world(load(REACHER), load(WORM), ContestConfig()).model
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


def test_a_contest_prints_what_each_creature_did():
    from bestiary import contest as C
    from bestiary.genome import io

    result = runner.invoke(app, ["contest", "example:legs_many", "example:tree"])
    assert result.exit_code == 0
    played = C.contest(io.load("example:legs_many"), io.load("example:tree"), C.ContestConfig())
    expected = played.behaviour
    rows = [line for line in result.output.splitlines() if line.startswith("│    a ") or line.startswith("│    b ")]
    assert len(rows) == 2
    first_a = rows[0].split("│")[2].strip()
    assert first_a == f"{expected[0].first_touch:.2f}" and rows[1].split("│")[2].strip() == "-"
    assert rows[0].split("│")[-2].strip() == f"{expected[0].cover:.0%}"
    from bestiary.analysis.strategy import strategies

    said = " ".join(result.output.split())
    for k, side in enumerate("ab"):
        named = " + ".join(strategies(expected[k], played.distance[k])) or "no named strategy"
        assert f"{side} did: {named}" in said
