"""What an installed Bestiary carries: the example genomes as package data, and its licence."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from importlib import resources
from pathlib import Path

import pytest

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


def test_the_wheel_ships_the_examples_and_the_licence(tmp_path: Path) -> None:
    source = tmp_path / "source"  # a copy, so the build leaves nothing in the work tree
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(tmp_path),
                           str(source)], capture_output=True, text=True, timeout=300)
    if done.returncode and "satisfies the requirement setuptools" in done.stderr:
        pytest.skip("the build backend cannot be installed here (no package index)")
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = tmp_path.glob("bestiary-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for example in example_names():
        assert f"bestiary/examples/genomes/{example}.json" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    assert "License-Expression: MIT" in zipfile.ZipFile(wheel).read(metadata).decode()
