"""Strategy timelines and lead changes (issue 27 item 4): the champion's strategies from the
contests a run played, checked against a replay of those contests; lead changes along the CIAO
diagonal on hand-made margins."""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from pathlib import Path

import pytest

from bestiary import contest as C
from bestiary.analysis import timeline as T
from bestiary.analysis.strategy import strategies
from bestiary.evolution.config import RunConfig
from bestiary.evolution.run import evolve
from bestiary.trial import Behaviour

TOUCHER = Behaviour(first_touch=1.0, falling_at_touch=True, fall=0.3, travel=0.1, reach=0.4, cube_moved=0.0,
                    opponent_contact=0.0, opponent_pushed=0.0, cover=0.9)
IDLE = replace(TOUCHER, first_touch=None, falling_at_touch=None, cover=0.0)


def row(species_a: int, index_a: int, species_b: int, index_b: int, a: Behaviour, b: Behaviour,
        generation_b: int | None = None, cut: int = 0) -> dict:
    return {"species_a": species_a, "index_a": index_a, "species_b": species_b, "index_b": index_b,
            "generation_b": generation_b, "cut": cut, "distance_a": 0.3, "distance_b": 1.0,
            "behaviour_a": json.dumps(asdict(a)), "behaviour_b": json.dumps(asdict(b))}


def test_a_strategy_is_the_champions_when_it_shows_in_at_least_half_its_contests() -> None:
    rows = [row(0, 3, 1, 0, TOUCHER, IDLE), row(0, 3, 1, 1, TOUCHER, IDLE), row(0, 3, 1, 2, IDLE, IDLE)]
    names, count = T.champion_strategies(rows, 0, 3)
    assert count == 3 and names == ("fall forward", "cover")  # two of three: kept
    names, _ = T.champion_strategies(rows + [row(0, 3, 1, 4, IDLE, IDLE)], 0, 3)
    assert names == ("fall forward", "cover")  # two of four is half (never touching, also half, gives way)
    names, _ = T.champion_strategies(rows + [row(0, 3, 1, 4, IDLE, IDLE)] * 2, 0, 3)
    assert names == ("never touched the cube",)  # two of five is not; never touching, in three of five, is


def test_only_the_members_own_contests_count() -> None:
    rows = [row(1, 0, 0, 3, IDLE, TOUCHER),  # as side b of its own generation: counts
            row(1, 5, 0, 3, IDLE, IDLE, generation_b=4),  # the index 3 of an earlier generation (hall of fame)
            row(0, 3, 1, 0, IDLE, IDLE, cut=1),  # cut: no behaviour to trust
            row(0, 2, 1, 0, IDLE, IDLE)]  # another member
    assert T.champion_strategies(rows, 0, 3) == (("fall forward", "cover"), 1)
    assert T.champion_strategies(rows, 0, 9) == ((), 0)
    assert T.Point(0, 0, 9, (), 0).label == T.UNSEEN and T.Point(0, 0, 9, (), 2).label == T.NONE


def points(labels: list[str]) -> tuple[T.Point, ...]:
    return tuple(T.Point(g, 0, 0, (name,), 1) for g, name in enumerate(labels))


def test_lead_changes_follow_the_diagonal_and_name_what_beat_what() -> None:
    did = list(zip(["reach", "reach", "reach", "cover", "cover"], ["crawl", "push", "push", "push", "reach"]))
    diagonal = [1, -2, 0, 3, -1]  # A leads, B, a draw (B keeps it), A again, B again
    margin = [[diagonal[i] if i == j else 9 for j in range(5)] for i in range(5)]
    changes = T.lead_changes(margin, [0, 1, 2, 3, 4], did)
    assert [(c.generation, c.leader) for c in changes] == [(0, 0), (1, 1), (3, 0), (4, 1)]
    assert changes[1].sentence() == "B's push beats A's reach from generation 1"
    assert not changes[1].counter  # B had never lost the lead
    assert changes[2].counter  # A lost it with reach and takes it back with cover
    assert changes[3].counter and changes[3].leader_strategies == "reach"  # B lost it with push
    assert "(a new strategy)" in changes[2].sentence()
    same = T.lead_changes(margin, [0, 1, 2, 3, 4], [("reach", "push")] * 5)
    assert not any(c.counter for c in same)  # the same two strategies trading the lead: no counter-strategy


def test_what_two_champions_did_in_their_contests_is_read_from_each_ones_side() -> None:
    from bestiary.trial import ContestResult

    def result(a: Behaviour, b: Behaviour) -> ContestResult:
        return ContestResult(fitness=(1.0, 1.0), distance=(0.3, 1.0), disqualified=(None, None), sim_time=8.0,
                             steps=2000, ended="time", cost=0,
                             behaviour=(a, b))

    # the first creature covers as side a and as side b; the second never touches the cube
    assert T.pair_strategies([result(TOUCHER, IDLE), result(IDLE, TOUCHER)]) == ("fall forward + cover",
                                                                                 "never touched the cube")
    assert T.pair_strategies([]) == (T.UNSEEN, T.UNSEEN)


def test_summary_counts_generations_per_strategy_and_species() -> None:
    a = points(["reach", "reach", "cover"])
    summary = T.summary((a,))
    assert summary["reach"]["A"] == {"first": 0, "generations": 2} and summary["cover"]["A"]["first"] == 2


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("timeline") / "run"
    config = RunConfig(species=2, population=6, generations=2, pattern="all-vs-best", workers=1, seed=4,
                       contest=C.ContestConfig(seconds=2.0))
    evolve(config, out)
    return out


def test_the_timeline_agrees_with_a_replay_of_the_champions_contests(small_run: Path) -> None:
    from bestiary.evolution.run import open_run

    run = open_run(small_run)
    for s in (0, 1):
        line = T.timeline(run, s)
        assert [p.generation for p in line] == [0, 1]
        for p in line:
            assert p.index == run.metrics[p.generation]["best_index"][s]
            replayed = []
            for c in run.contests(p.generation):
                for side, other in (("a", "b"), ("b", "a")):
                    if (c[f"species_{side}"], c[f"index_{side}"]) != (s, p.index) or c["cut"]:
                        continue
                    if side == "b" and c["generation_b"] is not None:
                        continue
                    mine = run.genome(p.generation, s, p.index)
                    g_other = c["generation_b"] if side == "a" and c["generation_b"] is not None else p.generation
                    theirs = run.genome(g_other, c[f"species_{other}"], c[f"index_{other}"])
                    pair = (mine, theirs) if side == "a" else (theirs, mine)
                    result = C.contest(*pair, run.config.contest)
                    k = 0 if side == "a" else 1
                    replayed.append(strategies(result.behaviour[k], result.distance[k]))
            assert p.contests == len(replayed) > 0
            held = [n for n in dict.fromkeys(x for r in replayed for x in r)
                    if sum(n in r for r in replayed) >= T.SHARE * len(replayed)]
            if len(held) > 1:
                held = [n for n in held if n != T.NEVER]
            assert p.strategies == tuple(held)
