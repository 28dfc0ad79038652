"""Hand-made creatures and scenes for the world tests."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig, ContestResult, World, run_contest
from bestiary.develop import develop
from bestiary.develop.phenotype import Phenotype
from bestiary.genome import io
from bestiary.genome.drive import oscillating
from bestiary.genome.model import FACES, Connection, Genome, Input, JointType, Node, Source


def box(dims=(0.4, 0.3, 0.2)) -> Genome:
    """One box, no joints."""
    return Genome(nodes=(Node(dimensions=dims),))


def limb(joint=JointType.REVOLUTE, limit=1.0, root=(0.4, 0.4, 0.2), child=(0.3, 0.1, 0.1),
         face="+x", effector=0.0, orientation=(0.0, 0.0, 0.0), grandchild=None) -> Genome:  # fmt: skip
    """A root with one child on `face`; every DOF driven by a constant `effector` value."""
    effectors = tuple(Input(Source.CONSTANT, weight=effector) for _ in range(joint.dofs))
    nodes = [
        Node(dimensions=root, connections=(Connection(child=1, face=FACES.index(face), orientation=orientation),)),
        Node(dimensions=child, joint=joint, limits=(limit,) * joint.dofs, effectors=effectors,
             connections=(Connection(child=2, face=FACES.index("+x")),) if grandchild else ()),
    ]
    if grandchild:
        nodes.append(grandchild)
    return Genome(nodes=tuple(nodes))


def scene(*creatures: Genome | Phenotype, config: ContestConfig = ContestConfig()) -> World:
    """An arena with the creatures in their developed poses (not relaxed or placed)."""
    phenotypes = tuple(c if isinstance(c, Phenotype) else develop(c) for c in creatures)
    world = World.of(phenotypes, config)
    mujoco.mj_forward(world.model, world.data)
    return world


def set_root(world: World, k: int, position, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    """Put creature k's root at `position` (metres) with orientation `quat`, at rest."""
    c = world.creatures[k]
    world.data.qpos[c.qpos.start : c.qpos.start + 3] = position
    world.data.qpos[c.qpos.start + 3 : c.qpos.start + 7] = quat
    world.data.qvel[c.dofs] = 0.0


def lower_onto_ground(world: World, k: int, depth: float = 1e-3) -> None:
    """Move creature k down (or up) until its lowest corner is `depth` metres in the ground."""
    mujoco.mj_forward(world.model, world.data)
    world.data.qpos[world.creatures[k].qpos.start + 2] -= world.corners(k)[..., 2].min() + depth


def set_cube(world: World, position) -> None:
    m = world.model
    adr = m.jnt_qposadr[m.body_jntadr[world.cube_body]]
    world.data.qpos[adr : adr + 3] = position


def quat(axis, angle: float) -> np.ndarray:
    q = np.zeros(4)
    axis = np.asarray(axis, float)
    mujoco.mju_axisAngle2Quat(q, axis / np.linalg.norm(axis), angle)
    return q


def in_space(world: World) -> None:
    """No gravity and no ground: the creatures float free."""
    m = world.model
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    ground = m.geom("ground").id
    m.geom_contype[ground] = m.geom_conaffinity[ground] = 0


def flailer() -> World:
    """A heavy block swinging a long arm on a spherical joint, every motor a saturated 3 Hz square
    wave, 2 m up: the harshest drive of the momentum and energy tests."""
    genome = limb(joint=JointType.SPHERICAL, limit=2.0, root=(0.3, 0.3, 0.3), child=(0.8, 0.15, 0.1))
    world = scene(develop(oscillating(genome, frequency=3.0)))
    set_root(world, 0, (-3.0, 0.0, 2.0))
    return world


def played(a, b, config: ContestConfig, on_step=None, worlds: list | None = None) -> tuple[ContestResult, list]:
    """run_contest(a, b, config, on_step) and the arenas it made, appended to `worlds` as they are
    made (an on_step reads the contest's own as worlds[-1])."""
    worlds = [] if worlds is None else worlds
    saved = World.of

    def of(phenotypes, cfg, *more):
        worlds.append(saved(phenotypes, cfg, *more))
        return worlds[-1]

    World.of = of  # type: ignore[method-assign]
    try:
        return run_contest(a, b, config, on_step=on_step), worlds
    finally:
        World.of = saved  # type: ignore[method-assign]


def stored(name: str) -> Genome:
    """The genome in tests/data/NAME.json."""
    return io.load(Path(__file__).resolve().parents[1] / "data" / f"{name}.json")


def stored_pair(name: str) -> tuple[Genome, Genome]:
    """tests/data/NAME.json and the opponent it met, NAME-opponent.json."""
    return stored(name), stored(f"{name}-opponent")


@pytest.fixture(scope="session")
def kit() -> SimpleNamespace:
    return SimpleNamespace(box=box, limb=limb, scene=scene, set_root=set_root, set_cube=set_cube, quat=quat,
                           lower_onto_ground=lower_onto_ground, in_space=in_space, flailer=flailer,
                           played=played, stored=stored, stored_pair=stored_pair)
