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

PHYSICS_VERSION = 13  # 3: stiffer world contacts (benchmarks/PHYSICS.md, section 5), pyramidal cones, solver tolerance 1e-6; 4: held interpenetration guard; 5: the energy balance credits a joint whose velocity flips at the step's mean velocity (section 2), tolerance 2 J/kg; 6: every force credited at the step's mean velocity (no slack); 7: the integrator's own energy error taken back every step (world.drift); 8: a 4 ms timestep; 9: held interpenetration by part (the same part deep at two slow checks); 10: relaxation's passive guard credits the honest forces' work (a start pose pressing on soft constraints), tolerance 0.1 J/kg; 11: MuJoCo 4.1 (its faster stepping; the same model, results differ from the last digits on); 12: dense constraint Jacobians up to 128 DOFs (build.DENSE_MAX_DOFS; MuJoCo's own rule switched at 60); 13: a part whose every edge would be under the smallest part size is not grown, nor anything below it (develop.body; they were clamped up to centimetre cubes)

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
