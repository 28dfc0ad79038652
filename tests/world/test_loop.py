"""The loop's compiled code and its cache (world.loop's docstring), the literal constants of
world.sensors, and the guard bit mask of a loop result."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher

import bestiary.world
from bestiary.genome import model
from bestiary.world import guards, loop, sensors
from bestiary.world.loop import REST, STILL, WARNED, Ticker


def _world_modules():
    return [importlib.import_module(f"bestiary.world.{m.name}") for m in pkgutil.iter_modules(bestiary.world.__path__)]


def _dispatchers(module):
    """The numba functions a module defines (not those it imports)."""
    return [v for v in vars(module).values() if isinstance(v, CPUDispatcher) and v.py_func.__module__ == module.__name__]


def test_only_the_entries_are_cached_and_their_tag_covers_every_compiled_world_module():
    entries = {loop._advance, loop._energy}
    compiled = [m for m in _world_modules() if _dispatchers(m)]
    assert {m.__name__ for m in compiled} >= {"bestiary.world.sensors", "bestiary.world.guard_checks"}
    for module in compiled:
        if module is not loop:
            assert module in loop.COMPILED_MODULES, f"{module.__name__}: compiled, but not in loop.COMPILED_MODULES"
        for d in _dispatchers(module):
            if d not in entries:
                assert isinstance(d._cache, NullCache), f"{module.__name__}.{d.__name__}: cached outside the entries"
    tag = loop.source_tag(loop.COMPILED_MODULES)
    for entry in entries:
        assert isinstance(entry._cache, type(loop._advance._cache)) and not isinstance(entry._cache, NullCache)
        assert [c.cell_contents for c in entry.py_func.__closure__] == [tag]  # numba's cache key includes it


def test_the_tag_changes_when_a_module_source_changes(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "tag_a.py").write_text("A = 1\n")
    (tmp_path / "tag_b.py").write_text("B = 2\n")
    a, b = importlib.import_module("tag_a"), importlib.import_module("tag_b")
    try:
        before = loop.source_tag((a, b))
        assert loop.source_tag((a, b)) == before
        (tmp_path / "tag_b.py").write_text("B = 3\n")
        assert loop.source_tag((a, importlib.reload(b))) != before
    finally:
        sys.modules.pop("tag_a", None)
        sys.modules.pop("tag_b", None)


_WARM = """
import mujoco
from bestiary.contest import World, ContestConfig
from bestiary.develop import develop
from bestiary.genome.model import Genome, Node
from bestiary.world import energy, guard_checks, loop, momentum, sensors
world = World.of((develop(Genome(nodes=(Node(dimensions=(0.4, 0.3, 0.2)),))),), ContestConfig())
mujoco.mj_forward(world.model, world.data)
world.ticker.start()
world.ticker.advance(loop.ACTIVE, 0, 30)
world.ticker.energies()
helpers = [guard_checks.check, sensors.sense, momentum.conserve, energy.work, energy.energy]
print(sum(len(h.signatures) for h in helpers), sum(loop._advance.stats.cache_hits.values()),
      sum(loop._energy.stats.cache_hits.values()), sum(loop._advance.stats.cache_misses.values()))
"""


def test_a_warm_cache_compiles_nothing_but_loads_the_entries():
    subprocess.run([sys.executable, "-c", _WARM], capture_output=True, check=True)  # warms the cache if cold
    out = subprocess.run([sys.executable, "-c", _WARM], capture_output=True, text=True, check=True).stdout.split()
    compiled, hits_advance, hits_energy, misses = map(int, out)
    assert compiled == 0
    assert hits_advance == hits_energy == 1 and misses == 0


def test_a_literal_that_differs_from_genome_model_is_an_import_error(monkeypatch):
    sensors.check_literals()  # as imported: they agree
    monkeypatch.setattr(sensors, "SENSORS_PER_PART", 16)
    with pytest.raises(ImportError, match=r"world\.sensors\.SENSORS_PER_PART is 16 but .*model\.SENSORS_PER_PART is 15"):
        sensors.check_literals()
    monkeypatch.undo()
    monkeypatch.setattr(model, "PHOTO_SENSOR_0", 10)
    with pytest.raises(ImportError, match=r"PHOTO_SENSOR_0 is 9 but bestiary\.genome\.model\.PHOTO_SENSOR_0 is 10"):
        sensors.check_literals()


def test_the_literal_check_survives_python_dash_o():
    script = "from bestiary.world import sensors\nsensors.CONTACT_SENSOR_0 = 4\nsensors.check_literals()\n"
    run = subprocess.run([sys.executable, "-O", "-c", script], capture_output=True, text=True)
    assert run.returncode != 0
    assert "ImportError: bestiary.world.sensors.CONTACT_SENSOR_0 is 4 but" in run.stderr


def test_all_bits_holds_every_guard_bit_of_both_creatures_and_no_flag():
    bits = [guards.NON_FINITE, guards.TOO_FAST, guards.TOO_SPINNING, guards.TOO_ENERGETIC, guards.ENERGY_LEAK,
            guards.PASSIVE_LEAK]  # fmt: skip
    for c in (0, 1):
        for bit in bits:
            result = bit << (guards.BITS_PER_CREATURE * c)
            assert result & guards.ALL_BITS == result
            assert Ticker.bits(result, c) == bit and Ticker.bits(result, 1 - c) == 0
    for flag in (REST, STILL, WARNED):
        assert flag & guards.ALL_BITS == 0
        assert Ticker.bits(flag, 0) == Ticker.bits(flag, 1) == 0
    assert len({REST, STILL, WARNED}) == 3
