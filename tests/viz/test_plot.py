"""The run's fitness plot: each species drawn in the colour its creatures have in the videos."""

from __future__ import annotations

import pytest
from matplotlib.colors import to_rgb

from bestiary.palette import CREATURE_RGBA
from bestiary.viz.plot import fitness_figure


def _metrics(species: int) -> list[dict]:
    return [{"generation": g, "best_fitness": [1.0 + 0.1 * s for s in range(species)],
             "best_distance": [0.5 - 0.1 * s for s in range(species)]} for g in range(3)]  # fmt: skip


def test_species_a_and_b_are_drawn_as_the_videos_draw_creatures_a_and_b():
    figure = fitness_figure(_metrics(2))
    for axes in figure.axes:
        lines = [line for line in axes.get_lines() if line.get_label().startswith("species")]
        assert [line.get_label() for line in lines] == ["species A", "species B"]
        for line, rgba in zip(lines, CREATURE_RGBA):
            assert to_rgb(line.get_color()) == pytest.approx(rgba[:3])


def test_more_species_get_distinct_colours_none_of_them_the_two_sides():
    figure = fitness_figure(_metrics(6))
    colours = [to_rgb(line.get_color()) for line in figure.axes[0].get_lines() if line.get_label().startswith("species")]
    assert len(set(colours)) == 6
    sides = {tuple(round(c, 6) for c in rgba[:3]) for rgba in CREATURE_RGBA}
    assert {tuple(round(c, 6) for c in colour) for colour in colours[2:]}.isdisjoint(sides)
