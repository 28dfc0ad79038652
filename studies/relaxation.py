"""Relaxation's passive energy guard on the genomes of stored runs: how close honest creatures
come to it, and whether the genomes it once disqualified now pass (physics version 10).

For each run, two sets of genomes, each relaxed alone as `contest.prepare` does (repel, then
relaxation, under today's default contest settings):
- victims: every distinct genome the run's relaxation disqualified as "passive creature gained
  energy" (under the physics the run was made with);
- sample: the distinct viable genomes of every tenth generation, one member in five.
Per set: how many the guard disqualifies now, and the largest energy gain beyond the honest
forces' work (`Ticker.balance_peak`, J/kg) against `passive_tolerance`.

    python studies/relaxation.py RUN [RUN ...]
"""

from __future__ import annotations

import argparse
import collections
from pathlib import Path

import numpy as np

from bestiary import contest as C
from bestiary.genome import io
from bestiary.store import Store, StoreError
from bestiary.world import guards

_VICTIMS = "SELECT DISTINCT genome FROM individuals WHERE reason = ?"
_SAMPLE = "SELECT DISTINCT genome FROM individuals WHERE viable = 1 AND generation % 10 = 0 AND idx % 5 = 0"


def relax(text: str, config: C.ContestConfig) -> tuple[str | None, float] | None:
    """(the relaxation's reason or None, its peak gain in J/kg), or None when the genome does not
    reach relaxation (not viable). The preparation is `contest`'s own, its relaxation's peak read
    from the ticker as it ends."""
    peaks: list[float] = []
    saved = C.World.relax

    def relax_(world: C.World, config: C.ContestConfig, budget) -> list[str | None]:
        reasons = saved(world, config, budget)
        peaks.append(world.ticker.balance_peak())
        return reasons

    C.World.relax = relax_
    try:
        prepared = C.prepare(io.loads(text), config)
    finally:
        C.World.relax = saved
    return (prepared.reason, peaks[0]) if peaks else None


def report(name: str, texts: list[str], config: C.ContestConfig) -> None:
    relaxed = [r for r in (relax(t, config) for t in texts) if r is not None]
    if not relaxed:
        print(f"  {name}: none reach relaxation")
        return
    reasons = collections.Counter(r for r, _ in relaxed)
    peaks = np.array([p for _, p in relaxed])
    caught = sum(n for r, n in reasons.items() if r)
    print(f"  {name}: {len(relaxed)} relaxed, {caught} disqualified{f' {dict(reasons)}' if caught else ''}; "
          f"peak gain beyond the honest work, J/kg: max {peaks.max():.4f}, 99th percentile "
          f"{np.quantile(peaks, 0.99):.4f}, median {np.median(peaks):.5f} "
          f"(tolerance {config.guard.passive_tolerance})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", type=Path, nargs="+")
    args = parser.parse_args()
    for path in args.runs:
        try:
            store = Store.open(path)  # read-only
        except StoreError as e:
            parser.error(str(e))
        config = C.ContestConfig()
        print(f"{path}:")
        victims = [r["genome"] for r in store.query(_VICTIMS, (guards.reason(guards.PASSIVE_LEAK),))]
        report("victims", victims, config)
        report("sample", [r["genome"] for r in store.query(_SAMPLE)], config)


if __name__ == "__main__":
    main()
