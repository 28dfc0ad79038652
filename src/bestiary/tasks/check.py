"""The task contract as a test any task runs (`check_task`), after Gymnasium's `env_checker`.

For a registered task, in each of its creature counts, with packaged example creatures: the
declared members have the right kinds; the world builds and compiles with the task's own bodies;
the target is -1 or a body that is no creature's; placement puts every creature at rest, finite,
not below a ground the scene has and clear of the other creature; a short trial ends with a
finite score and a fitness of the declared kind (>= 0; in [0, 2] and summing to 2 for a relative
task of two); and the same trial twice gives the same result, bit for bit.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from bestiary.tasks.base import ScoreKind, Task
from bestiary.world.scene import Scene

if TYPE_CHECKING:
    from bestiary.contest import ContestResult, World

EXAMPLES = ("legs_many", "worm")  # the creatures the trials are run with
SECONDS = 1.0  # of each trial
BELOW = 1e-3  # m: how far below the ground a placed corner may be (numerical slack)


class TaskContractError(ValueError):
    """A task that breaks its contract: the message says which part."""


def check_task(task: Task) -> None:
    """TaskContractError naming the first broken part of `task`'s contract (module docstring);
    the task must be registered (`bestiary.tasks.get(task.name)` is it)."""
    from bestiary import tasks

    where = f"task {getattr(task, 'name', task)!r}"
    _members(task, where)
    if tasks.get(task.name) is not task:
        raise TaskContractError(f"{where}: not the task bestiary.tasks.get({task.name!r}) gives")
    for count in task.creatures:
        _trials(task, count, f"{where} with {count} creature{'s' if count > 1 else ''}")


def _members(task: Task, where: str) -> None:
    if not isinstance(getattr(task, "name", None), str) or not task.name:
        raise TaskContractError(f"{where}: name must be a non-empty string")
    if not isinstance(getattr(task, "scene", None), Scene):
        raise TaskContractError(f"{where}: scene must be a world.scene.Scene")
    counts = getattr(task, "creatures", None)
    if not isinstance(counts, tuple) or not counts or any(c not in (1, 2) for c in counts):
        raise TaskContractError(f"{where}: creatures must be a non-empty tuple of 1 and/or 2, not {counts!r}")
    if not isinstance(getattr(task, "score_kind", None), ScoreKind):
        raise TaskContractError(f"{where}: score_kind must be a ScoreKind")
    if not isinstance(getattr(task, "fitness_label", None), str):
        raise TaskContractError(f"{where}: fitness_label must be a string")


def _trials(task: Task, count: int, where: str) -> None:
    from bestiary import contest as C
    from bestiary.genome import io

    genomes = [io.load(f"example:{name}") for name in EXAMPLES[:count]]
    config = C.ContestConfig(task=task.name, seconds=SECONDS)
    try:
        world = C.build_world(genomes[0], genomes[1] if count > 1 else None, config, visual=False)
    except Exception as e:  # the task's build or placement failing
        raise TaskContractError(f"{where}: the world does not build ({type(e).__name__}: {e})") from None
    _target(world, where)
    _placement(task, world, where)
    first = C.run_contest(genomes[0], genomes[1] if count > 1 else None, config)
    _scored(task, first, count, where)
    again = C.run_contest(genomes[0], genomes[1] if count > 1 else None, config)
    if again != first:
        raise TaskContractError(f"{where}: the same trial twice gave different results ({first} / {again})")


def _target(world: World, where: str) -> None:
    target = world.target_body
    owned = {int(b) for c in world.creatures for b in c.bodies}
    if target != -1 and not (0 < target < world.model.nbody and target not in owned):
        raise TaskContractError(f"{where}: target {target} is neither -1 nor a body of the task's own")


def _placement(task: Task, world: World, where: str) -> None:
    d = world.data
    if not (np.isfinite(d.qpos).all() and not d.qvel.any()):
        raise TaskContractError(f"{where}: placement leaves a creature moving or not finite")
    lowest = [float(world.corners(k)[..., 2].min()) for k in range(len(world.creatures))]
    if task.scene.ground and min(lowest) < -BELOW:
        raise TaskContractError(f"{where}: placement puts a creature {-min(lowest):.3f} m below the ground")
    if len(world.creatures) == 2:
        boxes = [world.corners(k).reshape(-1, 3) for k in (0, 1)]
        apart = (boxes[0].max(0) < boxes[1].min(0)) | (boxes[1].max(0) < boxes[0].min(0))
        if not apart.any():
            raise TaskContractError(f"{where}: placement overlaps the two creatures")


def _scored(task: Task, result: ContestResult, count: int, where: str) -> None:
    if any(result.disqualified[:count]):
        raise TaskContractError(f"{where}: an example creature was disqualified ({result.disqualified})")
    scores = result.distance[:count]
    if not all(math.isfinite(s) for s in scores):
        raise TaskContractError(f"{where}: the score is not finite ({scores})")
    fitness = result.fitness[:count]
    if not all(math.isfinite(f) and f >= 0 for f in fitness):
        raise TaskContractError(f"{where}: fitness must be finite and >= 0 ({fitness})")
    if task.relative and count == 2 and not (abs(sum(fitness) - 2.0) < 1e-9 and max(fitness) <= 2.0):
        raise TaskContractError(f"{where}: a relative fitness of two must lie in [0, 2] and sum to 2 ({fitness})")
