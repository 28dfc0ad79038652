"""Centimetre parts: how many a stored run's creatures had, and what not growing them saves (physics v13).

Up to physics version 12, development clamped a part that the genome's scales made smaller than
bounds.PART_SIZE.low (1 cm) in every edge up to a 1 cm cube, with its full joint and motor; since
version 13 such a part is not grown, nor anything below it (develop.body). For a stored run this
prints:

- per generation asked (`--generations`, default: the middle and the last), developing its viable
  members as version 12 did: the share of parts that are at the clamp in some edge / in every edge,
  that weigh under 10 g, and those light parts' share of the hinge DOFs;
- for `--pairs` distinct evolved pairs of its last generation, full 8 s contests of the same genomes
  developed as at version 12 and as now, interleaved in one process (order alternated per pair):
  CPU per contest, parts per contest and how many winners stay the same.

    python studies/centimetre.py --run RUN [--pairs 6] [--generations 50 99]
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1] / "benchmarks")]

from costlevers import distinct_pairs  # noqa: E402  (studies/costlevers.py)

from bestiary import contest as C  # noqa: E402
from bestiary.develop import body as B  # noqa: E402
from bestiary.develop import develop  # noqa: E402
from bestiary.evolution.run import open_run  # noqa: E402
from bestiary.genome import bounds  # noqa: E402
from bestiary.world.build import DENSITY  # noqa: E402

LIGHT = 0.010  # kg: a 2.15 cm cube
_PRUNE = B._too_small


@contextlib.contextmanager
def clamped() -> Iterator[None]:
    """Develop as physics version 12 did: parts under the smallest size clamped up, not dropped."""
    B._too_small = lambda node, scale: False
    try:
        yield
    finally:
        B._too_small = _PRUNE


def census(run: str, generations: list[int]) -> None:
    stored = open_run(run)
    low = bounds.PART_SIZE.low + 1e-12
    for g in generations or [stored.generations // 2, stored.generations - 1]:
        parts = dofs = some = every = light = light_dofs = 0
        with clamped():
            for r in stored.individuals(g):
                if not r["viable"]:
                    continue
                for part in develop(stored.genome(g, r["species"], r["idx"])).body.parts:
                    size = np.asarray(part.size)
                    k = len(part.joint_axes)
                    parts, dofs = parts + 1, dofs + k
                    some += bool((size <= low).any())
                    every += bool((size <= low).all())
                    if size.prod() * DENSITY < LIGHT:
                        light, light_dofs = light + 1, light_dofs + k
        print(f"  generation {g}: {parts} parts; at the 1 cm clamp in some edge {some / parts:.0%}, in every edge "
              f"{every / parts:.0%}; under {LIGHT * 1000:g} g {light / parts:.0%} of the parts, with "
              f"{light_dofs / max(1, dofs):.0%} of the hinge DOFs")  # fmt: skip


def cost(run: str, n: int) -> None:
    pairs = distinct_pairs(run, n, 0)
    config = C.ContestConfig(still_seconds=C.ContestConfig().seconds)  # full 8 s contests
    C.contest(*pairs[0], config)  # compile and load caches outside the timing
    names = ("as at v12 (clamped)", "as now (not grown)")
    cpu = dict.fromkeys(names, 0.0)
    parts = dict.fromkeys(names, 0)
    winner: dict[str, list[int]] = {k: [] for k in names}
    for i, (a, b) in enumerate(pairs):
        for name in names if i % 2 == 0 else names[::-1]:
            with clamped() if name == names[0] else contextlib.nullcontext():
                gc.collect()
                t = time.process_time()
                r = C.contest(a, b, config)
                cpu[name] += time.process_time() - t
                parts[name] += len(develop(a).body.parts) + len(develop(b).body.parts)
            winner[name].append(int(np.sign(r.fitness[0] - r.fitness[1])))
    for name in names:
        print(f"  {name:20s} {cpu[name] / len(pairs) * 1000:6.0f} ms CPU a contest, {parts[name] / len(pairs):5.1f} parts a contest")
    same = sum(x == y for x, y in zip(*winner.values()))
    print(f"  CPU now / at v12: {cpu[names[1]] / cpu[names[0]]:.3f}; the same winner in {same} of {len(pairs)} pairs")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", required=True)
    p.add_argument("--pairs", type=int, default=6)
    p.add_argument("--generations", type=int, nargs="*", default=[])
    args = p.parse_args()
    print(f"{args.run}: its viable members developed as at v12")
    census(args.run, args.generations)
    if args.pairs:
        print(f"{args.pairs} distinct evolved pairs of its last generation, full 8 s contests, interleaved")
        cost(args.run, args.pairs)


if __name__ == "__main__":
    main()
