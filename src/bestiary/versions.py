"""What a run's results depend on besides its configuration: the physics and the libraries.

A run is a function of its config and seed only within one environment: a different MuJoCo,
numba or numpy, a new Bestiary, or a change to the simulation itself can change every contest.
`run.db` records `environment()` when a run is created, and `resume` refuses to continue under a
different one unless forced (the run is then marked as no longer reproducible).

PHYSICS_VERSION is bumped by whoever changes simulation results (world/, contest.py, brain.py,
develop/: anything that makes a contest of the same two genomes end differently), so that runs
made before the change are not silently continued with different physics.
"""

from __future__ import annotations

from collections.abc import Mapping
from importlib import metadata

PHYSICS_VERSION = 14  # what each version changed: benchmarks/PHYSICS.md, "Physics versions"

_LIBRARIES = ("mujoco", "numba", "numpy")


def environment() -> dict[str, str]:
    """The versions a run's results depend on: physics, bestiary, mujoco, numba, numpy
    (as strings; "unknown" for a library whose installed version cannot be read)."""
    from bestiary import __version__

    versions = {"physics": str(PHYSICS_VERSION), "bestiary": __version__}
    for name in _LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "unknown"
    return versions


def differences(recorded: Mapping[str, str | None], current: Mapping[str, str]) -> list[str]:
    """What changed from `recorded` to `current`, one "name old -> new" per differing entry in
    `current`'s order; an entry missing from `recorded` is "unknown"."""
    return [f"{name} {recorded.get(name) or 'unknown'} -> {value}"
            for name, value in current.items() if recorded.get(name) != value]
