"""What a full run's champions did: each generation's champions of species A and B replayed
against each other, as the report shows them, with each side's behaviour (bestiary.trial.Behaviour).

    python studies/champions.py RUN [--every K]

A first look at what evolved (issue 27): the descriptors, and the strategies
`bestiary.analysis.strategy` names from them.
"""

from __future__ import annotations

import argparse

from bestiary import contest as C
from bestiary.analysis.strategy import strategies
from bestiary.evolution.run import open_run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run")
    parser.add_argument("--every", type=int, default=5)
    args = parser.parse_args()
    run = open_run(args.run)
    config = run.config.contest_config
    last = run.generations - 1
    shown = sorted({*range(0, last + 1, args.every), last})
    print(f"{args.run}: the champions of A and B, replayed against each other ({config.seconds:g} s)")
    print("gen side fitness distance  first touch  falling  fall  travel  reach  cube moved  touching opp  pushed  cover"
          "  strategies")
    for g in shown:
        r = C.contest(run.best(g, 0), run.best(g, 1), config)
        for k, b in enumerate(r.behaviour or (None, None)):
            if b is None:
                print(f"{g:3d}  {'AB'[k]}   {r.fitness[k]:6.3f}  (not scored: {r.ended}, {r.disqualified[k]})")
                continue
            touch = "-" if b.first_touch is None else f"{b.first_touch:5.2f} s"
            falling = "-" if b.falling_at_touch is None else ("yes" if b.falling_at_touch else "no")
            print(f"{g:3d}  {'AB'[k]}   {r.fitness[k]:6.3f}  {r.distance[k]:7.3f}  {touch:>11}  {falling:>7}  "
                  f"{b.fall:4.2f}  {b.travel:6.2f}  {b.reach:5.2f}  {b.cube_moved:10.2f}  {b.opponent_contact:10.2f} s  "
                  f"{b.opponent_pushed:6.2f}  {b.cover:5.0%}  {', '.join(strategies(b, r.distance[k]))}")


if __name__ == "__main__":
    main()
