"""Strategies named by rules (issue 27 item 2, in part): each rule on an evolved creature that
follows it and on one that does not, and the rules' thresholds on hand-made descriptors.

The creatures are stored as pairs, tests/data/strategy-NAME-{a,b}.json (a: side a of the
contest). Push, cover and crawler are champions of the v14 full runs (studies/champions.py
found them). Reach and follow come from the seed-3 full run of issue 27 (runs/fr27-s3, whose
contests record each side's Behaviour): reach is generation 9's contest 261, species 1 index 5
(18 parts, the reacher) against species 0 index 0 (8 parts); follow is generation 8's contest
218, species 0 index 0 against species 1 index 0 (14 parts, the follower). Both replay as the
run recorded them. Walk and bat are that run's champions of generations 40 and 20 (species A
as side a, B as b), as in docs/evolved.md's gallery."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from bestiary import contest as C
from bestiary.analysis.strategy import MOVED, PUSH_TIME, RULES, STAY, WITH_IT, strategies
from bestiary.genome import io
from bestiary.trial import Behaviour

DATA = Path(__file__).resolve().parents[1] / "data"


def _replay(name: str) -> C.ContestResult:
    """The contest of a stored pair of evolved creatures, side a the first."""
    a, b = (io.load(DATA / f"strategy-{name}-{side}.json") for side in "ab")
    return C.contest(a, b, C.ContestConfig())


@pytest.fixture(scope="module")
def replayed() -> dict[str, C.ContestResult]:
    return {name: _replay(name) for name in ("push", "cover", "crawler", "reach", "follow", "walk", "bat")}


@pytest.fixture(scope="module")
def seen(replayed) -> dict[str, list[tuple[str, ...]]]:
    """The strategies of each side of each stored pair's contest."""
    return {name: [strategies(x, d) for x, d in zip(r.behaviour, r.distance)] for name, r in replayed.items()}


def test_the_pusher_pushes_and_its_opponent_does_not(seen):
    pusher, pushed = seen["push"]
    assert "push the opponent" in pusher and "push the opponent" not in pushed


def test_the_coverer_covers_and_its_opponent_does_not(seen):
    opponent, coverer = seen["cover"]
    assert "cover" in coverer and "cover" not in opponent


def test_the_crawler_crawls_to_the_cube_and_its_opponent_never_touches_it(seen):
    idle, crawler = seen["crawler"]
    assert crawler == ("crawl",)  # its root on the ground 19 % of the contest, turned 3.7 rad net: no roll
    assert idle == ("never touched the cube",)


def test_falling_forward_is_told_from_crawling(seen):
    assert "fall forward" in seen["cover"][1] and "fall forward" in seen["push"][0]
    assert "fall forward" not in seen["crawler"][1] and not {"crawl", "roll", "walk"} & set(seen["cover"][1])


def test_the_reacher_reaches_and_its_opponent_who_travels_to_the_cube_does_not(seen, replayed):
    reacher, traveller = seen["reach"]
    assert "reach" in reacher and "reach" not in traveller
    a, b = replayed["reach"].behaviour
    assert a.travel < STAY <= b.travel and b.first_touch is not None  # both touched the cube; one stayed put


def test_the_follower_moves_the_cube_and_follows_and_its_opponent_is_left_behind(seen, replayed):
    idle, follower = seen["follow"]
    assert "move the cube and follow" in follower and "move the cube and follow" not in idle
    result = replayed["follow"]
    assert result.behaviour[1].cube_moved >= MOVED and result.distance[1] <= WITH_IT < result.distance[0]
    # in the reach contest the traveller moved the cube and followed it; the reacher, though it
    # touched the cube first, was left behind
    assert "move the cube and follow" in seen["reach"][1] and "move the cube and follow" not in seen["reach"][0]


BASE = Behaviour(first_touch=None, falling_at_touch=None, fall=0.0, travel=0.0, reach=0.5, cube_moved=0.0,
                 opponent_contact=0.0, opponent_pushed=0.0, cover=0.0)


def test_the_thresholds_of_the_rules_on_hand_made_descriptors():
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


def test_the_walker_walks_and_the_crawler_beside_it_crawls(seen, replayed):
    crawler, walker = seen["walk"]
    assert "walk" in walker and "crawl" not in walker
    assert "crawl" in crawler and "walk" not in crawler
    low, high = (b.ground_share for b in replayed["walk"].behaviour)
    assert high < 0.1 <= low  # the walker's root part is carried off the ground, the crawler's drags


def test_the_batter_bats_the_cube_and_catches_it_and_its_opponent_does_not(seen, replayed):
    faller, batter = seen["bat"]
    assert "bat and catch" in batter and "bat and catch" not in faller
    assert replayed["bat"].behaviour[1].cube_loose >= 0.2 > replayed["bat"].behaviour[0].cube_loose

