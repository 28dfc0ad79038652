"""The hand-written example creatures load, develop to the intended bodies and have live brains."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bestiary.brain import Brain
from bestiary.develop import develop
from bestiary.develop.body import MIRROR
from bestiary.develop.phenotype import ZERO_SLOT
from bestiary.genome.io import load
from bestiary.genome.model import PHOTO_SENSOR_0

EXAMPLES = Path(__file__).parents[2] / "examples" / "genomes"

PART_COUNTS = {
    "still": 1,
    "worm": 5,  # head + 4 segments (self-loop, recursive limit 4)
    "legs_mirrored": 5,  # body + (leg + shin) + its reflection
    "legs_many": 7,  # body + 6 instances of one leg node
    "tree": 12,  # base + 1 + 2 + 4 branches (recursive limit 3) + 4 terminal-only hands
    "reacher": 5,  # body + turret + 3 arm segments
}
MIRROR_SYMMETRIC = ("legs_mirrored", "legs_many", "tree")


def phenotype(name: str):
    return develop(load(EXAMPLES / f"{name}.json"))


def test_every_example_file_is_listed():
    assert {p.stem for p in EXAMPLES.glob("*.json")} == set(PART_COUNTS)


@pytest.mark.parametrize(("name", "count"), PART_COUNTS.items())
def test_example_develops_to_its_part_count(name, count):
    body = phenotype(name).body
    assert len(body.parts) == count
    assert not body.over_limit


@pytest.mark.parametrize("name", MIRROR_SYMMETRIC)
def test_example_is_mirror_symmetric_through_the_roots_y_plane(name):
    parts = phenotype(name).body.parts
    unmatched = list(range(len(parts)))
    for a in parts:
        partner = next(
            (j for j in unmatched
             if parts[j].node == a.node
             and np.allclose(parts[j].position, MIRROR @ a.position, atol=1e-9)
             and np.allclose(parts[j].rotation, MIRROR @ a.rotation @ MIRROR, atol=1e-9)
             and np.allclose(parts[j].size, a.size)),
            None,
        )
        assert partner is not None, f"no mirror image of a part of node {a.node} at {a.position}"
        unmatched.remove(partner)
    assert sum(p.mirrored for p in parts) > 0


def test_still_has_nothing_to_move():
    ph = phenotype("still")
    assert ph.body.dofs == 0 and ph.wiring.n_neurons == 0


def test_worm_is_a_straight_chain_of_segments():
    parts = phenotype("worm").body.parts
    assert [p.parent for p in parts] == [-1, 0, 1, 2, 3]
    xs = [p.position[0] for p in parts]
    assert xs == sorted(xs, reverse=True)  # grown backwards from the head
    assert np.allclose([p.position[1:] for p in parts], 0)


def test_tree_ends_in_hands_only_at_the_branch_tips():
    parts = phenotype("tree").body.parts
    hands = [p for p in parts if p.node == 2]
    assert len(hands) == 4
    assert all(parts[h.parent].depth == 3 for h in hands)  # third branch level, the limit


def effector_trace(name: str, sensors=None, seconds: float = 2.0, dt: float = 0.01) -> np.ndarray:
    brain = Brain(phenotype(name).wiring)
    trace = []
    for _ in range(int(seconds / dt)):
        if sensors is not None:
            brain.sensors[:] = sensors
        trace.append(brain.step(dt).copy())
    return np.array(trace)


@pytest.mark.parametrize("name", ["worm", "legs_mirrored", "legs_many", "tree"])
def test_oscillators_drive_every_effector(name):
    ph = phenotype(name)
    assert np.all(ph.wiring.effector_sources != ZERO_SLOT)
    trace = effector_trace(name)
    assert trace.shape[1] == ph.body.dofs > 0
    # Every effector's source swings through at least half an oscillator's range (the
    # reflex-driven shins of legs_mirrored read joint angles, which stay 0 without physics).
    swing = (trace.max(axis=0) - trace.min(axis=0)) / np.abs(ph.wiring.effector_weights)
    driven = swing > 1.0
    if name == "legs_mirrored":
        assert driven.sum() == 4
    else:
        assert driven.all()


def test_reacher_turns_its_arm_toward_the_cube():
    ph = phenotype("reacher")
    n = len(ph.body.parts)
    # The cube straight ahead of every part's -z side: every joint pushes the same way it
    # needs to turn, and the opposite way when the cube is on the other side.
    for side in (-1.0, 1.0):
        sensors = np.zeros((n, 15))
        sensors[:, PHOTO_SENSOR_0:PHOTO_SENSOR_0 + 3] = (0.0, 0.0, side)
        values = effector_trace("reacher", sensors, seconds=0.1)[-1]
        turret, segments = values[0], values[1:]
        assert np.sign(turret) == side  # twist about x: +angle turns y toward +z
        assert np.all(np.sign(segments) == -side)  # bend about y: +angle turns x toward -z
    # No z component (the cube straight along x): no push.
    sensors = np.zeros((n, 15))
    sensors[:, PHOTO_SENSOR_0] = 1.0
    assert np.allclose(effector_trace("reacher", sensors, seconds=0.1)[-1], 0)
