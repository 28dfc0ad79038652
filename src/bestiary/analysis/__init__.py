"""Judging what evolved: the tournament of champions and the arms-race analyses (issue 10).

This layer comes after evolution: it reads run directories and plays contests between fixed
creatures through the evaluators evolution uses, with every result cached in a SQLite file.

    from bestiary import analysis
    result = analysis.tournament(["example:worm", "example:reacher", "runs/demo"])
    everything = analysis.analyze("runs/demo")     # CIAO, master, dominance, panel, strategies

- `referee`: plays pairs from both sides and every start, through the cache (`Referee`).
- `rating`: Bradley–Terry ratings with standard errors.
- `tournament`: entrants from files, examples and runs; the round robin and its standings.
- `arms`: CIAO matrix, master tournament, dominance tournament, reference panel, `analyze`.
- `figures`: the heatmaps and curves they draw.
- `strategy`: the paper's names for what a creature did in a contest (rules over its behaviour).
- `timeline`: each species' champions' strategies by generation, and the lead changes (what beat what).
"""

from bestiary.analysis.arms import (
    Analysis,
    Ciao,
    Level,
    Master,
    Panel,
    analyze,
    ciao,
    dominance,
    dominance_levels,
    master,
    panel,
)
from bestiary.analysis.rating import bradley_terry
from bestiary.analysis.referee import Record, Referee
from bestiary.analysis.tournament import Entrant, Standing, TournamentResult, entrants, tournament

__all__ = [
    "Analysis", "Ciao", "Entrant", "Level", "Master", "Panel", "Record", "Referee", "Standing",
    "TournamentResult", "analyze", "bradley_terry", "ciao", "dominance", "dominance_levels", "entrants",
    "master", "panel", "tournament",
]
