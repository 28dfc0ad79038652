"""Competition patterns: contest counts, who meets whom, scoring, determinism."""

from collections import Counter

import numpy as np
import pytest

from bestiary.evolution.patterns import (
    RULES,
    Outcome,
    Pairing,
    Pattern,
    Schedule,
    expected_contests,
    score,
)


def play(pattern, eligible, seed=0, k=1, strength=None):
    """All pairings of a generation; tournament outcomes follow `strength` (higher wins)."""
    schedule = Schedule(pattern, eligible, np.random.default_rng(seed), k)
    strength = strength or (lambda who: who[1])
    played, outcomes = [], []
    while batch := schedule.next_batch(outcomes):
        played += batch
        outcomes = [Outcome((1.0, 0.0) if p.b is None else (1.5, 0.5) if strength(p.a) > strength(p.b)
                            else (0.5, 1.5)) for p in batch]
    return played


PAPER_COUNTS = [  # one species of N: the paper's §3 counts
    (Pattern.ALL_VS_ALL, lambda n, k: (n * n - n) // 2),
    (Pattern.RANDOM, lambda n, k: n // 2),
    (Pattern.K_RANDOM, lambda n, k: k * n // 2),
    (Pattern.TOURNAMENT, lambda n, k: n - 1),
    (Pattern.ALL_VS_BEST, lambda n, k: n - 1),
]


@pytest.mark.parametrize("pattern, formula", PAPER_COUNTS)
@pytest.mark.parametrize("n", [2, 6, 20, 300])
def test_one_species_contest_counts_are_the_papers(pattern, formula, n):
    k = 3
    assert len(play(pattern, [range(n)], k=k)) == formula(n, k) == expected_contests(pattern, 1, n, k)


@pytest.mark.parametrize("pattern", [p for p in Pattern if RULES[p].max_species is None])
@pytest.mark.parametrize("species, n", [(2, 5), (2, 20), (3, 7), (4, 6)])
def test_several_species_counts_and_only_other_species_meet(pattern, species, n):
    k = 2
    played = play(pattern, [range(n)] * species, k=k)
    assert len(played) == expected_contests(pattern, species, n, k)
    assert all(p.a[0] != p.b[0] for p in played)
    if pattern is Pattern.ALL_VS_ALL:
        assert len({frozenset((p.a, p.b)) for p in played}) == len(played) == species * (species - 1) // 2 * n * n


def test_two_species_counts_by_hand():
    n = 20
    assert len(play(Pattern.ALL_VS_ALL, [range(n)] * 2)) == n * n
    assert len(play(Pattern.RANDOM, [range(n)] * 2)) == n
    assert len(play(Pattern.K_RANDOM, [range(n)] * 2, k=3)) == 3 * n
    assert len(play(Pattern.ALL_VS_BEST, [range(n)] * 2)) == 2 * n - 1


@pytest.mark.parametrize("species, n", [(1, 10), (1, 11), (2, 9), (3, 5)])
def test_k_random_gives_everyone_at_least_k_contests(species, n):
    k = 4
    played = play(Pattern.K_RANDOM, [range(n)] * species, k=k)
    games = Counter(who for p in played for who in (p.a, p.b))
    assert set(games) == {(s, i) for s in range(species) for i in range(n)}
    assert min(games.values()) == k
    # Only the odd one out of a round (and its extra opponent) play more.
    assert sum(games.values()) == 2 * len(played)
    assert all(p.a != p.b for p in played)


def test_all_vs_best_everyone_meets_the_other_species_best_and_is_scored_once():
    n = 6
    played = play(Pattern.ALL_VS_BEST, [range(n), range(n)])
    for p in played:
        assert p.b[1] == 0  # the previous generation's best sits at index 0
    counted = Counter(who for p in played for who, c in zip((p.a, p.b), p.counts) if c)
    assert counted == {(s, i): 1 for s in range(2) for i in range(n)}
    bests = [p for p in played if p.a[1] == 0 and p.b[1] == 0]
    assert len(bests) == 1 and bests[0].counts == (True, True)


def test_all_vs_best_one_species_all_play_index_zero():
    played = play(Pattern.ALL_VS_BEST, [range(5)])
    assert sorted(p.a for p in played) == [(0, i) for i in range(1, 5)]
    assert {p.b for p in played} == {(0, 0)}


def test_all_vs_best_draws_a_champion_when_the_previous_best_is_missing():
    eligible = [[3, 5, 7, 9], [0, 1, 2]]
    champions = {next(p.b for p in play(Pattern.ALL_VS_BEST, eligible, seed=s) if p.a[0] == 1)
                 for s in range(30)}
    assert champions <= {(0, 3), (0, 5), (0, 7), (0, 9)} and len(champions) > 1


@pytest.mark.parametrize("pattern", list(Pattern))
def test_ineligible_individuals_never_play(pattern):
    eligible = [[0, 2, 3, 6, 7]]
    played = play(pattern, eligible, k=2)
    assert played and {w[1] for p in played for w in (p.a, p.b) if w is not None} <= set(eligible[0])


@pytest.mark.parametrize("pattern", [Pattern.RANDOM, Pattern.K_RANDOM, Pattern.TOURNAMENT])
def test_random_patterns_are_a_function_of_the_seed(pattern):
    eligible = [range(12)]
    assert play(pattern, eligible, seed=4, k=2) == play(pattern, eligible, seed=4, k=2)
    assert play(pattern, eligible, seed=4, k=2) != play(pattern, eligible, seed=5, k=2)


@pytest.mark.parametrize("n", [2, 3, 7, 8, 13])
def test_tournament_finds_the_strongest_and_winners_meet_winners(n):
    strength = dict(enumerate(np.random.default_rng(100 + n).permutation(n)))  # a scrambled ranking
    played = play(Pattern.TOURNAMENT, [range(n)], seed=n, strength=lambda w: strength[w[1]])
    losses = Counter(min(p.a, p.b, key=lambda w: strength[w[1]]) for p in played)
    undefeated = {(0, i) for i in range(n)} - set(losses)
    assert len(played) == n - 1
    assert undefeated == {(0, max(range(n), key=strength.get))}
    assert max(losses.values()) == 1  # single elimination


def test_tournament_cut_contest_eliminates_both_sides():
    schedule = Schedule(Pattern.TOURNAMENT, [range(4)], np.random.default_rng(0))
    first = schedule.next_batch()
    assert len(first) == 2
    second = schedule.next_batch([Outcome((1.2, 0.8), valid=False), Outcome((1.2, 0.8))])
    assert second == []  # only one individual left standing: no final


def test_tournament_needs_one_species():
    with pytest.raises(ValueError, match="tournament"):
        Schedule(Pattern.TOURNAMENT, [range(4), range(4)], np.random.default_rng(0))


def test_score_is_the_mean_of_counted_contests_and_zeroes_on_request():
    pairings = [Pairing((0, 1), (1, 0)), Pairing((0, 2), (1, 0), (True, False)),
                Pairing((0, 1), (1, 3))]
    fitness = [(1.5, 0.5), (0.2, 1.8), (0.9, 1.1)]
    got = score(pairings, fitness, zeroed={(1, 3)})
    assert got[(0, 1)] == pytest.approx((1.5 + 0.9) / 2)
    assert got[(0, 2)] == pytest.approx(0.2)
    assert got[(1, 0)] == pytest.approx(0.5)  # the uncounted 1.8 is left out
    assert got[(1, 3)] == 0.0
    assert (1, 4) not in got


# --- the table of patterns (issue 9, item 6) and the solo pattern ---------------------------


def test_every_pattern_has_exactly_one_rule():
    assert set(RULES) == set(Pattern)
    several = {p for p, rule in RULES.items() if rule.max_species is None}
    assert several == {Pattern.ALL_VS_ALL, Pattern.RANDOM, Pattern.K_RANDOM, Pattern.ALL_VS_BEST}
    assert [p for p, rule in RULES.items() if rule.creatures == 1] == [Pattern.SOLO]


@pytest.mark.parametrize("n", [1, 2, 7])
def test_solo_gives_each_eligible_individual_one_trial_alone(n):
    eligible = [[i for i in range(n) if i != 1]]  # index 1 is not viable
    played = play(Pattern.SOLO, eligible)
    assert [p.a for p in played] == [(0, i) for i in eligible[0]]
    assert all(p.b is None and p.counts == (True, False) for p in played)
    assert expected_contests(Pattern.SOLO, 1, n) == n


def test_solo_scores_each_individual_by_its_own_trial():
    played = play(Pattern.SOLO, [[0, 1, 2]])
    assert score(played, [(0.5, 0.0), (2.5, 0.0), (1.0, 0.0)], zeroed={(0, 2)}) == {
        (0, 0): 0.5, (0, 1): 2.5, (0, 2): 0.0}


def test_solo_needs_one_species():
    with pytest.raises(ValueError, match=r"^pattern: 'solo' needs species = 1, not 2"):
        Schedule(Pattern.SOLO, [[0], [0]], np.random.default_rng(0))


def test_a_rule_added_to_the_table_is_all_a_pattern_needs(monkeypatch):
    """Adding a pattern touches one place: the table (here a stand-in for an existing name)."""
    from bestiary.evolution import patterns

    rule = patterns.Rule(contests=lambda s, n, k: 1, pair=lambda e, rng, k: [Pairing((0, e[0][0]), (0, e[0][-1]))],
                         max_species=1, why=" (test)")
    monkeypatch.setitem(patterns.RULES, Pattern.RANDOM, rule)
    assert play(Pattern.RANDOM, [[3, 4, 5]]) == [Pairing((0, 3), (0, 5))]
    assert expected_contests(Pattern.RANDOM, 1, 10) == 1
    with pytest.raises(ValueError, match=r"'random' needs species = 1, not 2 \(test\)"):
        Schedule(Pattern.RANDOM, [[0], [0]], np.random.default_rng(0))
