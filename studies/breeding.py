"""The driver's serial breeding: CPU seconds to breed the next generation of every species.

Between generations the run breeds the next populations in the driver process while the
workers wait (the driver, `bestiary.evolution.run`, calls `reproduce.next_generation` once per species). This script
takes one stored generation of a finished run (genomes, fitnesses, viability, as the run loop
loads them), breeds the next generation of every species from it exactly as the run does, and
prints the CPU seconds per generation (median of `--repeats`). It also checks that what it bred
is, genome for genome, the next generation the run stored, so a faster breeding that changed a
result is caught here too.

The stored run is only read: the generation it needs (and the next one, for the check) is
extracted once into `--cache` (a small JSON file) and read from there afterwards.

    python studies/breeding.py --run runs/fullrun        # generation 90 of a full run
    python studies/breeding.py --run runs/x --generation 5 --repeats 3 --profile
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import statistics
import time
from pathlib import Path
from typing import Any

from bestiary.evolution.config import RunConfig
from bestiary.evolution.population import Individual, Operator, Standing
from bestiary.evolution.reproduce import next_generation
from bestiary.evolution.run import open_run
from bestiary.store import Store, decode_genome, encode_genome

FIELDS = ("species", "idx", "genome", "operator", "parent_a", "parent_b", "viable", "parts", "fitness",
          "standing", "reason", "contests")


def extract(run_path: Path, generation: int, cache: Path) -> None:
    """Write generations `generation` and `generation` + 1 of the run's individuals to `cache`."""
    open_run(run_path)  # a clear error if it is not a run directory
    with Store.open(run_path) as store:  # read-only
        rows = {g: [{k: row[k] for k in FIELDS} for row in store.table("individuals", g)]
                for g in (generation, generation + 1)}
    for stored in rows.values():
        for row in stored:  # schema 1 stored compressed bytes: keep text
            row["genome"] = encode_genome(decode_genome(row["genome"]))
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps({"generation": generation, "rows": {str(g): r for g, r in rows.items()}}))


def members(rows: list[dict[str, Any]], species: int) -> list[list[Individual]]:
    """The evaluated members per species, as `bestiary.evolution.record.load_population` builds them."""
    out: list[list[Individual]] = [[] for _ in range(species)]
    for row in rows:
        viable = bool(row["viable"])
        out[row["species"]].append(Individual(
            decode_genome(row["genome"]), Operator(row["operator"]), (row["parent_a"], row["parent_b"]),
            viable=viable, viability=None if viable else row["reason"], parts=row["parts"],
            fitness=row["fitness"], standing=None if row["standing"] is None else Standing(row["standing"]),
            reason=row["reason"], contests=row["contests"]))
    return out


def breed(config: RunConfig, parents: list[list[Individual]], generation: int) -> list[list[Individual]]:
    """Generation `generation` of every species, exactly as the run loop breeds it."""
    return [next_generation(parents[s], seed=config.seed, generation=generation, species=s,
                            survival=config.survival, ratios=config.ratios, mutation=config.mutation)
            for s in range(config.species)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, required=True,
                        help="a stored run (only read), e.g. one of benchmarks/fullrun.py")
    parser.add_argument("--generation", type=int, default=90, help="breed from this stored generation")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cache", type=Path, default=None,
                        help="extracted generation (default runs/breeding-cache/<run>-<generation>.json, beside the runs)")
    parser.add_argument("--profile", action="store_true", help="also print a cProfile top 15 of one breeding")
    args = parser.parse_args()
    if args.repeats < 1:
        raise SystemExit(f"error: --repeats: {args.repeats} must be at least 1")
    run = open_run(args.run)
    if not 0 <= args.generation < run.generations - 1:
        raise SystemExit(f"error: --generation: {args.generation} is outside [0, {run.generations - 2}] "
                         f"(the run has {run.generations} complete generations; the next one is the check)")
    cache = args.cache or Path("runs") / "breeding-cache" / f"{args.run.resolve().name}-{args.generation}.json"
    if not cache.exists():
        extract(args.run, args.generation, cache)
    stored = json.loads(cache.read_text())["rows"]
    config = run.config
    parents = members(stored[str(args.generation)], config.species)

    seconds = []
    for _ in range(args.repeats):
        started = time.process_time()
        bred = breed(config, parents, args.generation + 1)
        seconds.append(time.process_time() - started)
    expected = {(r["species"], r["idx"]): r["genome"] for r in stored[str(args.generation + 1)]}
    differ = [(s, i) for s, sp in enumerate(bred) for i, m in enumerate(sp)
              if encode_genome(m.genome) != expected[(s, i)]]
    children = sum(m.operator is not Operator.SURVIVOR for sp in bred for m in sp)
    print(f"{args.run} generation {args.generation} -> {args.generation + 1}: {config.species} species x "
          f"{config.population}, {children} children bred")
    print(f"breeding CPU s per generation: median {statistics.median(seconds):.3f} "
          f"(runs: {', '.join(f'{s:.3f}' for s in seconds)})")
    print(f"same genomes as the run stored: {'yes' if not differ else f'NO, {len(differ)} differ, first {differ[0]}'}")
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(breed, config, parents, args.generation + 1)
        pstats.Stats(profile).sort_stats("tottime").print_stats(15)
    if differ:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
