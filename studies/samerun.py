"""Are two stored runs the same? Generation by generation: contests, cost and genomes, and how
many fitnesses differ; then every disqualification reason of each run, counted.

For checking that a change left results alone (caches, speed-ups: the runs must be identical)
or seeing what a physics change altered (benchmarks/PHYSICS.md; README, the full runs).

    python studies/samerun.py RUN_A RUN_B
"""

from __future__ import annotations

import argparse
import collections
from pathlib import Path

from bestiary.store import Store, StoreError

_GENERATIONS = "SELECT generation, contests, cost FROM generations WHERE complete = 1"
_MEMBERS = "SELECT species, idx, genome, fitness FROM individuals WHERE generation = ? ORDER BY species, idx"


def _reasons(store: Store) -> collections.Counter:
    counted: collections.Counter = collections.Counter()
    for row in store.query("SELECT disqualified_a, disqualified_b FROM contests"):
        counted.update(x for x in row.values() if x)
    return counted


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    args = parser.parse_args()
    try:
        a, b = Store.open(args.a), Store.open(args.b)  # read-only: never touches the runs
    except StoreError as e:
        parser.error(str(e))
    ga = {r["generation"]: (r["contests"], r["cost"]) for r in a.query(_GENERATIONS)}
    gb = {r["generation"]: (r["contests"], r["cost"]) for r in b.query(_GENERATIONS)}
    both = sorted(ga.keys() & gb.keys())
    same_play = same_genomes = fitness_diff = total = 0
    differing = []
    for g in both:
        ma, mb = a.query(_MEMBERS, (g,)), b.query(_MEMBERS, (g,))
        genomes = [(r["species"], r["idx"], r["genome"]) for r in ma] == [(r["species"], r["idx"], r["genome"]) for r in mb]
        same_genomes += genomes
        same_play += ga[g] == gb[g]
        fitness_diff += sum(x["fitness"] != y["fitness"] for x, y in zip(ma, mb))
        total += len(ma)
        if ga[g] != gb[g] or not genomes:
            differing.append(g)
    print(f"{len(both)} generations complete in both ({len(ga)} in A, {len(gb)} in B)")
    print(f"  same contests and cost: {same_play}; same genomes: {same_genomes}; fitnesses that differ: {fitness_diff} of {total}")
    print(f"  generations that differ: {differing[:20]}{' ...' if len(differing) > 20 else ''}")
    for name, store in (("A", a), ("B", b)):
        counted = _reasons(store)
        print(f"disqualifications in contests, {name}: {sum(counted.values())}")
        for reason, n in counted.most_common():
            print(f"  {n:6d}  {reason}")


if __name__ == "__main__":
    main()
