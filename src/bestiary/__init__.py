"""Bestiary: evolve 3D virtual creatures that compete for a cube (Sims 1994), on MuJoCo.

The Python API mirrors the CLI:

    import bestiary
    a = bestiary.load_genome("example:reacher")     # a packaged example, or a file path
    result = bestiary.compete(a, bestiary.load_genome("example:still"))
    run = bestiary.evolve(bestiary.RunConfig(generations=5), out="runs/demo")

(`compete` is `bestiary.contest.contest`: the module `bestiary.contest` holds the contest.)
The task of a trial is `ContestConfig(task=...)`: "cube" (the default), "walk" or "swim", alone
(`bestiary.solo(genome, bestiary.ContestConfig(task="walk"))`); `bestiary.tasks` lists them.
Names are imported on first use, so `import bestiary` stays light (no MuJoCo, no numba).

In a notebook (under IPython), `import bestiary` also registers rich displays
(`bestiary.notebook`): a genome shows its diagram, a contest recorded by `bestiary.replay(a, b)`
its 3D replay, a run its status table and Figure 8; `evolve(..., progress="notebook")` draws a
progress bar and `run.frame()` is Run.metrics as a pandas DataFrame.
"""

from __future__ import annotations

import importlib
import os
import sys

__version__ = "0.1.0"

# MuJoCo picks its OpenGL backend when it is first imported: without a display, render headless.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

_API = {
    "load_genome": ("bestiary.genome.io", "load"),
    "save_genome": ("bestiary.genome.io", "save"),
    "random_genome": ("bestiary.genome.random", "random_genome"),
    "validate": ("bestiary.genome.validate", "validate"),
    "GenomeError": ("bestiary.genome.validate", "GenomeError"),
    "Brain": ("bestiary.brain", "Brain"),
    "ContestConfig": ("bestiary.trial", "ContestConfig"),
    "compete": ("bestiary.contest", "contest"),
    "solo": ("bestiary.contest", "solo"),
    "RunConfig": ("bestiary.evolution.config", "RunConfig"),
    "evolve": ("bestiary.evolution.run", "evolve"),
    "resume": ("bestiary.evolution.run", "resume"),
    "open_run": ("bestiary.evolution.run", "open_run"),
    "NotebookProgress": ("bestiary.evolution.run", "NotebookProgress"),
    "replay": ("bestiary.notebook", "replay"),
    "tournament": ("bestiary.analysis.tournament", "tournament"),
    "analyze": ("bestiary.analysis.arms", "analyze"),
    "evaluate": ("bestiary.batch", "evaluate"),
}
__all__ = sorted(_API)


def __getattr__(name: str) -> object:
    try:
        module, attribute = _API[name]
    except KeyError:
        raise AttributeError(f"module 'bestiary' has no attribute {name!r}") from None
    return getattr(importlib.import_module(module), attribute)


def __dir__() -> list[str]:
    """The API names (imported on first use) as well as what the module already holds."""
    return sorted(set(globals()) | set(_API))


def _register_displays() -> None:
    """Under IPython (a notebook, an IPython shell), register bestiary.notebook's rich displays;
    IPython is not imported when it is not already running, and a failure never stops the import."""
    ipython = sys.modules.get("IPython")
    if ipython is None or getattr(ipython, "get_ipython", lambda: None)() is None:
        return
    try:
        from bestiary import notebook

        notebook.register()
    except Exception:  # a display is a convenience: never a reason for `import bestiary` to fail
        pass


_register_displays()
