"""The colours a user sees for each side: creature a (and species A) red, creature b (species B)
blue. One home for the MuJoCo models (world.build), the run's plots (viz.plot) and so the
videos, the viewer and the report's replay, so that a species looks the same in every view."""

from __future__ import annotations

CREATURE_RGBA = ((0.85, 0.35, 0.25, 1.0), (0.25, 0.45, 0.85, 1.0))  # a: red, b: blue
# species beyond the second (a run of more than two): matplotlib's cycle without its blue and red
_MORE = ("C2", "C4", "C1", "C5", "C6", "C8", "C9", "C7")


def species_colour(species: int) -> tuple[float, float, float] | str:
    """The plot colour of species `species` (0 is A): the two contest sides' colours first."""
    if species < len(CREATURE_RGBA):
        red, green, blue, _ = CREATURE_RGBA[species]
        return (red, green, blue)
    return _MORE[(species - len(CREATURE_RGBA)) % len(_MORE)]
