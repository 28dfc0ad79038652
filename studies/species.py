"""More species, more adaptive creatures? The paper's §9 hypothesis (issue 10 item 5), measured.

Sims (§9): "Perhaps more species would breed more adaptive creatures." Runs of several species
counts are evolved on the same budget, the same total population and the same generations (by
default 2 species x 20 against 4 species x 10, all vs. best), for a few seeds. The champions of
every run's last generation (one per species) are then judged two ways:

- panel: each champion's mean fitness against the reference panel, the packaged example
  creatures (`bestiary.analysis.panel`; 1 = even), an absolute yardstick no species co-evolves;
- tournament: one round robin between all those champions, of every run and configuration
  (`bestiary.analysis.tournament`: each pair from both sides; Bradley-Terry ratings on the Elo
  scale, mean 0 over the field), so a configuration's champions are measured against the other
  configurations' too.

It prints per run its contests and time, per champion its panel score and rating, and per
configuration the mean panel score and the mean rating of its champions, and the mean over its
runs of each run's best champion (`summarize`): a run of 4 species has twice the champions of a
run of 2, and a lagging species weighs on the first mean but not on the second. Equal
population and generations are not equal work: all vs. best plays S (S - 1) N - C(S, 2) contests
a generation with S species of N (39 for 2 x 20, 114 for 4 x 10), so the contest counts are
printed; `--pattern random` (one random opponent from another species: ceil(S N / 2) contests, 20
for both) equalises them too.

    python studies/species.py --seeds 0 1 --generations 12 --seconds 4 --workers 1 --out runs/species
    python studies/species.py --configs 2x20 4x10 8x5 --pattern random

Runs are kept with --out (one directory per configuration and seed, {S}x{N}-seed{K}): a complete
run there is reused, an incomplete one resumed; every judging contest is cached in
OUT/species.db, so a repeated call plays nothing.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import evolved, run_config  # noqa: E402  (benchmarks/_common.py)

from bestiary.analysis import Entrant, Referee, panel  # noqa: E402
from bestiary.analysis.tournament import round_robin  # noqa: E402
from bestiary.evolution.config import ConfigError  # noqa: E402
from bestiary.evolution.patterns import Pattern  # noqa: E402
from bestiary.viz.plot import SPECIES_NAMES  # noqa: E402

CACHE_NAME = "species.db"


@dataclass(frozen=True)
class Champion:
    """The champion of one species of one run's last generation and how it was judged."""

    config: str  # "{species}x{population}"
    seed: int
    species: int
    panel: float  # mean fitness against the reference panel
    rating: float  # tournament rating (Elo scale, mean 0 over the whole field)


@dataclass(frozen=True)
class Summary:
    """One configuration's champions on average over seeds and species (panel, rating), and
    each run's best champion on average over seeds (best_panel, best_rating: a run of more
    species has more champions, and some species of it may lag)."""

    config: str
    champions: int
    panel: float
    rating: float
    best_panel: float
    best_rating: float


def parse_config(text: str) -> tuple[int, int]:
    """(species, population per species) of "SxN", e.g. "4x10"; ValueError otherwise."""
    match = re.fullmatch(r"(\d+)x(\d+)", text.strip())
    if match is None:
        raise ValueError(f"--configs: {text!r} is not SPECIESxPOPULATION (e.g. 4x10)")
    return int(match[1]), int(match[2])


def mean(values: Sequence[float]) -> float:
    return sum(values) / len(values)


def summarize(champions: Sequence[Champion]) -> list[Summary]:
    """Per configuration, in order of first appearance: how many champions, their mean panel
    score and mean rating, and the mean over its runs (seeds) of each run's highest panel score
    and highest rating."""
    groups: dict[str, dict[int, list[Champion]]] = {}
    for c in champions:
        groups.setdefault(c.config, {}).setdefault(c.seed, []).append(c)
    rows = []
    for config, runs in groups.items():
        field = [c for run in runs.values() for c in run]
        rows.append(Summary(config, len(field), mean([c.panel for c in field]), mean([c.rating for c in field]),
                            mean([max(c.panel for c in run) for run in runs.values()]),
                            mean([max(c.rating for c in run) for run in runs.values()])))
    return rows


def label(config: str, seed: int, species: int) -> str:
    """A champion's name in the tables: configuration, seed, species letter."""
    return f"{config} seed {seed} {SPECIES_NAMES[species]}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configs", nargs="+", default=["2x20", "4x10"], metavar="SxN",
                        help="species x population per species, each on the same generations")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--generations", type=int, default=12)
    parser.add_argument("--seconds", type=float, default=4.0, help="simulated seconds per contest")
    parser.add_argument("--pattern", default=Pattern.ALL_VS_BEST.value,
                        choices=[p.value for p in Pattern if p not in (Pattern.SOLO, Pattern.TOURNAMENT)])
    parser.add_argument("--workers", type=int, default=0, help="0: one per CPU")
    parser.add_argument("--out", type=Path, help="keep the runs and the judging cache here; reused")
    args = parser.parse_args()
    try:
        sizes = [parse_config(c) for c in args.configs]
        if any(s < 2 for s, _ in sizes):
            raise ValueError("--configs: every configuration needs at least 2 species (individuals meet other species)")
        runs = [(f"{s}x{n}", seed, run_config(argparse.Namespace(**vars(args), species=s, population=n),
                                              seed, pattern=args.pattern))
                for s, n in sizes for seed in args.seeds]
    except (ValueError, ConfigError) as e:
        parser.error(str(e).splitlines()[0])
    print(f"species: {' vs '.join(args.configs)}, {args.generations} generations, {args.pattern}, "
          f"{args.seconds:g} s contests, seeds {' '.join(map(str, args.seeds))}")
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        field: list[tuple[str, int, int, Entrant]] = []
        scores: dict[str, float] = {}
        contest = runs[0][2].contest
        with Referee(contest, 0, root / CACHE_NAME, workers=args.workers) as referee:
            for name, seed, config in runs:
                started = time.perf_counter()
                run, reused = evolved(config, root / f"{name}-seed{seed}")
                last = run.generations - 1
                # the panel of generations 0 and last (thin always keeps the last): first -> last
                yardstick = panel(run, every=max(last, 1), referee=referee)
                print(file=sys.stderr)
                contests = sum(m["contests"] for m in run.metrics)
                took = f"{time.perf_counter() - started:.0f} s" + (" (run reused)" if reused else "")
                print(f"{name} seed {seed}: {contests} contests, {took}; panel score of the champions, "
                      "generation 0 -> last: "
                      + ", ".join(f"{SPECIES_NAMES[s]} {row[0]:.3f} -> {row[-1]:.3f}"
                                  for s, row in zip(yardstick.species, yardstick.scores)), flush=True)
                for s, row in zip(yardstick.species, yardstick.scores):
                    entrant = Entrant(label(name, seed, s), run.best(last, s))
                    field.append((name, seed, s, entrant))
                    scores[entrant.label] = row[-1]
            result = round_robin([e for *_, e in field], referee)
            played = referee.played
    ratings = {s.label: s for s in result.standings}
    print(f"\ntournament of the {len(field)} last champions: {result.contests} contests "
          f"({played} judging contests played in all, the rest cached)")
    print(f"{'champion':<24}  {'panel':>6}  {'rating':>12}  {'W-D-L':>9}")
    for s in result.standings:
        print(f"{s.label:<24}  {scores[s.label]:>6.3f}  {s.rating:>+6.0f} ± {s.rating_error:<3.0f}  "
              f"{s.wins:>3}-{s.draws}-{s.losses}")
    champions = [Champion(name, seed, s, scores[e.label], ratings[e.label].rating) for name, seed, s, e in field]
    print(f"\n{'config':<8}  {'champions':>9}  {'mean panel':>10}  {'mean rating':>11}  "
          f"{'best of a run: panel':>20}  {'rating':>6}")
    for row in summarize(champions):
        print(f"{row.config:<8}  {row.champions:>9}  {row.panel:>10.3f}  {row.rating:>+11.0f}  "
              f"{row.best_panel:>20.3f}  {row.best_rating:>+6.0f}")


if __name__ == "__main__":
    main()
