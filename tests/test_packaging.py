"""What an installed Bestiary carries: the example genomes as package data, and its licence
(the wheel built and installed: tests/test_wheel.py)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from bestiary.examples import DESCRIPTIONS
from bestiary.genome.io import example_names, load

ROOT = Path(__file__).resolve().parents[1]
PACKAGED = ROOT / "src" / "bestiary" / "examples" / "genomes"


def test_the_examples_are_package_resources() -> None:
    found = {r.name for r in resources.files("bestiary.examples").joinpath("genomes").iterdir()
             if r.name.endswith(".json")}
    assert found == {p.name for p in PACKAGED.glob("*.json")}
    assert set(example_names()) == {name.removesuffix(".json") for name in found} == set(DESCRIPTIONS)


def test_the_repository_examples_directory_points_at_the_packaged_files() -> None:
    old = ROOT / "examples" / "genomes"
    assert sorted(p.name for p in old.glob("*.json")) == sorted(p.name for p in PACKAGED.glob("*.json"))
    for name in example_names():
        assert load(old / f"{name}.json") == load(f"example:{name}")


def test_the_licence_is_mit() -> None:
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "The Bestiary developers" in text and "2026" in text
    assert 'license = "MIT"' in (ROOT / "pyproject.toml").read_text()



# The wheel itself (what it holds, and a new virtual environment running it): tests/test_wheel.py.
