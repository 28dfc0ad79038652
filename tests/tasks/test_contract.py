"""tasks.check_task: every registered task keeps the contract, and a task that breaks it is told
which part (a score that is not finite, a creature placed under the ground, a trial that does not
repeat, a target that is a creature's own body)."""

from __future__ import annotations

import itertools
import math

import pytest

from bestiary import tasks
from bestiary.tasks.check import TaskContractError
from bestiary.tasks.walk import Walk


@pytest.mark.parametrize("name", tasks.NAMES)
def test_every_registered_task_keeps_the_contract(name: str) -> None:
    tasks.check_task(name)


class _NaNScore(Walk):
    def measure(self, world):  # type: ignore[no-untyped-def]
        measured = super().measure(world)
        return type(measured)((math.nan,), measured.reach, measured.control)


class _Sunk(Walk):
    def place(self, world, placement_seed):  # type: ignore[no-untyped-def]
        super().place(world, placement_seed)
        c = world.creatures[0]
        world.data.qpos[c.qpos.start + 2] -= 0.2


_noise = itertools.count()


class _Forgetful(Walk):
    def measure(self, world):  # type: ignore[no-untyped-def]
        measured = super().measure(world)
        return type(measured)((measured.score[0] + 1e-9 * next(_noise),), measured.reach, measured.control)


class _OwnTarget(Walk):
    def target(self, world):  # type: ignore[no-untyped-def]
        return int(world.creatures[0].root)


@pytest.mark.parametrize("broken, message", [
    (_NaNScore, "the score is not finite"),
    (_Sunk, "placement puts a creature 0.2"),
    (_Forgetful, "the same trial twice gave different results"),
    (_OwnTarget, "is neither -1 nor a body of the task's own"),
])
def test_a_task_that_breaks_the_contract_is_told_which_part(broken: type, message: str,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    task = broken()
    task.name = "broken"
    monkeypatch.setitem(tasks._REGISTRY, "broken", "bestiary.tasks.walk:Walk")  # never imported: it is kept below
    monkeypatch.setitem(tasks._TASKS, "broken", task)
    monkeypatch.setitem(tasks.CREATURES, "broken", (1,))
    with pytest.raises(TaskContractError, match=message):
        tasks.check_task(task)
