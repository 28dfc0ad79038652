"""Selection and reproduction: survivors, offspring proportional to fitness, operator ratios."""

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.evolution.mutate import MutationConfig
from bestiary.evolution.population import Individual, Operator
from bestiary.evolution.reproduce import (
    MATINGS,
    apportion,
    next_generation,
    plan,
    rank,
    survivor_count,
)
from bestiary.genome.random import random_genome
from bestiary.genome.validate import validate

RATIOS = (0.4, 0.3, 0.3)


def test_300_at_one_fifth_keep_the_best_60():
    fitness = list(np.random.default_rng(1).uniform(0, 2, 300))
    survivors, plans = plan(fitness, 0.2, RATIOS, np.random.default_rng(2))
    assert len(survivors) == 60 and len(plans) == 240
    assert survivors == sorted(range(300), key=lambda i: -fitness[i])[:60]
    assert {p.parent_a for p in plans} <= set(survivors)


def test_offspring_counts_follow_fitness():
    fitness = list(np.random.default_rng(3).uniform(0, 2, 300))
    survivors, plans = plan(fitness, 0.2, RATIOS, np.random.default_rng(4))
    children = Counter(p.parent_a for p in plans)
    total = sum(fitness[i] for i in survivors)
    for i in survivors:
        quota = 240 * fitness[i] / total
        assert math.floor(quota) <= children[i] <= math.ceil(quota)
    assert sum(children.values()) == 240


def test_apportion_by_largest_remainder():
    assert apportion([3, 1], 4) == [3, 1]
    assert apportion([1, 1, 1], 2) == [1, 1, 0]  # equal remainders: the better ranked first
    assert apportion([0, 0, 0, 0], 6) == [2, 2, 1, 1]  # no fitness at all: equal shares
    assert apportion([2.0, 0.0, 1.0], 5) == [3, 0, 2]
    assert apportion([1.9, 1.1], 10) == [6, 4]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 2), min_size=1, max_size=40), st.integers(0, 300))
def test_apportion_sums_and_stays_within_a_unit_of_the_quota(weights, total):
    shares = apportion(weights, total)
    assert sum(shares) == total and min(shares) >= 0
    w = weights if sum(weights) > 0 else [1.0] * len(weights)
    for x, share in zip(w, shares):
        quota = total * x / sum(w)
        assert quota - 1 < share < quota + 1


def test_operator_ratios_hold_statistically():
    fitness = list(np.random.default_rng(5).uniform(0.1, 2, 300))
    counts = Counter()
    for seed in range(10):
        _, plans = plan(fitness, 0.2, RATIOS, np.random.default_rng(seed))
        counts.update(p.operator for p in plans)
    n = sum(counts.values())  # 2400 children: a standard error of about 0.01
    assert counts["asexual"] / n == pytest.approx(0.4, abs=0.04)
    assert counts["crossover"] / n == pytest.approx(0.3, abs=0.04)
    assert counts["graft"] / n == pytest.approx(0.3, abs=0.04)
    _, only_grafts = plan(fitness, 0.2, (0.0, 0.0, 1.0), np.random.default_rng(0))
    assert {p.operator for p in only_grafts} == {Operator.GRAFT}


def test_second_parents_are_other_survivors():
    fitness = list(np.random.default_rng(6).uniform(0.1, 2, 50))
    survivors, plans = plan(fitness, 0.2, RATIOS, np.random.default_rng(7))
    for p in plans:
        if p.operator is Operator.ASEXUAL:
            assert p.parent_b is None
        else:
            assert p.parent_b in survivors and p.parent_b != p.parent_a


def test_rank_and_survivor_count():
    assert rank([0.5, 1.5, 0.5, 2.0]) == [3, 1, 0, 2]
    assert survivor_count(300, 0.2) == 60
    assert survivor_count(4, 0.2) == 1  # at least one survives
    assert survivor_count(2, 0.9) == 1  # and at least one child is made
    assert survivor_count(20, 0.2) == 4


def species(seed, n=10):
    rng = np.random.default_rng(seed)
    return [Individual(random_genome(rng), "random", viable=True, parts=1, fitness=float(f))
            for f in rng.uniform(0.2, 2, n)]


def breed(members, generation=1, s=0):
    return next_generation(members, seed=9, generation=generation, species=s, survival=0.2,
                           ratios=RATIOS, mutation=MutationConfig())


def test_next_generation_keeps_survivors_first_and_records_lineage():
    members = species(11)
    children = breed(members)
    order = rank([m.fitness for m in members])
    assert len(children) == 10
    assert [c.genome for c in children[:2]] == [members[order[0]].genome, members[order[1]].genome]
    assert [c.operator for c in children[:2]] == [Operator.SURVIVOR, Operator.SURVIVOR]
    assert [c.parents[0] for c in children[:2]] == order[:2]
    for child in children[2:]:
        assert child.operator in MATINGS
        assert child.parents[0] in order[:2] and child.viable is None
        assert validate(child.genome) == []
    assert any(c.genome not in {m.genome for m in members} for c in children[2:])


def test_next_generation_is_a_function_of_seed_generation_and_species():
    members = species(12)
    assert [c.genome for c in breed(members)] == [c.genome for c in breed(species(12))]
    assert [c.genome for c in breed(members, generation=2)] != [c.genome for c in breed(members)]
    assert [c.genome for c in breed(members, s=1)] != [c.genome for c in breed(members)]


def test_bred_genomes_are_exactly_what_their_stored_text_decodes_to():
    # the run loop breeds from the genomes it just stored without decoding them again
    # (evolution/run.py): that is only the same as a resumed run if decoding gives them back
    # with the same values and types, e.g. no numpy scalar where a decoded genome has a float
    from bestiary.store import decode_genome, encode_genome

    members, seen = species(5, n=30), 0
    for generation in range(1, 6):
        members = breed(members, generation)
        for k, m in enumerate(members):
            back = decode_genome(encode_genome(m.genome))
            assert back == m.genome and repr(back) == repr(m.genome)
            m.fitness, m.viable, m.parts = 0.1 + (k * 7919 % 13) / 13, True, 1
            seen += m.operator in (Operator.ASEXUAL, Operator.CROSSOVER, Operator.GRAFT)
    assert seen > 100  # mutated and mated children, not only survivors
