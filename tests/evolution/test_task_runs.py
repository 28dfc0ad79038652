"""Runs of a task other than the cube (issue 9): the config's task, solo evaluation, run.db."""

from __future__ import annotations

import sqlite3

import pytest

from bestiary.compute import SerialEvaluator
from bestiary.contest import ContestConfig
from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.run import evolve, open_run

SOLO_WALK = dict(task="walk", pattern="solo", species=1, population=4, generations=2,
                 contest=ContestConfig(seconds=0.6), initial_rounds=1)


@pytest.mark.parametrize("fields, message", [
    ({"task": "fly"}, "task: 'fly' is not one of cube, walk, swim, jump, follow"),
    ({"task": "walk"}, "task: 'walk' takes 1 creature, not 2 (pattern 'all-vs-best' pairs two; use pattern = \"solo\")"),
    ({"task": "swim", "pattern": "solo"}, "pattern: 'solo' needs species = 1, not 2"),
    ({"task": 3}, "task: 3 is not one of cube, walk, swim, jump, follow"),
])
def test_a_bad_task_is_a_config_error_naming_it(fields, message):
    with pytest.raises(ConfigError) as e:
        RunConfig(**fields)
    assert any(err.startswith(message) for err in e.value.errors), e.value.errors


def test_the_task_is_a_top_level_toml_key_and_reaches_every_contest():
    config = RunConfig(**SOLO_WALK)
    text = config_io.dumps(config)
    assert 'task = "walk"' in text and "[contest]" in text
    assert "task" not in config_io.to_dict(config)["contest"]
    assert config_io.loads(text) == config
    assert config.contest_config.task == "walk"
    assert RunConfig().contest_config.task == "cube"
    with pytest.raises(ConfigError, match=r"contest\.task"):  # set at the top level only
        config_io.from_dict({"contest": {"task": "walk"}})


def test_a_walking_run_evaluates_each_individual_alone_and_keeps_the_longest_walk(tmp_path):
    run = evolve(RunConfig(**SOLO_WALK), tmp_path / "walk", evaluator=SerialEvaluator())
    assert open_run(run.path).config.task == "walk"
    for g, m in enumerate(run.metrics):
        contests = run.contests(g)
        individuals = run.individuals(g)
        viable = [i for i in individuals if i["viable"]]
        assert m["contests"] == len(contests) == len(viable)
        assert all(c["species_b"] is None and c["index_b"] is None and c["counts_b"] == 0 for c in contests)
        assert sorted(c["index_a"] for c in contests) == sorted(i["idx"] for i in viable)
        for c in contests:  # fitness is the distance walked
            assert c["fitness_a"] == (c["distance_a"] or 0.0)
        walked = [c["distance_a"] for c in contests if c["distance_a"] is not None and not c["cut"]]
        assert m["best_distance"] == [max(walked)]  # the longest, not the shortest
    with sqlite3.connect(run.path / "run.db") as db:
        (config,) = db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()
    assert 'task = "walk"' in config
