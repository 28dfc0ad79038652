"""The arena of paper §2: ground, cube, and the starting zones behind diagonal planes; and the
scene options other tasks use instead (`Scene`: no cube, water without ground or gravity).

Geometry (metres, world frame, z up, cube centre above the origin):

- The cube: edge CUBE_EDGE = 0.5 m, mass CUBE_MASS = 30 kg (a light wooden crate: about the
  mass of one 0.5 x 0.25 x 0.25 m part, so a creature can shove it), resting on the ground at
  the origin, free to move.
- Creature "a" starts on the -x side, creature "b" on the +x side turned by 180 degrees about z,
  so the cube lies in the same direction (+x of its relaxed pose) for both.
- Each starting zone lies behind a plane that meets the ground on the line |x| =
  PLANE_DISTANCE = 1.0 m and slants up and away from the cube at PLANE_ANGLE = 45 degrees:
  creature a's zone is x + z / tan(angle) <= -PLANE_DISTANCE. A creature is wedged into its
  zone: its lowest box corner on the ground, its most forward corner (largest x + z/tan(angle))
  on the plane, and its centre of mass on y = 0. Boxes are convex, so the extreme points are
  corners and placement is exact, without simulation. Taller creatures start further back,
  and a creature that merely falls over reaches about PLANE_DISTANCE from the cube centre.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from bestiary.develop.phenotype import Phenotype
from bestiary.palette import CREATURE_RGBA
from bestiary.world import build

CUBE_EDGE = 0.5  # m
CUBE_MASS = 30.0  # kg
PLANE_DISTANCE = 1.0  # m from the cube centre to where a starting plane meets the ground
PLANE_ANGLE = math.radians(45.0)  # slant of the starting planes above the ground
JITTER_TURN = 0.2  # rad: the largest seeded turn of a starting pose (ContestConfig.placement_seed)
JITTER_SHIFT = 0.1  # m: the largest seeded sideways shift of a starting pose
PREFIXES = ("a", "b")
CUBE = "cube"

# The 8 corners of a unit box, as multipliers of the half-extents.
_CORNER_SIGNS = np.array(
    [[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)]
)


@dataclass(frozen=True)
class Scene:
    """What a task puts in the world besides its creatures (bestiary.tasks).

    ground: the plane z = 0; cube: the cube at the origin; gravity: m/s^2 downwards (0 for none);
    density (kg/m^3) and viscosity (Pa s) of the medium: both 0 is vacuum (MuJoCo's fluid
    model off); water is 1000 and about 0.0009, with MuJoCo's inertia-box fluid model.
    """

    ground: bool = True
    cube: bool = True
    gravity: float = build.GRAVITY
    density: float = 0.0
    viscosity: float = 0.0


CUBE_SCENE = Scene()  # paper §2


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


def world_spec(timestep: float, scene: Scene = CUBE_SCENE, visual: bool = False) -> mujoco.MjSpec:
    """A world without creatures or cube: options (gravity and medium as `scene` has them) and
    the ground if the scene has one; with `visual`, the sky, the sun and the ground's checkers
    to see it by (`decorate`)."""
    spec = mujoco.MjSpec()
    build.configure(spec, timestep)
    spec.option.gravity = (0.0, 0.0, -scene.gravity)
    spec.option.density, spec.option.viscosity = scene.density, scene.viscosity
    if scene.ground:
        build.add_ground(spec)
    if visual:
        decorate(spec, scene)
    return spec


def decorate(spec: mujoco.MjSpec, scene: Scene) -> None:
    """What a world looks like: a sky, a sun and the ground's checkers (a water-blue sky without
    ground). Nothing physical: a model without them steps exactly as one with them, and compiles
    in about two thirds of the time (their textures are generated at compile), so only models
    that are drawn have them."""
    if scene.ground:
        spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                         rgb1=(0.55, 0.7, 0.85), rgb2=(0.05, 0.08, 0.15), width=32, height=192)
        spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                         rgb1=(0.52, 0.56, 0.52), rgb2=(0.44, 0.48, 0.44), width=32, height=32)
        grid = spec.add_material(name="grid", texrepeat=(40.0, 40.0))
        grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
        spec.geom("ground").material = "grid"
    else:
        spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                         rgb1=(0.25, 0.5, 0.7), rgb2=(0.02, 0.08, 0.2), width=32, height=192)
    spec.worldbody.add_light(name="sun", pos=(0.0, 0.0, 8.0), dir=(0.3, 0.2, -1.0), castshadow=False,
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=(0.7, 0.7, 0.7))


def solo_spec(phenotype: Phenotype, timestep: float, scene: Scene = CUBE_SCENE, visual: bool = False) -> mujoco.MjSpec:
    """A creature alone in the scene's world (without the cube) in its developed pose, prefix
    "a" (for export, and to find out which creature MuJoCo refuses to compile)."""
    spec = world_spec(timestep, scene, visual)
    build.add_creature(spec, phenotype, PREFIXES[0])
    build.choose_jacobian(spec)
    return spec


def arena_spec(phenotypes: Sequence[Phenotype], timestep: float, scene: Scene = CUBE_SCENE,
               visual: bool = False) -> mujoco.MjSpec:  # fmt: skip
    """The scene (by default ground and cube) and one or two creatures (prefixes "a", "b") in
    their developed poses; with `visual`, decorated to be drawn (`decorate`).

    The contest uses this one model for every phase (repel, relaxation, contest); poses are
    set through qpos (`placement`, `transform_free`), not in the spec.
    """
    spec = world_spec(timestep, scene, visual)
    if scene.cube:
        add_cube(spec)
    for k, phenotype in enumerate(phenotypes):
        build.add_creature(spec, phenotype, PREFIXES[k], rgba=CREATURE_RGBA[k], slot=k)
    build.choose_jacobian(spec)
    return spec


def box_corners(xpos: np.ndarray, xmat: np.ndarray, half: np.ndarray) -> np.ndarray:
    """World corners of boxes: (n, 8, 3) from centres (n, 3), rotations (n, 9), half-extents."""
    rot = xmat.reshape(-1, 3, 3)
    local = _CORNER_SIGNS[None, :, :] * half[:, None, :]
    return xpos[:, None, :] + np.einsum("nij,nkj->nki", rot, local)


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def placement(corners: np.ndarray, com: np.ndarray, side: int, turn: float = 0.0,
              shift: float = 0.0) -> tuple[float, np.ndarray]:  # fmt: skip
    """Wedge a relaxed creature into starting zone `side` (0: -x, 1: +x turned 180 degrees).

    `turn` (radians) and `shift` (metres along y) perturb the start (see `jitter`); the creature
    is still wedged against ground and plane. Returns (yaw, offset): rotate the creature about
    the world z axis through the origin by yaw (radians), then translate by offset (metres).
    """
    yaw = (0.0 if side == 0 else math.pi) + turn
    rot = _yaw_matrix(yaw)
    pts = corners.reshape(-1, 3) @ rot.T
    c = rot @ com
    dz = -pts[:, 2].min()
    run = (pts[:, 2] + dz) / math.tan(PLANE_ANGLE)
    if side == 0:
        dx = -PLANE_DISTANCE - (pts[:, 0] + run).max()
    else:
        dx = PLANE_DISTANCE - (pts[:, 0] - run).min()
    return yaw, np.array([dx, shift - c[1], dz])


def jitter(seed: int, side: int) -> tuple[float, float]:
    """A seeded perturbation of a starting pose: (turn in [-JITTER_TURN, JITTER_TURN] radians,
    shift in [-JITTER_SHIFT, JITTER_SHIFT] metres), to test a strategy's robustness."""
    rng = np.random.default_rng([seed, side])
    return float(rng.uniform(-JITTER_TURN, JITTER_TURN)), float(rng.uniform(-JITTER_SHIFT, JITTER_SHIFT))


def transform_free(qpos7: np.ndarray, yaw: float, offset: np.ndarray) -> np.ndarray:
    """A free joint's (position, quaternion) after a world yaw about z and a translation."""
    out = np.empty(7)
    out[:3] = _yaw_matrix(yaw) @ qpos7[:3] + offset
    qz = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
    mujoco.mju_mulQuat(out[3:], qz, np.asarray(qpos7[3:], float))
    mujoco.mju_normalize4(out[3:])
    return out


def plane_clearance(corners: np.ndarray, side: int) -> float:
    """Signed distance of the most forward corner from starting plane `side` (<= 0: behind)."""
    toward_cube = 1.0 if side == 0 else -1.0
    normal = np.array([toward_cube * math.sin(PLANE_ANGLE), 0.0, math.cos(PLANE_ANGLE)])
    return float((corners.reshape(-1, 3) @ normal).max() + PLANE_DISTANCE * math.sin(PLANE_ANGLE))


def box_distance(point: np.ndarray, xpos: np.ndarray, xmat: np.ndarray, half: np.ndarray) -> float:
    """Shortest distance from `point` to the surface of any of the boxes, m (0 if inside one).

    Boxes as centres (n, 3), flat rotations (n, 9) and half-extents (n, 3).
    """
    local = np.einsum("nji,nj->ni", xmat.reshape(-1, 3, 3), point[None, :] - xpos)
    outside = np.maximum(np.abs(local) - half, 0.0)
    return float(np.sqrt((outside * outside).sum(axis=1)).min())
