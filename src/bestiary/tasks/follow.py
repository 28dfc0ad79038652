"""Following a light: one creature on flat ground and a light that moves along a path this task
chooses; the photosensors' first colour sees the light.

The light (LIGHT, a small sphere that nothing collides with) starts RADIUS metres from the
origin at LIGHT_HEIGHT and circles the origin at LIGHT_SPEED, counter-clockwise seen from above;
the compiled loop moves it step by step (`path`, world.track). Placement: as walking's, the
centre of mass above the origin. Score: the creature's mean speed toward the light, m/s: the
travel of its centre of mass along the direction to the light, summed over the steps
(world.track.TOWARD), over the trial's planned length (`ContestConfig.seconds`: a trial that
ends early because the creature came to rest is not shorter for it). Fitness: that speed (>= 0).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from bestiary.tasks import CREATURES
from bestiary.tasks.base import Measure, ScoreKind, World
from bestiary.tasks.travel import Alone
from bestiary.world import track
from bestiary.world.scene import GROUND

LIGHT = "light"
RADIUS = 2.0  # m from the origin
LIGHT_HEIGHT = 0.3  # m above the ground
LIGHT_SPEED = 0.25  # m/s along its circle


class Follow(Alone):
    """Mean speed toward a moving light."""

    name = "follow"
    creatures = CREATURES["follow"]
    scene = GROUND
    score_kind = ScoreKind("mean speed toward the light", "m/s", lower_is_better=False)
    fitness_label = "fitness (mean speed toward the light, m/s)"
    tracks = track.TOWARD

    def build(self, spec: mujoco.MjSpec) -> None:
        light = spec.worldbody.add_body(name=LIGHT, pos=(RADIUS, 0.0, LIGHT_HEIGHT), mocap=True)
        light.add_geom(name=LIGHT, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(0.08, 0.0, 0.0), contype=0,
                       conaffinity=0, rgba=(1.0, 0.9, 0.3, 1.0))

    def target(self, world: World) -> int:
        return int(world.model.body(LIGHT).id)

    def path(self, config: Any) -> np.ndarray:
        t = np.arange(round(config.seconds / config.timestep) + 1) * config.timestep
        angle = LIGHT_SPEED * t / RADIUS
        return np.column_stack([RADIUS * np.cos(angle), RADIUS * np.sin(angle), np.full_like(t, LIGHT_HEIGHT)])

    def measure(self, world: World) -> Measure:
        # over the whole planned trial: one that ends early (the creatures still) gains nothing by stopping
        speed = float(world.tracked()[0, 1]) / world.seconds if world.seconds > 0 else 0.0
        return Measure((speed,), (speed,), (0.0,))
