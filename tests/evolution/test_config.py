"""RunConfig: TOML round trip and clear errors for every bad value."""

from dataclasses import replace

import pytest

from bestiary.contest import ContestConfig
from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.mutate import MutationConfig
from bestiary.genome.random import RandomSize


def test_defaults_are_a_two_species_all_vs_best_run():
    c = RunConfig()
    assert (c.species, c.pattern, c.survival, c.ratios) == (2, "all-vs-best", 0.2, (0.4, 0.3, 0.3))
    assert c.contest_config.max_cost is None


def test_toml_round_trip_keeps_everything():
    c = RunConfig(species=3, population=12, pattern="k-random", opponents=4, seed=99, workers=2,
                  contest_max_cost=123456, seed_genomes=("/a/b.json", ""),
                  contest=replace(ContestConfig(), seconds=2.5),
                  mutation=MutationConfig(weight=0.9, size=RandomSize(nodes=(1, 2))),
                  random=RandomSize(nodes=(2, 5)))
    text = config_io.dumps(c)
    assert "max_cost" not in text.split("[contest]")[1]  # set by contest_max_cost only
    back = config_io.loads(text)
    assert back == c
    assert back.contest_config.max_cost == 123456


def test_load_resolves_seed_genomes_relative_to_the_file(tmp_path):
    (tmp_path / "run.toml").write_text('seed_genomes = ["g.json"]\npopulation = 8\n')
    c = config_io.load(tmp_path / "run.toml")
    assert c.seed_genomes == (str(tmp_path.resolve() / "g.json"),)
    assert c.population == 8 and c.species == RunConfig().species


@pytest.mark.parametrize("text, message", [
    ("population = 1", "population: 1 is outside [2, 10000]"),
    ("species = 0", "species: 0 is outside [1, 16]"),
    ("generations = 0", "generations: 0 is outside [1, 1000000]"),
    ("survival = 1.0", "survival: 1.0 is outside (0, 1)"),
    ("survival = 0", "survival: 0 is outside (0, 1)"),
    ("straggler_fraction = 0.7", "straggler_fraction: 0.7 is outside [0, 0.5]"),
    ("contest_max_cost = 0", "contest_max_cost: 0 is outside [1, "),
    ("workers = -1", "workers: -1 is outside [0, 1024]"),
    ("opponents = 101", "opponents: 101 is outside [1, 100]"),
    ("asexual = 0.5", "asexual + crossover + graft: 1.1, must be 1"),
    ("graft = -0.1", "graft: -0.1 is outside [0, 1]"),
    ('pattern = "swiss"', "pattern: 'swiss' is not one of all-vs-all, random, k-random, tournament, all-vs-best"),
    ('pattern = "tournament"', "pattern: 'tournament' needs species = 1, not 2"),
    ("population = 2.5", "population: expected an integer, got 2.5"),
    ("seed = true", "seed: expected an integer, got True"),
    ('seed_genomes = ["a", "b", "c"]', "seed_genomes: 3 files for 2 species"),
    ("seed_genomes = 3", "seed_genomes: expected a list of file names, got 3"),
    ("populaton = 5", "populaton: unknown key (did you mean population?)"),
    ("[contest]\nseconds = -1.0", "contest.seconds: -1.0 is outside (0, 600]"),
    ("[contest]\nseconds = 0.0", "contest.seconds: 0.0 is outside (0, 600]"),
    ('pattern = "k-random"\npopulation = 4\nopponents = 99',
     "opponents: 99 is outside [1, 4] (k-random: at most the possible opponents of an individual, "
     "the members of the other species)"),
    ('pattern = "k-random"\nspecies = 3\npopulation = 4\nopponents = 9', "opponents: 9 is outside [1, 8]"),
    ('pattern = "k-random"\nspecies = 1\npopulation = 4\nopponents = 4',
     "opponents: 4 is outside [1, 3] (k-random: at most the possible opponents of an individual, "
     "population - 1, with one species)"),
    ("[contest]\nsecond = 1.0", "contest.second: unknown key (did you mean seconds?)"),
    ("[contest]\nmax_cost = 5", "contest.max_cost: set it as the top-level key contest_max_cost"),
    ('[contest]\nseconds = "long"', "contest.seconds: expected a number, got 'long'"),
    ("[mutation]\nweight = 11.0", "mutation.weight: 11.0 is outside [0, 10]"),
    ("[mutation.size]\nnodes = [0, 3]", "mutation.size.nodes: (0, 3) must satisfy"),
    ("[random]\nnodes = [3, 1]", "random.nodes: (3, 1) must satisfy"),
    ("contest = 3", "contest: expected a table, got 3"),
    ("population = [", "not valid TOML"),
])
def test_bad_values_are_named(text, message):
    with pytest.raises(ConfigError) as e:
        config_io.loads(text)
    assert message in str(e.value)


def test_all_problems_are_reported_together():
    with pytest.raises(ConfigError) as e:
        config_io.loads("population = 1\nspecies = 99\nbogus = 1")
    assert len(e.value.errors) == 3


def test_python_construction_is_checked_too():
    with pytest.raises(ConfigError, match=r"population: 1 is outside \[2, 10000\]"):
        RunConfig(population=1)


def test_a_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        config_io.load(tmp_path / "nope.toml")


@pytest.mark.parametrize("settings", [
    dict(pattern="k-random", species=1, population=4, opponents=3),
    dict(pattern="k-random", species=2, population=4, opponents=4),
    dict(pattern="k-random", species=3, population=4, opponents=8),
    dict(pattern="all-vs-best", species=2, population=2),  # opponents (default 3) means nothing here
    dict(contest=ContestConfig(seconds=1e-3)),
])
def test_the_limits_themselves_are_accepted(settings):
    RunConfig(**settings)


def test_one_bad_number_is_not_reported_twice():
    with pytest.raises(ConfigError) as e:
        RunConfig(pattern="k-random", population=4, opponents=101)
    assert e.value.errors == ["opponents: 101 is outside [1, 100]"]
