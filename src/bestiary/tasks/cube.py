"""The contest for the cube (paper §2): two creatures, or one against a phantom.

Placement: each relaxed creature is wedged into its starting zone (world.arena.placement), the
second turned by 180 degrees; the cube is put back at the origin. Score: a creature's distance,
the shortest distance from any point of its boxes to the cube centre (0 if the centre were
inside a box), minus the control credit: if the creature touches the cube at a point on the far
side of the cube from its own centre of mass (with u the direction from the cube centre to the
contact point and w to the creature's centre of mass, cos = u.w / |u||w| < 0), the distance is
reduced by CONTROL_CREDIT * max(-cos) over those contacts: at most CONTROL_CREDIT = 0.1 m, less
than the cube's half edge, so a touching creature's distance stays positive. Fitness f1 = 1 +
(d2 - d1) / (d1 + d2), f2 = 2 - f1 (1 each if both distances are 0). Solo: against a phantom
opponent that stays where the starting plane meets the ground, fitness = 1 + (PLANE_DISTANCE -
d) / (PLANE_DISTANCE + d), in [0, 2]; 1 for a creature that ends where it would by falling over.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from bestiary.tasks import CREATURES
from bestiary.tasks.base import Measure, ScoreKind, Task, World
from bestiary.world import arena

CONTROL_CREDIT = 0.1  # m, the most a distance is reduced for touching the cube's far side


def fitness(d1: float, d2: float) -> tuple[float, float]:
    """The paper's relative fitness of two distances: each in [0, 2], summing to 2."""
    total = d1 + d2
    if not total > 0:
        return 1.0, 1.0
    f1 = min(2.0, max(0.0, 1.0 + (d2 - d1) / total))
    return f1, 2.0 - f1


def solo_fitness(d: float) -> float:
    """A lone creature's fitness against a phantom opponent at the starting plane's foot."""
    return fitness(d, arena.PLANE_DISTANCE)[0]


def control_credit(contact_points: np.ndarray, centre: np.ndarray, com: np.ndarray) -> float:
    """Distance credit for touching the cube on the far side from the creature's mass, m."""
    if len(contact_points) == 0:
        return 0.0
    u = np.asarray(contact_points, float) - centre
    w = np.asarray(com, float) - centre
    cos = (u @ w) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(w), 1e-12)
    return CONTROL_CREDIT * float(max(0.0, -cos.min()))


def score(world: World) -> tuple[list[float], list[float]]:
    """(reach, control credit) of each creature in the world's current state (after mj_forward)."""
    model, data = world.model, world.data
    centre = data.xpos[world.cube_body].copy()
    cube_geom = int(model.body_geomadr[world.cube_body])
    n = data.ncon
    geoms = data.contact.geom[:n].copy() if n else np.zeros((0, 2), int)
    points = data.contact.pos[:n].copy() if n else np.zeros((0, 3))
    exclude = data.contact.exclude[:n] if n else np.zeros(0, int)
    reach, credit = [], []
    for c in world.creatures:
        b = c.bodies
        reach.append(arena.box_distance(centre, data.xpos[b], data.xmat[b], c.half_size))
        mine = np.isin(model.geom_bodyid[geoms], b) if n else np.zeros((0, 2), bool)
        touching = ((mine[:, 0] & (geoms[:, 1] == cube_geom)) | (mine[:, 1] & (geoms[:, 0] == cube_geom))) & (exclude == 0)
        credit.append(control_credit(points[touching], centre, data.subtree_com[c.root]))
    return reach, credit


class Cube(Task):
    """The contest for the cube, one on one (or solo against the phantom)."""

    name = "cube"
    scene = arena.CUBE_SCENE
    creatures = CREATURES["cube"]
    score_kind = ScoreKind("distance to the cube", "m", lower_is_better=True)
    fitness_label = "relative fitness"
    relative = True

    def place(self, world: World, placement_seed: int | None) -> None:
        m, d = world.model, world.data
        for k, c in enumerate(world.creatures):
            com = d.subtree_com[c.root].copy()
            turn, shift = (0.0, 0.0) if placement_seed is None else arena.jitter(placement_seed, k)
            yaw, offset = arena.placement(world.corners(k), com, k, turn, shift)
            start = c.qpos.start
            d.qpos[start : start + 7] = arena.transform_free(d.qpos[start : start + 7], yaw, offset)
        cube = m.jnt_qposadr[m.body_jntadr[world.cube_body]]
        d.qpos[cube : cube + 7] = m.qpos0[cube : cube + 7]

    def measure(self, world: World) -> Measure:
        reach, credit = score(world)
        dist = tuple(max(r - c, 0.0) for r, c in zip(reach, credit))
        return Measure(dist, tuple(reach), tuple(credit))

    def fitness(self, scores: Sequence[float]) -> tuple[float, float]:
        if len(scores) == 1:
            return solo_fitness(scores[0]), 0.0
        return fitness(scores[0], scores[1])
