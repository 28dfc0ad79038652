"""Figures of tournaments and analyses: fitness heatmaps, score curves, the dominance staircase and
the strategy timeline.

Drawn on Agg canvases directly (no pyplot), like `bestiary.viz.plot`: no global matplotlib
state, no display needed. Each function writes one image and returns its path; the format is
the path's suffix.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from bestiary.viz.plot import image_format

_ANNOTATE_UP_TO = 16  # cells per side written into a heatmap
_DPI = 120


def _figure(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _save(figure: Figure, out: str | Path) -> Path:
    out = Path(out)
    figure.savefig(out, dpi=_DPI, format=image_format(out))
    return out


def heatmap(matrix: Sequence[Sequence[float | None]], rows: Sequence[str], columns: Sequence[str],
            out: str | Path, title: str, xlabel: str = "", ylabel: str = "",
            colorbar: str = "mean fitness of the row (1 = even)") -> Path:
    """A fitness matrix (0 to 2, centred on 1, missing cells blank) as a red-blue heatmap."""
    values = [[float("nan") if v is None else v for v in row] for row in matrix]
    size = max(len(rows), len(columns))
    side = min(4.0 + 0.35 * size, 16.0)
    figure = _figure(side + 1.5, side)
    axes = figure.subplots()
    image = axes.imshow(values, cmap="RdBu", vmin=0.0, vmax=2.0, origin="lower" if ylabel else "upper",
                        aspect="auto", interpolation="nearest")
    figure.colorbar(image, ax=axes, label=colorbar)
    if size <= 40:
        axes.set_xticks(range(len(columns)), list(columns), rotation=90 if len(columns) > 6 else 0)
        axes.set_yticks(range(len(rows)), list(rows))
    if size <= _ANNOTATE_UP_TO:
        for i, row in enumerate(values):
            for j, v in enumerate(row):
                if not math.isnan(v):
                    axes.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7,
                              color="white" if abs(v - 1.0) > 0.6 else "black")
    axes.set_title(title)
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel)
    return _save(figure, out)


def curves(x: Sequence[int], series: Mapping[str, Sequence[float]], out: str | Path, title: str,
           ylabel: str, even: float | None = 1.0) -> Path:
    """One line per named series against generation (a dashed line at `even`, if given)."""
    figure = _figure(8.0, 4.5)
    axes = figure.subplots()
    for name, ys in series.items():
        axes.plot(list(x), list(ys), marker=".", label=name)
    if even is not None:
        axes.axhline(even, color="grey", linewidth=0.8, linestyle="--")
    axes.set_ylim(0.0, 2.0)
    axes.set_xlabel("generation")
    axes.set_ylabel(ylabel)
    axes.set_title(title)
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.grid(alpha=0.3)
    if series:
        axes.legend(loc="best")
    return _save(figure, out)


def staircase(levels: Sequence[tuple[int, int, str]], last_generation: int, out: str | Path,
              title: str) -> Path:
    """The dominance staircase: levels (level, generation, species name) as steps over generations."""
    figure = _figure(8.0, 4.5)
    axes = figure.subplots()
    if levels:
        xs = [g for _, g, _ in levels] + [max(last_generation, levels[-1][1])]
        ys = [lv for lv, _, _ in levels] + [levels[-1][0]]
        axes.step(xs, ys, where="post", color="black", linewidth=1.2)
        for name in dict.fromkeys(s for _, _, s in levels):
            points = [(g, lv) for lv, g, s in levels if s == name]
            axes.plot([g for g, _ in points], [lv for _, lv in points], "o", label=f"species {name}")
        axes.legend(loc="lower right")
    axes.set_xlim(left=0, right=max(last_generation, 1))
    axes.set_ylim(0, (levels[-1][0] if levels else 0) + 1)
    axes.set_xlabel("generation")
    axes.set_ylabel("dominance level")
    axes.set_title(title)
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.yaxis.set_major_locator(MaxNLocator(integer=True))
    axes.grid(alpha=0.3)
    return _save(figure, out)


def timeline(series: Mapping[str, Sequence[tuple[int, Sequence[str]]]], leads: Sequence[tuple[int, str]],
             out: str | Path, title: str) -> Path:
    """Strategies by generation: one row per strategy, a mark for each generation in which a
    species' champion showed it (species side by side within a row), and the lead changes as
    vertical lines in the colour of the species that took the lead."""
    names = list(dict.fromkeys(n for points in series.values() for _, labels in points for n in labels))
    figure = _figure(9.0, 1.2 + 0.42 * max(1, len(names)))
    axes = figure.subplots()
    colours = {s: f"C{k}" for k, s in enumerate(series)}
    offset = 0.32 / max(1, len(series) - 1) if len(series) > 1 else 0.0
    last = 0
    for k, (species, points) in enumerate(series.items()):
        xs, ys = [], []
        for g, labels in points:
            last = max(last, g)
            for n in labels:
                xs.append(g)
                ys.append(names.index(n) + (k - (len(series) - 1) / 2) * offset)
        axes.plot(xs, ys, "s", markersize=3.5, color=colours[species], label=f"species {species}")
    for g, species in leads:
        axes.axvline(g, color=colours.get(species, "grey"), linewidth=0.8, alpha=0.5)
    axes.set_yticks(range(len(names)), names)
    axes.set_ylim(-0.6, max(0, len(names) - 1) + 0.6)
    axes.set_xlim(-0.5, max(last, 1) + 0.5)
    axes.invert_yaxis()
    axes.set_xlabel("generation (vertical lines: the lead changes to that species)")
    axes.set_title(title)
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.grid(alpha=0.3, axis="x")
    if series:
        axes.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    return _save(figure, out)
