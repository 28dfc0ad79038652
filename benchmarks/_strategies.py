"""What evolved in full runs (issue 27 item 5): `python benchmarks/outcome.py --strategies RUN ...`.

Each run is analysed (`bestiary.analyze`, every `--every`-th generation's champions; cached in
the run directory, so a second call plays nothing) and, per run, this prints: each strategy with
the generation each species' champion first showed it and in how many generations it did (from
the strategy timelines, every generation); the lead changes in words and how many were
counter-strategies (the new leader with other strategies than it lost the lead with); the
dominance levels; the champions against the reference panel (first, best, last); how often each
species' champion changes strategy and how often a strategy returns after more than ten generations away, beside
the master and panel scores of the first and last third of the run (cycling or improving?); and the adaptive
champions. Then, over the runs: in how many runs each strategy appears, and when it first did.

    python benchmarks/outcome.py --strategies runs/fullrun-v14-seed2 runs/fr27-s3 --every 5
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from bestiary import analyze
from bestiary.analysis.adaptive import SHIFTS
from bestiary.evolution.run import open_run
from bestiary.viz.plot import SPECIES_NAMES

AWAY = 10  # generations: a strategy absent from a species' champions longer than this, then back, "returns"


def _mean(xs: Sequence[float]) -> float:
    return sum(xs) / len(xs) if len(xs) else float("nan")


def report(path: Path, every: int, workers: int) -> dict[str, int]:
    """Print one run's summary; return {strategy: the first generation any species showed it}."""
    run = open_run(path)
    result = analyze(run, every=every, workers=workers)
    a, b = (SPECIES_NAMES[s] for s in result.ciao.species)
    print(f"\n== {path.name}: {run.config.species} x {run.config.population}, {run.generations} generations, "
          f"{run.config.pattern}, seed {run.config.seed} (champions of every {every}th generation analysed; "
          f"{result.played} contests played now)")
    summary = result.to_dict()["strategy_summary"]
    print(f"  {'strategy':<28} {a + ' first':>8} {a + ' gens':>7} {b + ' first':>8} {b + ' gens':>7}")
    for name, by in sorted(summary.items(), key=lambda kv: min(v["first"] for v in kv[1].values())):
        cells = []
        for s in (a, b):
            entry = by.get(s)
            cells += [f"{entry['first']:>8}", f"{entry['generations']:>7}"] if entry else [f"{'-':>8}", f"{'-':>7}"]
        print(f"  {name:<28} " + " ".join(cells))
    counters = sum(c.counter for c in result.lead_changes)
    print(f"  lead changes along the CIAO diagonal: {len(result.lead_changes)}, of which {counters} "
          "with a new strategy (counter-strategies)")
    for change in result.lead_changes:
        print(f"    {change.sentence()}")
    top = result.dominance[-1] if result.dominance else None
    print(f"  dominance levels: {len(result.dominance)}"
          + (f" (the top one {SPECIES_NAMES[top.species]}'s, generation {top.generation})" if top else ""))
    for s, scores in zip(result.panel.species, result.panel.scores):
        best = max(range(len(scores)), key=scores.__getitem__)
        print(f"  panel {SPECIES_NAMES[s]}: first {scores[0]:.3f}, best {scores[best]:.3f} (generation "
              f"{result.panel.generations[best]}), last {scores[-1]:.3f}")
    # cycling or improving: strategies that leave and come back, beside the master and panel scores
    for points in result.timelines:
        labels = [p.label for p in points]
        switches = sum(x != y for x, y in zip(labels, labels[1:]))
        last: dict[str, int] = {}
        returns = 0
        for g, name in enumerate(labels):
            returns += name in last and g - last[name] > AWAY
            last[name] = g
        s = SPECIES_NAMES[points[0].species] if points else "?"
        print(f"  timeline {s}: the champion's strategies change in {switches} of {len(labels) - 1} generations; "
              f"a strategy comes back after more than {AWAY} generations away {returns} times")
    third = max(1, len(result.ciao.generations) // 3)
    for k, s in enumerate(result.ciao.species):
        master, scores = result.master.scores[k], dict(zip(result.panel.species, result.panel.scores))[s]
        print(f"  {SPECIES_NAMES[s]} first third / last third of the analysed generations: master "
              f"{_mean(master[:third]):.3f} / {_mean(master[-third:]):.3f}, panel {_mean(scores[:third]):.3f} / "
              f"{_mean(scores[-third:]):.3f}")
    found = [x for x in result.adaptivity if x.adaptive]
    print(f"  adaptive champions (the cube moved {max(SHIFTS):g} m either way): {len(found)} of {len(result.adaptivity)}"
          + "".join(f"; {SPECIES_NAMES[x.species]} gen {x.generation} ({x.reached_moved}/{x.moved})" for x in found))
    return {name: min(v["first"] for v in by.values()) for name, by in summary.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", type=Path, nargs="+", help="run directories (complete or not)")
    parser.add_argument("--every", type=int, default=5, help="analyse the champions of every K-th generation")
    parser.add_argument("--workers", type=int, default=0, help="0: one per CPU")
    args = parser.parse_args()
    firsts = [report(path, args.every, args.workers) for path in args.runs]
    print(f"\n== over {len(firsts)} runs: in how many runs each strategy appears (and the first generations)")
    names = sorted({n for f in firsts for n in f}, key=lambda n: (-sum(n in f for f in firsts), n))
    for name in names:
        seen = [f[name] for f in firsts if name in f]
        print(f"  {name:<28} {len(seen)} of {len(firsts)}  first at generation {', '.join(map(str, seen))}")


if __name__ == "__main__":
    main()
