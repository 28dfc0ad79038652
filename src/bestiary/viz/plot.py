"""Plots of a run: the paper's Figure 8 (relative fitness of each species' best over the
generations) with a second panel of each species' best distance to the cube; for another task
(bestiary.tasks), its fitness and its own score (distance walked, distance swum).

Drawn on an Agg canvas directly (no pyplot), so plotting never touches a notebook's or
program's global matplotlib state and works without a display.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from bestiary.palette import species_colour

SPECIES_NAMES = "ABCDEFGHIJKLMNOP"


def fitness_figure(metrics: Sequence[Mapping[str, Any]], title: str | None = None, task: str = "cube") -> Figure:
    """A two-panel figure from Run.metrics: best fitness (the cube: relative, 0 to 2, ties at
    1) and best score (the cube: distance to the cube, metres; `task`'s own score otherwise)
    of every species, per generation."""
    from bestiary import tasks

    kind = tasks.get(task)
    figure = Figure(figsize=(8, 6.5), layout="constrained")
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, sharex=True)
    generations = [m["generation"] for m in metrics]
    species = len(metrics[0]["best_fitness"]) if metrics else 0
    for s in range(species):
        name = f"species {SPECIES_NAMES[s]}"
        colour = species_colour(s)  # as the videos draw its creatures
        top.plot(generations, [m["best_fitness"][s] for m in metrics], marker=".", label=name, color=colour)
        distance = [m["best_distance"][s] for m in metrics]
        bottom.plot(generations, [float("nan") if d is None else d for d in distance], marker=".", label=name,
                    color=colour)
    if kind.relative:  # 0 to 2, a tie at 1
        top.axhline(1.0, color="grey", linewidth=0.8, linestyle="--")
        top.set_ylim(0, 2)
    else:
        top.set_ylim(bottom=0)
    top.set_ylabel(f"{kind.fitness_label} of the best")
    top.set_title(title or "Best individual of each species")
    bottom.set_ylabel(f"best {kind.score_kind.title}")
    bottom.set_xlabel("generation")
    bottom.set_ylim(bottom=0)
    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    for axes in (top, bottom):
        axes.grid(alpha=0.3)
        if species:
            axes.legend(loc="best")
    return figure


def image_format(path: str | Path) -> str:
    """The image format matplotlib writes for `path`, from its suffix ("png", "svg", ...);
    ValueError naming the suffix and the formats there are if it names none."""
    formats = FigureCanvasAgg(Figure()).get_supported_filetypes()
    suffix = Path(path).suffix
    if suffix[1:].lower() not in formats:
        what = f"'{suffix}' is not an image format" if suffix else f"{path} has no suffix to say its image format"
        raise ValueError(f"{what} (use one of {', '.join('.' + f for f in sorted(formats))})")
    return suffix[1:].lower()


def plot_fitness(metrics: Sequence[Mapping[str, Any]], out: str | Path, title: str | None = None,
                 dpi: int = 120, format: str | None = None, task: str = "cube") -> Path:
    """Write `fitness_figure` (of the run's `task`) to an image file; the format is `format`, or
    else the suffix's (e.g. .png, .svg; see `image_format`)."""
    out = Path(out)
    fitness_figure(metrics, title, task).savefig(out, dpi=dpi, format=format or image_format(out))
    return out
