"""Adaptivity (issue 27 item 3): an evolved champion that still reaches the cube when it starts
0.75 m to either side, and one that reaches it only where the paper puts it. Both are champions of
the v14 full run of seed 2 (tests/data/adaptive-a.json: species B's of generation 40, a two-part
creature whose effectors read a photosensor and a contact sensor; steady-a.json: species A's of generation 10), each
with the other species' champion of its generation (adaptive-b.json, steady-b.json)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bestiary import contest as C
from bestiary.analysis import adaptive
from bestiary.genome import io

DATA = Path(__file__).resolve().parents[1] / "data"


def load(name: str):  # type: ignore[no-untyped-def]
    return io.load(DATA / f"{name}.json")


@pytest.fixture(scope="module")
def tested() -> tuple[adaptive.Adaptivity, ...]:
    champions = [(40, 1, load("adaptive-a"), load("adaptive-b")), (10, 0, load("steady-a"), load("steady-b"))]
    found, played = adaptive.adaptivity(champions, C.ContestConfig(), workers=1)
    assert played == 2 * 2 * 2 * 3  # two pairs each with two opponents, from both sides, at three cube places
    return found


def test_the_steering_champion_is_adaptive(tested) -> None:
    follower = tested[0]
    assert (follower.generation, follower.species) == (40, 1)
    assert follower.reached_home == follower.home == 4 and follower.moved == 8
    assert follower.reached_moved == 8 and follower.adaptive


def test_the_champion_that_only_reaches_the_papers_cube_is_not(tested) -> None:
    steady = tested[1]
    assert steady.reached_home == steady.home == 4  # it reaches the cube where the paper puts it ...
    assert steady.reached_moved == 0 and not steady.adaptive  # ... and never once it is moved


def test_a_moved_cube_starts_where_it_was_asked_to() -> None:
    world = C.build_world(load("steady-b"), None, C.ContestConfig(target_shift=0.75), visual=False)
    home = C.build_world(load("steady-b"), None, C.ContestConfig(), visual=False)
    moved = world.data.xpos[world.target_body] - home.data.xpos[home.target_body]
    assert moved == pytest.approx([0.0, 0.75, 0.0], abs=1e-9)


def test_only_a_movable_target_can_be_shifted() -> None:
    from bestiary.checks import Invalid

    with pytest.raises(Invalid, match="target_shift: 0.5: the walk task's target cannot be moved"):
        C.ContestConfig(task="walk", target_shift=0.5)
    with pytest.raises(Invalid, match="target_shift"):
        C.ContestConfig(target_shift=5.0)  # beyond the bounds
