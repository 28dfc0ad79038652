"""Strategies named by rules (issue 27 item 2, in part): each rule on an evolved creature that
follows it and on one that does not (the champions of the v14 full runs, tests/data/strategy-*.json:
studies/champions.py found them), and the rules' thresholds on hand-made descriptors where
evolution supplied no creature yet (reach; move the cube and follow)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from bestiary import contest as C
from bestiary.analysis.strategy import MOVED, PUSH_TIME, RULES, STAY, WITH_IT, strategies
from bestiary.genome import io
from bestiary.trial import Behaviour

DATA = Path(__file__).resolve().parents[1] / "data"


def _contest(name: str) -> list[tuple[str, ...]]:
    """The strategies of each side of a stored pair of champions' contest."""
    a, b = (io.load(DATA / f"strategy-{name}-{side}.json") for side in "ab")
    result = C.contest(a, b, C.ContestConfig())
    return [strategies(x, d) for x, d in zip(result.behaviour, result.distance)]


@pytest.fixture(scope="module")
def seen() -> dict[str, list[tuple[str, ...]]]:
    return {name: _contest(name) for name in ("push", "cover", "crawler")}


def test_the_pusher_pushes_and_its_opponent_does_not(seen):
    pusher, pushed = seen["push"]
    assert "push the opponent" in pusher and "push the opponent" not in pushed


def test_the_coverer_covers_and_its_opponent_does_not(seen):
    opponent, coverer = seen["cover"]
    assert "cover" in coverer and "cover" not in opponent


def test_the_crawler_crawls_to_the_cube_and_its_opponent_never_touches_it(seen):
    idle, crawler = seen["crawler"]
    assert crawler == ("crawl, roll or walk",)
    assert idle == ("never touched the cube",)


def test_falling_forward_is_told_from_crawling(seen):
    assert "fall forward" in seen["cover"][1] and "fall forward" in seen["push"][0]
    assert "fall forward" not in seen["crawler"][1] and "crawl, roll or walk" not in seen["cover"][1]


BASE = Behaviour(first_touch=None, falling_at_touch=None, fall=0.0, travel=0.0, reach=0.5, cube_moved=0.0,
                 opponent_contact=0.0, opponent_pushed=0.0, cover=0.0)


def test_the_thresholds_of_the_rules_evolution_gave_no_creature_for():
    reacher = dataclasses.replace(BASE, first_touch=0.5, falling_at_touch=False, travel=STAY / 2)
    assert strategies(reacher, 0.25) == ("reach",)
    assert "reach" not in strategies(dataclasses.replace(reacher, travel=STAY * 2), 0.25)
    follower = dataclasses.replace(BASE, first_touch=1.0, falling_at_touch=False, travel=1.0, cube_moved=MOVED * 2)
    assert "move the cube and follow" in strategies(follower, WITH_IT / 2)
    assert "move the cube and follow" not in strategies(follower, WITH_IT * 2)  # it moved the cube and left it
    shover = dataclasses.replace(BASE, opponent_contact=PUSH_TIME / 2, opponent_pushed=1.0)
    assert "push the opponent" not in strategies(shover, 1.0)  # a bump is no push
    assert strategies(BASE, 1.0) == ("never touched the cube",)


def test_every_rule_says_what_it_tests():
    assert len({r.name for r in RULES}) == len(RULES) and all(r.says for r in RULES)
