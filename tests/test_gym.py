"""The Gymnasium environment (issue 28 item 4, bestiary.gym): registered, it passes gymnasium's
checker; its observations are what the creature's brain reads and its actions what the brain
writes, so that driven by the creature's own brain an episode is the trial `solo` runs, bit for
bit (walk, swim, the cube alone, with brain substeps, a placement seed, an early still end and a
disqualification); and a brain fed anything else (one step late) does not score the same."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import bestiary  # noqa: E402
from bestiary import contest  # noqa: E402
from bestiary.contest import ContestConfig, solo  # noqa: E402
from bestiary.gym import DISQUALIFIED_RETURN, ENV_IDS, SIGN, CreatureEnv  # noqa: E402

DATA = Path(__file__).parent / "data"


def episode(env: CreatureEnv, policy=None, lag: bool = False, options=None):
    """Run one episode with the creature's own brain (or `policy`); (return, last info, the
    observations seen, the rewards, flags of the last step). `lag`: the brain reads the
    observation of the step before (a wrong order, which must show)."""
    brain = policy or env.own_brain()
    if hasattr(brain, "reset"):
        brain.reset()
    obs, info = env.reset(options=options)
    seen, rewards, before = [obs], [], obs
    while True:
        action = brain(before if lag else obs)
        before = obs
        obs, reward, terminated, truncated, info = env.step(action)
        assert isinstance(reward, float)
        rewards.append(reward)
        seen.append(obs)
        if terminated or truncated:
            total = 0.0
            for r in rewards:  # a user's sum, in order
                total += r
            return total, info, seen, rewards, (terminated, truncated)


CASES = [
    ("example:legs_mirrored", ContestConfig(task="walk")),  # contact reflexes: reads its sensors
    ("example:worm", ContestConfig(task="swim")),
    ("example:legs_many", ContestConfig(task="cube")),
    ("example:reacher", ContestConfig(task="cube")),  # photosensors; ends "still" early
    # three physics steps per brain update, and a trial that is not a whole number of updates
    ("example:legs_mirrored", ContestConfig(task="walk", timestep=0.002, control_timestep=0.006, seconds=1.0)),
    ("example:reacher", ContestConfig(task="cube", timestep=0.002, control_timestep=0.004, placement_seed=3)),
    (str(DATA / "pumper.json"), ContestConfig(task="swim")),  # disqualified by the constraint audit
]


@pytest.mark.parametrize(("genome", "config"), CASES, ids=lambda c: getattr(c, "task", str(c).split("/")[-1]))
def test_the_own_brain_replays_the_trial_bit_for_bit(genome, config):
    g = bestiary.load_genome(genome)
    result = solo(g, config)
    env = CreatureEnv(g, config=config)
    total, info, seen, rewards, (terminated, truncated) = episode(env)
    assert info["steps"] == result.steps
    assert info["ended"] == str(result.ended)
    assert info["disqualified"] == result.disqualified[0]
    if result.ended is contest.Ended.DISQUALIFIED:
        assert terminated and not truncated
        assert total == DISQUALIFIED_RETURN[config.task]
        return
    assert truncated and not terminated
    assert info["score"] == result.distance[0]  # bit for bit
    assert abs(total - SIGN[config.task] * result.distance[0]) <= 1e-9  # the rewards' sum: rounding only
    assert len(rewards) <= env.max_steps


def test_observations_are_what_the_brain_reads_in_a_trial(monkeypatch):
    """The contest's own brain, recorded after every physics step (one brain update each), read
    exactly the environment's observations, in order."""
    g, config = bestiary.load_genome("example:reacher"), ContestConfig(task="cube", seconds=2.0)
    made: list[bestiary.Brain] = []

    class Recorded(bestiary.Brain):
        def __init__(self, wiring):
            super().__init__(wiring)
            made.append(self)

    monkeypatch.setattr(contest, "Brain", Recorded)
    read: list[np.ndarray] = []
    contest.run_contest(g, None, config, on_step=lambda m, d, step: read.append(made[-1].sensors.ravel().copy()))
    monkeypatch.undo()
    _, info, seen, _, _ = episode(CreatureEnv(g, config=config))
    assert len(read) == info["steps"] > 100
    assert np.array_equal(np.array(read), np.array(seen[: len(read)]))
    photo = np.array(read)[:, 9:12]
    assert np.abs(photo).max() > 0.5  # the photosensors see the cube: the comparison has content


def test_a_brain_one_step_late_does_not_replay_the_trial():
    """The equality above is not automatic: feed the brain the previous observation and the
    creature does something else."""
    g, config = bestiary.load_genome("example:reacher"), ContestConfig(task="cube")
    result = solo(g, config)
    _, info, _, _, _ = episode(CreatureEnv(g, config=config), lag=True)
    assert info["score"] != result.distance[0]


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_the_registered_environments_pass_gymnasiums_checker(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(w.message) for w in caught if "gymnasium" in w.filename]
    parts = len(env.unwrapped.phenotype.body.parts)
    assert env.observation_space.shape == (15 * parts,)
    assert env.action_space.shape == (env.unwrapped.phenotype.body.dofs,)
    assert env.unwrapped.task == ENV_IDS[env_id]


def test_make_takes_a_genome_and_the_module_form():
    env = gymnasium.make("bestiary.gym:bestiary/Swim-v0", genome="example:worm",
                         config=ContestConfig(seconds=0.5))
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and info["score"] == 0.0
    assert env.unwrapped.max_steps == 125
    steps = 0
    while True:
        steps += 1
        *_, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    assert steps == 125 and truncated and info["time"] == pytest.approx(0.5)


def test_actions_beyond_the_range_are_clipped_as_the_world_clamps():
    config = ContestConfig(task="walk", seconds=0.2)
    a, b = CreatureEnv("example:legs_many", config=config), CreatureEnv("example:legs_many", config=config)
    rng = np.random.default_rng(1)
    (oa, _), (ob, _) = a.reset(), b.reset()
    moved = False
    for _ in range(a.max_steps):
        u = rng.uniform(-50.0, 50.0, a.action_space.shape)
        oa, ra, *_ = a.step(u)
        ob, rb, *_ = b.step(np.clip(u, -1.0, 1.0))
        assert np.array_equal(oa, ob) and ra == rb
        moved = moved or bool(np.abs(oa.reshape(-1, 15)[:, :3]).max() > 1e-3)  # the joints turned
    assert moved


def test_placement_seeds_from_options_and_random_starts():
    g = bestiary.load_genome("example:legs_many")
    config = ContestConfig(task="walk", seconds=1.0)
    env = CreatureEnv(g, config=config)
    total, info, *_ = episode(env, options={"placement_seed": 7})
    assert info["score"] == solo(g, replace(config, placement_seed=7)).distance[0]
    starts = CreatureEnv(g, config=config, random_start=True)
    poses = []
    for seed in (5, 5, 6):
        starts.reset(seed=seed)
        poses.append(starts.world.data.qpos.copy())  # turned and shifted: walking, the sensors cannot tell
    assert np.array_equal(poses[0], poses[1]) and not np.array_equal(poses[0], poses[2])
    env.reset()
    assert not np.array_equal(poses[0], env.world.data.qpos)  # the paper's exact start


def test_the_cube_return_is_minus_the_distance():
    env = CreatureEnv("example:legs_many", "cube", ContestConfig(seconds=0.5))
    _, info = env.reset()
    assert info["score"] > 0.5  # the distance to the cube at the start, m
    total, info, _, rewards, _ = episode(env)
    assert rewards[0] == pytest.approx(-info["score"], abs=0.5)  # the first reward carries -distance
    assert total == pytest.approx(-info["score"], abs=1e-12)


def test_what_the_environment_refuses():
    with pytest.raises(ValueError, match="cannot enter the walk task: persistent interpenetration"):
        CreatureEnv(str(DATA / "spring-start.json"), "walk")
    with pytest.raises(ValueError, match="task: 'jump' is not one of walk, swim, cube"):
        CreatureEnv(None, "jump")
    with pytest.raises(ValueError, match="max_cost"):
        CreatureEnv(None, "walk", ContestConfig(max_cost=10))
    with pytest.raises(ValueError, match="render_mode"):
        CreatureEnv(None, "walk", render_mode="human")
    env = CreatureEnv("example:worm", "swim", ContestConfig(seconds=0.02))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())
    env.reset()
    for _ in range(env.max_steps):
        env.step(np.zeros(env.action_space.shape))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape))
    assert math.isfinite(env.control_timestep) and env.control_timestep == 0.004


def test_the_sensing_is_cached_under_the_tag_of_its_sources():
    """As the loop's entries (tests/world/test_loop.py): a change to world/sensors.py or
    world/tables.py changes the closure numba keys the cache on, so it is never stale."""
    from bestiary import gym
    from bestiary.world import loop, sensors, tables

    assert [c.cell_contents for c in gym._sense.py_func.__closure__] == [loop.source_tag((sensors, tables))]
    gym.register()  # again: harmless
    assert {i for i in gymnasium.registry if i.startswith("bestiary/")} == set(ENV_IDS)
