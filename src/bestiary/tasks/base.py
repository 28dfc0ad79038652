"""The task contract: what a trial asks of its creatures, in the spirit of Gymnasium's `Env`.

A trial (bestiary.contest) has generic phases that know no task: development, viability,
relaxation, the compiled loop with its guards and its early stop after a second without
movement. A `Task` supplies the rest:

- `scene`: the world's ground, gravity and medium (density, viscosity: world.scene.Scene), and
  `build(spec)`: the task's own bodies, added to the world before the creatures (the cube task's
  cube). Preparation (repel, relaxation) runs in that world too, so preparations are kept per
  task.
- `creatures`: how many creatures a trial takes (the cube: 1 or 2; walk and swim: 1).
- `place(world, placement_seed)`: after preparation, set each creature's free joint (qpos)
  to its start; the trial then zeroes velocities and controls and records each creature's
  centre of mass there (`World.start_com`).
- `target(world)`: the body the photosensors' first colour points at (sensors 9..11): the
  compiled loop's *target*; -1 for none (they read zeros). The second colour is always the
  opponent.
- `tracks` and `path(config)`: what the compiled loop follows each step of a trial for the task
  (world.track: the highest the lowest corner rose, the travel toward the target; read back as
  `World.tracked`), and the positions a moving target (a mocap body of `build`'s) takes step by
  step: the task acts during a step without Python.
- `measure(world)` and `fitness(scores)`: the per-creature score at the end of a trial (in
  `score_kind`'s unit, e.g. "distance to the cube (m)") and its fitness (>= 0, for selection).

Tasks are stateless singletons named by `name`; a trial is asked for one by name
(`ContestConfig.task`, `bestiary.tasks.get`). `bestiary.tasks.check_task(task)` is the contract
test every registered task passes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import mujoco
import numpy as np

from bestiary.world.build import CreatureIndex
from bestiary.world.scene import Scene


class World(Protocol):
    """What a task sees of a trial's world: the protocol of bestiary.contest.World."""

    model: mujoco.MjModel
    data: mujoco.MjData
    creatures: tuple[CreatureIndex, ...]
    target_body: int  # the photosensors' first target (`Task.target`), -1 for none
    start_com: np.ndarray  # (creatures, 3): each centre of mass at the start, after `place`
    seconds: float  # the trial's planned length (ContestConfig.seconds), s: it may end earlier

    def corners(self, k: int) -> np.ndarray:
        """(n_parts, 8, 3) world corners of creature k's boxes, from the current kinematics."""
        ...

    def tracked(self) -> np.ndarray:
        """(creatures, 2): what the trial tracked for the task (`Task.tracks`, world.track)."""
        ...


@dataclass(frozen=True)
class ScoreKind:
    """What a task's score is: label and unit (for tables and plots), and which way is better."""

    label: str  # e.g. "distance to the cube"
    unit: str  # e.g. "m"
    lower_is_better: bool

    @property
    def title(self) -> str:
        """"label (unit)", e.g. "distance walked (m)"."""
        return f"{self.label} ({self.unit})"

    def best(self, scores: Sequence[float]) -> float | None:
        """The best of `scores` (None if there are none)."""
        if not scores:
            return None
        return min(scores) if self.lower_is_better else max(scores)


@dataclass(frozen=True)
class Measure:
    """A trial's end, per creature: score (ContestResult.distance), reach (the cube task's plain
    shortest distance; the score itself elsewhere) and control (the cube's control credit, m;
    0 elsewhere)."""

    score: tuple[float, ...]
    reach: tuple[float, ...]
    control: tuple[float, ...]


class Task(ABC):
    """A kind of trial (module docstring)."""

    name: ClassVar[str]
    scene: ClassVar[Scene]
    creatures: ClassVar[tuple[int, ...]]  # the creature counts a trial may have
    score_kind: ClassVar[ScoreKind]
    fitness_label: ClassVar[str]  # what the fitness is, for plots: "relative fitness", ...
    relative: ClassVar[bool] = False  # fitness relative to an opponent: in [0, 2], a tie at 1
    tracks: ClassVar[int] = 0  # world.track's flags: what the loop follows each step for the task
    movable_target: ClassVar[bool] = False  # its target is free and may start elsewhere (ContestConfig.target_shift)

    @abstractmethod
    def place(self, world: World, placement_seed: int | None) -> None:
        """Set each prepared creature's free joint in `world.data.qpos` to its start (the
        kinematics are current on entry); a seed perturbs the start (scene.jitter)."""

    def build(self, spec: mujoco.MjSpec) -> None:  # noqa: B027  (optional: most tasks add nothing)
        """Add the task's own bodies to the world (before the creatures); none by default."""

    def target(self, world: World) -> int:
        """The photosensors' first target body (a body of `build`'s), or -1 for none (the default)."""
        return -1

    def path(self, config: Any) -> np.ndarray | None:
        """Where the target (a mocap body) is at each physics step of a trial of `config` (a
        ContestConfig), (steps + 1, 3) m; None (the default) for a target that stays put."""
        return None

    @abstractmethod
    def measure(self, world: World) -> Measure:
        """The scores at the end of a trial (after mj_forward)."""

    @abstractmethod
    def fitness(self, scores: Sequence[float]) -> tuple[float, float]:
        """Fitness of each creature from its score; (f, 0.0) for one creature."""


def com_travel(world: World, k: int) -> np.ndarray:
    """How far creature k's centre of mass moved since the start: its (dx, dy, dz), m."""
    return np.asarray(world.data.subtree_com[world.creatures[k].root] - world.start_com[k], float)
