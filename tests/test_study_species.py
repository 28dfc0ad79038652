"""studies/species.py: its arithmetic (configurations, the per-configuration means) and one
tiny real call of the script."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

STUDIES = Path(__file__).resolve().parents[1] / "studies"


@pytest.fixture(scope="module")
def species() -> Iterator[ModuleType]:
    """The script as a module (registered while in use: its dataclasses look their module up)."""
    spec = importlib.util.spec_from_file_location("study_species", STUDIES / "species.py")  # it finds benchmarks/_common itself
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop(spec.name, None)


def test_a_configuration_is_species_x_population(species: ModuleType) -> None:
    assert species.parse_config("4x10") == (4, 10)
    assert species.parse_config(" 2x20 ") == (2, 20)
    for bad in ("4", "4x", "x10", "4*10", "4x10x2", "-4x10"):
        with pytest.raises(ValueError, match=re.escape(repr(bad))):
            species.parse_config(bad)


def test_summaries_average_each_configuration_in_order_of_appearance(species: ModuleType) -> None:
    Champion = species.Champion
    field = [Champion("4x10", 0, 0, 1.2, 100.0), Champion("2x20", 0, 0, 0.9, -40.0),
             Champion("4x10", 0, 1, 1.0, 150.0), Champion("2x20", 1, 1, 1.3, 10.0),
             Champion("4x10", 1, 3, 0.5, 50.0)]
    rows = species.summarize(field)
    assert [r.config for r in rows] == ["4x10", "2x20"]
    assert [r.champions for r in rows] == [3, 2]
    assert rows[0].panel == pytest.approx((1.2 + 1.0 + 0.5) / 3)
    assert rows[0].rating == pytest.approx((100 + 150 + 50) / 3)
    assert rows[1].panel == pytest.approx((0.9 + 1.3) / 2)
    assert rows[1].rating == pytest.approx((-40 + 10) / 2)
    assert rows[0].best_panel == pytest.approx((1.2 + 0.5) / 2)  # seed 0's best is 1.2, seed 1's 0.5
    assert rows[0].best_rating == pytest.approx((150 + 50) / 2)  # seed 0's best rating is another's
    assert rows[1].best_panel == pytest.approx((0.9 + 1.3) / 2)
    assert rows[1].best_rating == pytest.approx((-40 + 10) / 2)
    assert species.summarize([]) == []


def test_labels_name_configuration_seed_and_species(species: ModuleType) -> None:
    assert species.label("4x10", 1, 3) == "4x10 seed 1 D"


def run_script(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(STUDIES / "species.py"), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_a_tiny_comparison_judges_every_champion_once_and_averages_them(tmp_path: Path) -> None:
    done = run_script("--configs", "2x3", "3x2", "--seeds", "0", "--generations", "1", "--seconds", "0.5",
                      "--workers", "1", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    champions = [line.split() for line in lines if re.match(r"[23]x[23] seed 0 [A-C] ", line)]
    assert sorted(c[0] + c[3] for c in champions) == ["2x3A", "2x3B", "3x2A", "3x2B", "3x2C"]
    assert "tournament of the 5 last champions: 20 contests" in done.stdout  # C(5, 2) pairs x 2 sides
    header = next(k for k, line in enumerate(lines) if line.startswith("config"))
    table = {line.split()[0]: line.split() for line in lines[header + 1:]}
    for config, count in (("2x3", 2), ("3x2", 3)):
        mine = [c for c in champions if c[0] == config]
        assert int(table[config][1]) == count
        assert float(table[config][2]) == pytest.approx(sum(float(c[4]) for c in mine) / count, abs=1e-3)
        assert float(table[config][3]) == pytest.approx(sum(float(c[5]) for c in mine) / count, abs=1.01)
        assert float(table[config][4]) == pytest.approx(max(float(c[4]) for c in mine), abs=1e-3)  # one seed
        assert float(table[config][5]) == pytest.approx(max(float(c[5]) for c in mine), abs=1)
    again = run_script("--configs", "2x3", "3x2", "--seeds", "0", "--generations", "1", "--seconds", "0.5",
                       "--workers", "1", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert "(0 judging contests played in all" in again.stdout and "(run reused)" in again.stdout


def test_bad_configurations_are_one_line_errors(tmp_path: Path) -> None:
    for args, message in ((["--configs", "4by10"], "--configs: '4by10' is not SPECIESxPOPULATION"),
                          (["--configs", "1x10"], "--configs: every configuration needs at least 2 species"),
                          (["--configs", "2x1"], "population: 1 is outside")):
        done = run_script(*args, cwd=tmp_path)
        assert done.returncode == 2
        error = done.stderr.strip().splitlines()[-1]
        assert message in error, done.stderr
        assert "Traceback" not in done.stderr
