"""Are two stored runs the same? Generation by generation: contests, cost and genomes, and how
many fitnesses differ; then every disqualification reason of each run, counted.

For checking that a change left results alone (caches, speed-ups: the runs must be identical)
or seeing what a physics change altered (benchmarks/PHYSICS.md; README, the full runs).

    python benchmarks/samerun.py RUN_A RUN_B
"""

from __future__ import annotations

import argparse
import collections
import sqlite3
from pathlib import Path

from bestiary.store import DB_NAME


def _open(run: Path) -> sqlite3.Connection:
    return sqlite3.connect(f"file:{run / DB_NAME}?mode=ro", uri=True)  # read-only: never touches the run


def _reasons(db: sqlite3.Connection) -> collections.Counter:
    counted: collections.Counter = collections.Counter()
    for pair in db.execute("select disqualified_a, disqualified_b from contests"):
        counted.update(x for x in pair if x)
    return counted


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    args = parser.parse_args()
    for run in (args.a, args.b):
        if not (run / DB_NAME).is_file():
            parser.error(f"{run}: no {DB_NAME} there (a run directory made by `bestiary run` or benchmarks/fullrun.py)")
    a, b = _open(args.a), _open(args.b)
    query = "select generation, contests, cost from generations where complete = 1 order by generation"
    ga = {g: rest for g, *rest in a.execute(query)}
    gb = {g: rest for g, *rest in b.execute(query)}
    both = sorted(ga.keys() & gb.keys())
    rows = "select species, idx, genome, fitness from individuals where generation = ? order by species, idx"
    same_play = same_genomes = 0
    fitness_diff = total = 0
    differing = []
    for g in both:
        ia, ib = a.execute(rows, (g,)).fetchall(), b.execute(rows, (g,)).fetchall()
        genomes = [r[:3] for r in ia] == [r[:3] for r in ib]
        same_genomes += genomes
        same_play += ga[g] == gb[g]
        fitness_diff += sum(x[3] != y[3] for x, y in zip(ia, ib))
        total += len(ia)
        if ga[g] != gb[g] or not genomes:
            differing.append(g)
    print(f"{len(both)} generations complete in both ({len(ga)} in A, {len(gb)} in B)")
    print(f"  same contests and cost: {same_play}; same genomes: {same_genomes}; fitnesses that differ: {fitness_diff} of {total}")
    print(f"  generations that differ: {differing[:20]}{' ...' if len(differing) > 20 else ''}")
    for name, db in (("A", a), ("B", b)):
        counted = _reasons(db)
        print(f"disqualifications in contests, {name}: {sum(counted.values())}")
        for reason, n in counted.most_common():
            print(f"  {n:6d}  {reason}")


if __name__ == "__main__":
    main()
