"""Tasks: what a trial asks of its creatures (the contract is `base.Task`).

    tasks.get("walk")          # a Task
    tasks.NAMES                # ("cube", "walk", "swim", "jump", "follow")

cube: the contest for the cube of paper §2 (and its solo against a phantom); walk: distance
walked on flat ground, alone; swim: distance swum in water, alone; jump: height the lowest point
reaches; follow: mean speed toward a light that moves.

This registry is the one list of tasks. Importing it is light (the CLI lists the names, and a
configuration's task is checked, without loading MuJoCo); a task's module is imported when the
task is first asked for.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from bestiary.tasks.base import Task

# name -> (where its class is, how many creatures a trial of it takes: the home of each task's
# `creatures`, here so that a configuration is checked, `problem`, without loading the task's
# module, nor MuJoCo). A new task is one file and one line here.
_TABLE: dict[str, tuple[str, tuple[int, ...]]] = {
    "cube": ("bestiary.tasks.cube:Cube", (1, 2)),
    "walk": ("bestiary.tasks.walk:Walk", (1,)),
    "swim": ("bestiary.tasks.swim:Swim", (1,)),
    "jump": ("bestiary.tasks.jump:Jump", (1,)),
    "follow": ("bestiary.tasks.follow:Follow", (1,)),
}
_REGISTRY = {name: where for name, (where, _) in _TABLE.items()}
CREATURES: dict[str, tuple[int, ...]] = {name: counts for name, (_, counts) in _TABLE.items()}
NAMES: tuple[str, ...] = tuple(_REGISTRY)
DEFAULT = "cube"
_TASKS: dict[str, Task] = {}  # name -> the task, once loaded


def get(name: str) -> Task:
    """The task named `name`; ValueError ("task: ...", naming the allowed names) if there is none."""
    found = _TASKS.get(name) if isinstance(name, str) else None
    if found is None:
        if not isinstance(name, str) or name not in _REGISTRY:
            raise ValueError(f"task: {_unknown(name)}")
        module, _, cls = _REGISTRY[name].partition(":")
        found = _TASKS[name] = getattr(importlib.import_module(module), cls)()
    return found


def problem(name: object, creatures: int | None = None) -> str | None:
    """What is wrong with `name` as a task (of `creatures` creatures, if given), without the
    field's name ("'fly' is not one of cube, walk, swim, jump, follow"), or None."""
    if not isinstance(name, str) or name not in _REGISTRY:
        return _unknown(name)
    if creatures is None:
        return None
    allowed = CREATURES[name] if name in CREATURES else get(name).creatures
    if creatures not in allowed:
        return f"{name!r} takes {' or '.join(map(str, allowed))} creature{'s' if max(allowed) > 1 else ''}, not {creatures}"
    return None


def check_task(task: Task | str) -> None:
    """The task contract, checked on real trials (bestiary.tasks.check): a TaskContractError names
    what `task` (a Task, or a registered task's name) does wrong; every registered task passes."""
    from bestiary.tasks.check import check_task as check

    check(get(task) if isinstance(task, str) else task)


def _unknown(name: object) -> str:
    return f"{name!r} is not one of {', '.join(NAMES)}"


__all__ = ["CREATURES", "DEFAULT", "NAMES", "check_task", "get", "problem"]
