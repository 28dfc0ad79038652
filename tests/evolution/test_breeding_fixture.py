"""Breeding is bit-identical to the code it was captured from (a regression fixture).

`data/breeding_main.json.gz` holds input genomes (evolved ones from a full run, generation 90,
and random ones) and what breeding made of them: the next generations (`next_generation`,
chained over several generations with fitnesses stored in the fixture), `mutate_counted` at
several rates and configurations (genomes and change counts), `crossover`, `graft`, `prune`
and `initial_population`, each output as a SHA-256 of its stored encoding.

How it was generated, and must only ever be generated: by running this file
(`python tests/evolution/test_breeding_fixture.py --write RUN`, RUN a stored full run) with the code
of main at commit 28cc193, BEFORE the breeding speed-up of branch `breed` changed any of the
operators. Regenerating it with later code would make the test compare the code with itself;
if breeding is meant to change its results, say so and regenerate it deliberately.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bestiary.evolution.mate import crossover, graft
from bestiary.evolution.mutate import MutationConfig, mutate_counted
from bestiary.evolution.population import Individual, Operator, initial_population
from bestiary.evolution.prune import prune
from bestiary.evolution.reproduce import next_generation
from bestiary.genome.random import RandomSize, random_genome
from bestiary.store import Store, decode_genome, encode_genome

FIXTURE = Path(__file__).parent / "data" / "breeding_main.json.gz"
EVOLVED_GENERATION = 90
EVOLVED_INDICES = (*range(12), 100, 101, 102, 103, 250, 251, 252, 253)  # survivors first, then children
HARSH = MutationConfig(dimensions=2.0, joint=2.0, limits=2.0, recursive_limit=2.0, add_connection=2.0,
                       face=2.0, position=2.0, orientation=2.0, scale=2.0, reflection=2.0,
                       terminal_only=2.0, child=2.0, remove_connection=2.0, function=2.0, weight=2.0,
                       source=2.0, mating_scale=1.0)
BIG = RandomSize(nodes=(1, 8), connections=(0, 4), neurons=(0, 6), global_neurons=(0, 4),
                 recursive_limit=(1, 4))
# Breeding settings of the random chains: (survival, ratios, mutation config)
CHAINS = {
    "default": (0.2, (0.4, 0.3, 0.3), MutationConfig()),
    "mating-heavy": (0.5, (0.2, 0.4, 0.4), MutationConfig(mating_scale=1.0)),
    "unmutated-matings": (0.25, (0.1, 0.45, 0.45), MutationConfig(mating_scale=0.0)),
}


def digest(genome: Any) -> str:
    return hashlib.sha256(encode_genome(genome).encode()).hexdigest()[:20]


def individuals(genomes: list[Any], fitness: list[float]) -> list[Individual]:
    return [Individual(g, Operator.RANDOM, fitness=f, viable=f > 0) for g, f in zip(genomes, fitness)]


def generation_summary(members: list[Individual]) -> list[list[Any]]:
    return [[m.operator.value, list(m.parents), digest(m.genome)] for m in members]


def outputs(inputs: dict[str, Any]) -> dict[str, Any]:
    """Everything the fixture records, computed by the code under test from the stored inputs."""
    evolved = [[decode_genome(t) for t in sp] for sp in inputs["evolved"]]
    randoms = [decode_genome(t) for t in inputs["random"]]
    out: dict[str, Any] = {}

    # The full run's breeding, from its stored generation (and on, with stored fitnesses).
    chain = []
    members = [individuals(sp, f) for sp, f in zip(evolved, inputs["evolved_fitness"])]
    for step, fitness in enumerate(inputs["evolved_chain_fitness"]):
        members = [next_generation(members[s], seed=0, generation=EVOLVED_GENERATION + 1 + step, species=s,
                                   survival=0.2, ratios=(0.4, 0.3, 0.3), mutation=MutationConfig())
                   for s in range(len(members))]
        chain.append([generation_summary(sp) for sp in members])
        for sp, f in zip(members, fitness):
            for m, value in zip(sp, f):
                m.fitness = value
    out["evolved_chain"] = chain

    # Random populations bred for several generations under several settings.
    for name, (survival, ratios, mutation) in CHAINS.items():
        chain = []
        members = [individuals(randoms[s::2], f) for s, f in enumerate(inputs["random_fitness"][0])]
        for step, fitness in enumerate(inputs["random_fitness"][1:]):
            members = [next_generation(members[s], seed=11, generation=1 + step, species=s, survival=survival,
                                       ratios=ratios, mutation=mutation) for s in range(len(members))]
            chain.append([generation_summary(sp) for sp in members])
            for sp, f in zip(members, fitness):
                for m, value in zip(sp, f):
                    m.fitness = value
        out[f"random_chain/{name}"] = chain

    # The operators one by one, on every input genome.
    pool = [g for sp in evolved for g in sp] + randoms
    ops = []
    for i, g in enumerate(pool):
        other = pool[(i * 7 + 3) % len(pool)]
        row: dict[str, Any] = {}
        for label, config, rate in (("r0.5", MutationConfig(), 0.5), ("r1", MutationConfig(), 1.0),
                                    ("r3", MutationConfig(), 3.0), ("harsh", HARSH, 2.0)):
            mutant, changes = mutate_counted(g, np.random.default_rng([21, i]), config, rate)
            row[label] = [digest(mutant), changes]
        row["crossover"] = digest(crossover(g, other, np.random.default_rng([22, i])))
        row["crossover@1"] = digest(crossover(g, other, np.random.default_rng([23, i]), points=[1]))
        row["graft"] = digest(graft(g, other, np.random.default_rng([24, i])))
        row["prune"] = digest(prune(g))
        ops.append(row)
    out["operators"] = ops

    out["initial/seeded"] = [digest(m.genome) for m in initial_population(
        3, 1, 12, evolved[0][0], RandomSize(), MutationConfig())]
    out["initial/random"] = [digest(m.genome) for m in initial_population(
        3, 0, 12, None, BIG, replace(MutationConfig(), size=BIG))]
    return out


def make_inputs(run: Path) -> dict[str, Any]:
    """The fixture's inputs: evolved genomes of a stored full run, random genomes, fitnesses."""
    with Store.open(run) as store:
        rows = store.table("individuals", EVOLVED_GENERATION)
    evolved = [[r for r in rows if r["species"] == s and r["idx"] in EVOLVED_INDICES] for s in (0, 1)]
    rng = np.random.default_rng(2026)

    def fitness(n: int) -> list[float]:  # a quarter zero, the rest spread over (0, 3)
        return [0.0 if rng.random() < 0.25 else float(rng.uniform(0.0, 3.0)) for _ in range(n)]

    n_random = 2 * 24
    randoms = [random_genome(np.random.default_rng([31, i]), BIG if i % 3 == 0 else RandomSize())
               for i in range(n_random)]
    return {
        "evolved": [[encode_genome(decode_genome(r["genome"])) for r in sp] for sp in evolved],
        "evolved_fitness": [[r["fitness"] for r in sp] for sp in evolved],
        "evolved_chain_fitness": [[fitness(len(sp)) for sp in evolved] for _ in range(3)],
        "random": [encode_genome(g) for g in randoms],
        "random_fitness": [[fitness(n_random // 2) for _ in (0, 1)] for _ in range(5)],
    }


@pytest.fixture(scope="module")
def fixture() -> dict[str, Any]:
    return json.loads(gzip.decompress(FIXTURE.read_bytes()))


def test_breeding_is_bit_identical_to_the_captured_code(fixture: dict[str, Any]) -> None:
    got = outputs(fixture["inputs"])
    expected = fixture["outputs"]
    assert got.keys() == expected.keys()
    for key in expected:
        if key == "operators":
            for i, (g, e) in enumerate(zip(got[key], expected[key], strict=True)):
                assert g == e, f"operators on input genome {i}"
        else:
            assert got[key] == expected[key], key


def test_the_fixture_covers_what_breeding_does(fixture: dict[str, Any]) -> None:
    """Every operator ran, on genomes that changed (a fixture of copies would prove little)."""
    inputs, expected = fixture["inputs"], fixture["outputs"]
    made = {op for chain in expected.values() if isinstance(chain, list) and chain and isinstance(chain[0], list)
            for generation in chain for sp in generation for op, _, _ in sp}
    assert made == {"survivor", "asexual", "crossover", "graft"}
    originals = {digest(decode_genome(t)) for sp in inputs["evolved"] for t in sp}
    assert all(row["r1"][1] > 0 for row in expected["operators"][:5])
    assert len({row["r1"][0] for row in expected["operators"]} & originals) < 5


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] != "--write":
        raise SystemExit("usage: python tests/evolution/test_breeding_fixture.py --write RUN_DIRECTORY")
    made = make_inputs(Path(sys.argv[2]))
    FIXTURE.parent.mkdir(exist_ok=True)
    FIXTURE.write_bytes(gzip.compress(json.dumps({"inputs": made, "outputs": outputs(made)}).encode(), mtime=0))
    print(f"wrote {FIXTURE} ({FIXTURE.stat().st_size} bytes)")
