"""The top-level Python API names what the CLI does."""

from pathlib import Path

import pytest

import bestiary

EXAMPLES = Path(__file__).parents[1] / "examples" / "genomes"


def test_every_api_name_resolves():
    for name in bestiary.__all__:
        assert callable(getattr(bestiary, name)), name


def test_unknown_names_are_attribute_errors():
    with pytest.raises(AttributeError, match="no_such_thing"):
        bestiary.no_such_thing  # noqa: B018 (the attribute access is what is tested)


def test_dir_lists_the_api_and_the_module_globals():
    names = dir(bestiary)
    assert set(bestiary.__all__) <= set(names)
    assert "__version__" in names and "__getattr__" in names
    assert names == sorted(names)


def test_examples_load_by_name():
    assert bestiary.load_genome("example:reacher") == bestiary.load_genome(EXAMPLES / "reacher.json")
    with pytest.raises(bestiary.GenomeError) as raised:
        bestiary.load_genome("example:reachr")
    message = str(raised.value)
    assert "example:reachr: no such example" in message and "example:reacher" in message


def test_contest_through_the_api():
    reacher = bestiary.load_genome(EXAMPLES / "reacher.json")
    still = bestiary.load_genome(EXAMPLES / "still.json")
    result = bestiary.compete(reacher, still, bestiary.ContestConfig(seconds=3.0))
    assert result.fitness[0] > result.fitness[1]
