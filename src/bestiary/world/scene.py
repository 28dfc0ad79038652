"""The scene a trial happens in, without what its task adds: options, the ground, the scene's
medium (`Scene`: gravity, water), the creatures, and the geometry every task shares (box
corners and distances, the seeded jitter of a start, moving a free joint).

A task builds its own bodies into the world (`Task.build`: the cube task's cube,
bestiary.tasks.cube) through `trial_spec`'s `extras`; the cube task's starting zones and their
planes are its own too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from bestiary.develop.phenotype import Phenotype
from bestiary.palette import CREATURE_RGBA
from bestiary.world import build

JITTER_TURN = 0.2  # rad: the largest seeded turn of a starting pose (ContestConfig.placement_seed)
JITTER_SHIFT = 0.1  # m: the largest seeded sideways shift of a starting pose
PREFIXES = ("a", "b")

# The 8 corners of a unit box, as multipliers of the half-extents.
_CORNER_SIGNS = np.array(
    [[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)]
)


@dataclass(frozen=True)
class Scene:
    """The world a task's trials happen in, besides its creatures and its own bodies (bestiary.tasks).

    ground: the plane z = 0; gravity: m/s^2 downwards (0 for none); density (kg/m^3) and
    viscosity (Pa s) of the medium: both 0 is vacuum (MuJoCo's fluid model off); water is 1000
    and about 0.0009, with MuJoCo's inertia-box fluid model.
    """

    ground: bool = True
    gravity: float = build.GRAVITY
    density: float = 0.0
    viscosity: float = 0.0


GROUND = Scene()  # flat ground under gravity, in air


def world_spec(timestep: float, scene: Scene = GROUND, visual: bool = False) -> mujoco.MjSpec:
    """A world without creatures or a task's bodies: options (gravity and medium as `scene` has them) and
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


def solo_spec(phenotype: Phenotype, timestep: float, scene: Scene = GROUND, visual: bool = False) -> mujoco.MjSpec:
    """A creature alone in the scene's world (without the task's bodies) in its developed pose, prefix
    "a" (for export, and to find out which creature MuJoCo refuses to compile)."""
    spec = world_spec(timestep, scene, visual)
    build.add_creature(spec, phenotype, PREFIXES[0])
    build.choose_jacobian(spec)
    return spec


def trial_spec(phenotypes: Sequence[Phenotype], timestep: float, scene: Scene = GROUND, visual: bool = False,
               extras: Callable[[mujoco.MjSpec], None] | None = None) -> mujoco.MjSpec:  # fmt: skip
    """The scene, what `extras` adds to it (the task's own bodies: `Task.build`) and one or two
    creatures (prefixes "a", "b") in their developed poses; with `visual`, decorated to be drawn
    (`decorate`).

    A trial uses this one model for every phase (repel, relaxation, the trial); poses are set
    through qpos (`transform_free`), not in the spec.
    """
    spec = world_spec(timestep, scene, visual)
    if extras is not None:
        extras(spec)
    for k, phenotype in enumerate(phenotypes):
        build.add_creature(spec, phenotype, PREFIXES[k], rgba=CREATURE_RGBA[k], slot=k)
    build.choose_jacobian(spec)
    return spec


def box_corners(xpos: np.ndarray, xmat: np.ndarray, half: np.ndarray) -> np.ndarray:
    """World corners of boxes: (n, 8, 3) from centres (n, 3), rotations (n, 9), half-extents."""
    rot = xmat.reshape(-1, 3, 3)
    local = _CORNER_SIGNS[None, :, :] * half[:, None, :]
    return xpos[:, None, :] + np.einsum("nij,nkj->nki", rot, local)


def yaw_matrix(yaw: float) -> np.ndarray:
    """The rotation by `yaw` radians about the world z axis."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def jitter(seed: int, side: int) -> tuple[float, float]:
    """A seeded perturbation of a starting pose: (turn in [-JITTER_TURN, JITTER_TURN] radians,
    shift in [-JITTER_SHIFT, JITTER_SHIFT] metres), to test a strategy's robustness."""
    rng = np.random.default_rng([seed, side])
    return float(rng.uniform(-JITTER_TURN, JITTER_TURN)), float(rng.uniform(-JITTER_SHIFT, JITTER_SHIFT))


def transform_free(qpos7: np.ndarray, yaw: float, offset: np.ndarray) -> np.ndarray:
    """A free joint's (position, quaternion) after a world yaw about z and a translation."""
    out = np.empty(7)
    out[:3] = yaw_matrix(yaw) @ qpos7[:3] + offset
    qz = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
    mujoco.mju_mulQuat(out[3:], qz, np.asarray(qpos7[3:], float))
    mujoco.mju_normalize4(out[3:])
    return out


def box_distance(point: np.ndarray, xpos: np.ndarray, xmat: np.ndarray, half: np.ndarray) -> float:
    """Shortest distance from `point` to the surface of any of the boxes, m (0 if inside one).

    Boxes as centres (n, 3), flat rotations (n, 9) and half-extents (n, 3).
    """
    local = np.einsum("nji,nj->ni", xmat.reshape(-1, 3, 3), point[None, :] - xpos)
    outside = np.maximum(np.abs(local) - half, 0.0)
    return float(np.sqrt((outside * outside).sum(axis=1)).min())
