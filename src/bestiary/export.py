"""MJCF export: the creature or the whole trial world as an XML file that stock MuJoCo loads."""

from __future__ import annotations

from bestiary.contest import ContestConfig, build_world
from bestiary.develop.phenotype import Phenotype
from bestiary.genome.model import Genome
from bestiary.world.scene import solo_spec


def creature_xml(phenotype: Phenotype, config: ContestConfig = ContestConfig()) -> str:
    """One creature on the ground in its developed pose (same bodies, joints and motors as in a contest)."""
    spec = solo_spec(phenotype, config.timestep, visual=True)
    spec.compile()
    return spec.to_xml()


def world_xml(a: Genome | Phenotype, b: Genome | Phenotype, config: ContestConfig = ContestConfig()) -> str:
    """The contest world at its start: ground, cube, both creatures relaxed and placed.

    The starting state is the keyframe "start". Raises ValueError if a creature cannot enter.
    """
    spec = build_world(a, b, config).spec
    spec.compile()
    return spec.to_xml()


arena_xml = world_xml  # the old name, kept for one release (CHANGELOG.md)
