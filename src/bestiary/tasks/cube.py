"""The contest for the cube (paper §2): two creatures, or one against a phantom. This task builds
the cube into the world and owns its starting zones.

Geometry (metres, world frame, z up, the cube's centre above the origin):

- The cube: edge CUBE_EDGE = 0.5 m, mass CUBE_MASS = 30 kg (a light wooden crate: about the
  mass of one 0.5 x 0.25 x 0.25 m part, so a creature can shove it), resting on the ground at
  the origin, free to move (`add_cube`, the task's `build`).
- Creature "a" starts on the -x side, creature "b" on the +x side turned by 180 degrees about z,
  so the cube lies in the same direction (+x of its relaxed pose) for both.
- Each starting zone lies behind a plane that meets the ground on the line |x| =
  PLANE_DISTANCE = 1.0 m and slants up and away from the cube at PLANE_ANGLE = 45 degrees:
  creature a's zone is x + z / tan(angle) <= -PLANE_DISTANCE. A creature is wedged into its
  zone (`placement`): its lowest box corner on the ground, its most forward corner (largest
  x + z/tan(angle)) on the plane, and its centre of mass on y = 0. Boxes are convex, so the
  extreme points are corners and placement is exact, without simulation. Taller creatures start
  further back, and a creature that merely falls over reaches about PLANE_DISTANCE from the
  cube centre. The cube is put back at the origin.

Score: a creature's distance, the shortest distance from any point of its boxes to the cube
centre (0 if the centre were inside a box), minus the control credit: if the creature touches
the cube at a point on the far side of the cube from its own centre of mass (with u the
direction from the cube centre to the contact point and w to the creature's centre of mass,
cos = u.w / |u||w| < 0), the distance is reduced by CONTROL_CREDIT * max(-cos) over those
contacts: at most CONTROL_CREDIT = 0.1 m, less than the cube's half edge, so a touching
creature's distance stays positive. Fitness f1 = 1 + (d2 - d1) / (d1 + d2), f2 = 2 - f1 (1 each
if both distances are 0). Solo: against a phantom opponent that stays where the starting plane
meets the ground, fitness = 1 + (PLANE_DISTANCE - d) / (PLANE_DISTANCE + d), in [0, 2]; 1 for a
creature that ends where it would by falling over.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from bestiary.tasks import CREATURES
from bestiary.tasks.base import Measure, ScoreKind, Task, World
from bestiary.world import build, track
from bestiary.world.scene import GROUND, box_distance, jitter, transform_free, yaw_matrix

CUBE = "cube"  # the cube's body, joint and geom
CUBE_EDGE = 0.5  # m
CUBE_MASS = 30.0  # kg
PLANE_DISTANCE = 1.0  # m from the cube centre to where a starting plane meets the ground
PLANE_ANGLE = math.radians(45.0)  # slant of the starting planes above the ground
CONTROL_CREDIT = 0.1  # m, the most a distance is reduced for touching the cube's far side


def add_cube(spec: mujoco.MjSpec) -> None:
    """The cube, resting on the ground at the origin, with a free joint named "cube"; its
    contacts are world contacts (build.Contacts)."""
    half = 0.5 * CUBE_EDGE
    body = spec.worldbody.add_body(name=CUBE, pos=(0.0, 0.0, half))
    body.add_freejoint(name=CUBE)
    body.add_geom(
        name=CUBE,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=(half, half, half),
        mass=CUBE_MASS,
        friction=(build.FRICTION, 0.005, 0.0001),
        rgba=(0.95, 0.8, 0.2, 1.0),
        **build.CONTACTS.world_geom(),
    )


def placement(corners: np.ndarray, com: np.ndarray, side: int, turn: float = 0.0,
              shift: float = 0.0) -> tuple[float, np.ndarray]:  # fmt: skip
    """Wedge a relaxed creature into starting zone `side` (0: -x, 1: +x turned 180 degrees).

    `turn` (radians) and `shift` (metres along y) perturb the start (see `jitter`); the creature
    is still wedged against ground and plane. Returns (yaw, offset): rotate the creature about
    the world z axis through the origin by yaw (radians), then translate by offset (metres).
    """
    yaw = (0.0 if side == 0 else math.pi) + turn
    rot = yaw_matrix(yaw)
    pts = corners.reshape(-1, 3) @ rot.T
    c = rot @ com
    dz = -pts[:, 2].min()
    run = (pts[:, 2] + dz) / math.tan(PLANE_ANGLE)
    if side == 0:
        dx = -PLANE_DISTANCE - (pts[:, 0] + run).max()
    else:
        dx = PLANE_DISTANCE - (pts[:, 0] - run).min()
    return yaw, np.array([dx, shift - c[1], dz])


def plane_clearance(corners: np.ndarray, side: int) -> float:
    """Signed distance of the most forward corner from starting plane `side` (<= 0: behind)."""
    toward_cube = 1.0 if side == 0 else -1.0
    normal = np.array([toward_cube * math.sin(PLANE_ANGLE), 0.0, math.cos(PLANE_ANGLE)])
    return float((corners.reshape(-1, 3) @ normal).max() + PLANE_DISTANCE * math.sin(PLANE_ANGLE))



def cube_body(world: World) -> int:
    """The cube's body in a world of this task."""
    return int(world.model.body(CUBE).id)


def fitness(d1: float, d2: float) -> tuple[float, float]:
    """The paper's relative fitness of two distances: each in [0, 2], summing to 2."""
    total = d1 + d2
    if not total > 0:
        return 1.0, 1.0
    f1 = min(2.0, max(0.0, 1.0 + (d2 - d1) / total))
    return f1, 2.0 - f1


def solo_fitness(d: float) -> float:
    """A lone creature's fitness against a phantom opponent at the starting plane's foot."""
    return fitness(d, PLANE_DISTANCE)[0]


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
    cube = cube_body(world)
    centre = data.xpos[cube].copy()
    cube_geom = int(model.body_geomadr[cube])
    n = data.ncon
    geoms = data.contact.geom[:n].copy() if n else np.zeros((0, 2), int)
    points = data.contact.pos[:n].copy() if n else np.zeros((0, 3))
    exclude = data.contact.exclude[:n] if n else np.zeros(0, int)
    reach, credit = [], []
    for c in world.creatures:
        b = c.bodies
        reach.append(box_distance(centre, data.xpos[b], data.xmat[b], c.half_size))
        mine = np.isin(model.geom_bodyid[geoms], b) if n else np.zeros((0, 2), bool)
        touching = ((mine[:, 0] & (geoms[:, 1] == cube_geom)) | (mine[:, 1] & (geoms[:, 0] == cube_geom))) & (exclude == 0)
        credit.append(control_credit(points[touching], centre, data.subtree_com[c.root]))
    return reach, credit


class Cube(Task):
    """The contest for the cube, one on one (or solo against the phantom)."""

    name = "cube"
    scene = GROUND
    creatures = CREATURES["cube"]
    score_kind = ScoreKind("distance to the cube", "m", lower_is_better=True)
    fitness_label = "relative fitness"
    relative = True
    tracks = track.DESCRIBE  # the behaviour descriptors (bestiary.trial.Behaviour)
    movable_target = True  # the cube moved sideways for the adaptivity test (bestiary.analysis.adaptive)

    def build(self, spec: mujoco.MjSpec) -> None:
        add_cube(spec)

    def target(self, world: World) -> int:
        return cube_body(world)

    def place(self, world: World, placement_seed: int | None) -> None:
        m, d = world.model, world.data
        for k, c in enumerate(world.creatures):
            com = d.subtree_com[c.root].copy()
            turn, shift = (0.0, 0.0) if placement_seed is None else jitter(placement_seed, k)
            yaw, offset = placement(world.corners(k), com, k, turn, shift)
            start = c.qpos.start
            d.qpos[start : start + 7] = transform_free(d.qpos[start : start + 7], yaw, offset)
        cube = m.jnt_qposadr[m.body_jntadr[cube_body(world)]]
        d.qpos[cube : cube + 7] = m.qpos0[cube : cube + 7]

    def measure(self, world: World) -> Measure:
        reach, credit = score(world)
        dist = tuple(max(r - c, 0.0) for r, c in zip(reach, credit))
        return Measure(dist, tuple(reach), tuple(credit))

    def fitness(self, scores: Sequence[float]) -> tuple[float, float]:
        if len(scores) == 1:
            return solo_fitness(scores[0]), 0.0
        return fitness(scores[0], scores[1])
