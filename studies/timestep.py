"""The cost of the timestep on evolved creatures: CPU per simulated second of the same contests
at each timestep, interleaved in one process (the order turned every round), as ratios against
the first timestep given.

    python studies/timestep.py --run RUN [--pairs 10] [--rounds 3] [--timesteps 0.003 0.004]

The pairs are `contest.evolved_pairs` of the run's last generation; contests run as a run plays
them (early stop included), so each timestep's own results decide how long they last.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1] / "benchmarks")]

from contest import evolved_pairs  # noqa: E402  (benchmarks/contest.py)

from bestiary import contest as C  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, help="a stored run whose last generation supplies the pairs")
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--timesteps", type=float, nargs="+", default=[0.003, 0.004], help="s")
    args = parser.parse_args()
    pairs = evolved_pairs(args.run, args.pairs, 0)
    configs = [C.ContestConfig(timestep=dt) for dt in args.timesteps]
    for config in configs:  # warm: compiled code, caches
        C.contest(*pairs[0], config)
    print(f"{len(pairs)} evolved pairs of {args.run}; CPU per simulated second against {args.timesteps[0] * 1e3:g} ms")
    for r in range(args.rounds):
        order = configs if r % 2 == 0 else configs[::-1]
        rate = {}
        for config in order:
            t, simulated, steps = time.process_time(), 0.0, 0
            for a, b in pairs:
                result = C.contest(a, b, config)
                simulated, steps = simulated + result.sim_time, steps + result.steps
            rate[config.timestep] = ((time.process_time() - t) / simulated, simulated, steps)
        base = rate[args.timesteps[0]][0]
        print(f"  round {r + 1}: " + "; ".join(
            f"{dt * 1e3:g} ms x{rate[dt][0] / base:.3f} ({rate[dt][0] * 1e3:.1f} ms CPU per simulated s, "
            f"{rate[dt][1]:.0f} s in {rate[dt][2]} steps)" for dt in args.timesteps), flush=True)


if __name__ == "__main__":
    main()
