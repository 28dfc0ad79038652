"""Genome diagrams in the manner of the paper's Figures 3, 5 and 6, drawn with matplotlib.

`draw_genome(genome, path)` writes one picture (SVG or PNG, by the suffix) with three panels:

- morphology: the directed graph of nodes, each with its box dimensions, joint type, limits
  and recursive limit; each connection an arrow labelled with its index and face, dashed when
  it reflects (R), dotted when it is terminal-only (T); a self-loop is drawn as a loop.
- body: the developed tree of parts (what development grows from the graph): each part with
  its node, size and joint; mirrored parts purple.
- brain: per node a box holding the sensors it reads (its own, or its parent's or a child's,
  marked P and C, or a global neuron, G), its neurons (by function) and effectors (one per DOF); the global neurons
  in a box of their own; each input an arrow coloured by the sign of its weight (blue
  positive, red negative), as thick as its size, with the weight written on it; constants are
  small grey labels.

Layout is a tidy tree (the graph's breadth-first spanning tree for the morphology), with no
system package needed; when Graphviz's `dot` is on the PATH the morphology graph and body tree
are placed by it instead. In an SVG, text stays text (searchable), and every element is a
group whose id names it: node-N, connection-N-K, part-P, neuron-N-K, global-K, effector-N-D,
sensor-..., input-I (an arrow's label: its id and -label), so readers and tests find them by id.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from bestiary.genome.model import FACES, Genome, Input, Source, Where

FORMATS = (".svg", ".png")
PANELS = ("morphology", "body", "brain")
SENSOR_NAMES = (("θ0", "θ1", "θ2") + tuple(f"touch{f}" for f in FACES)
                + ("cube x", "cube y", "cube z", "opp. x", "opp. y", "opp. z"))  # fmt: skip
_BOX = {"boxstyle": "round,pad=0.3", "linewidth": 1.0}
_POSITIVE, _NEGATIVE = "#2c6fbb", "#c0392b"


class DiagramError(ValueError):
    """The picture cannot be written (unknown format)."""


def check_format(path: str | Path) -> Path:
    """`path` as a Path; DiagramError naming its suffix unless it is .svg or .png."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        what = f"'{path.suffix}' is not a picture format" if path.suffix else f"{path} has no suffix to say its format"
        raise DiagramError(f"{what} (use .svg or .png)")
    return path


def draw_genome(genome: Genome, path: str | Path, panels: Sequence[str] = PANELS, dpi: int = 110) -> Path:
    """Draw the genome's panels (any of PANELS, in that order) to `path` (.svg or .png)."""
    path = check_format(path)
    unknown = [p for p in panels if p not in PANELS]
    if unknown or not panels:
        raise DiagramError(f"panels: {unknown or list(panels)} are not among {', '.join(PANELS)}")
    import matplotlib

    figure = genome_figure(genome, panels)
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text in an SVG
        figure.savefig(path, format=path.suffix.lower()[1:], dpi=dpi, facecolor="white")
    return path


def genome_figure(genome: Genome, panels: Sequence[str] = PANELS):  # -> matplotlib.figure.Figure
    """A matplotlib Figure with the genome's panels stacked (see the module docstring)."""
    from matplotlib.figure import Figure  # no pyplot: no GUI backend, nothing global

    drawings = {"morphology": _morphology, "body": _body, "brain": _brain}
    charts = [drawings[p](genome) for p in PANELS if p in panels]
    inch = 0.95  # per chart unit: boxes of 8-point text fit the spacing of the layouts
    width = max(c.width for c in charts) + 1.6
    heights = [c.height + 1.9 for c in charts]
    scale = min(inch, 40.0 / width, 60.0 / sum(heights))  # within a page a viewer can open
    figure = Figure(figsize=(max(5.0, width * scale), sum(heights) * scale))
    axes = figure.subplots(len(charts), 1, gridspec_kw={"height_ratios": heights}, squeeze=False)[:, 0]
    for ax, chart in zip(axes, charts):
        chart.draw(ax)
    figure.tight_layout()
    return figure


# ---------------------------------------------------------------------------------------------
# A chart: labelled boxes and arrows at computed positions


@dataclass
class _Item:
    gid: str
    label: str
    x: float = 0.0
    y: float = 0.0
    colour: str = "#f4f1e8"
    hatch: str | None = None
    size: float = 8.0


@dataclass
class _Arrow:
    gid: str
    start: str
    end: str
    label: str = ""
    style: str = "solid"
    colour: str = "#333333"
    width: float = 1.2
    bend: float = 0.0
    at: float = 0.5  # where along the arrow its label sits (0 start, 1 end)


@dataclass
class _Group:
    """A frame drawn around some items (a node's part of the brain)."""

    gid: str
    title: str
    members: list[str] = field(default_factory=list)


@dataclass
class _Chart:
    title: str
    items: dict[str, _Item] = field(default_factory=dict)
    arrows: list[_Arrow] = field(default_factory=list)
    groups: list[_Group] = field(default_factory=list)

    def add(self, item: _Item) -> _Item:
        self.items[item.gid] = item
        return item

    @property
    def width(self) -> float:
        xs = [i.x for i in self.items.values()] or [0.0]
        return max(xs) - min(xs) + 1.0

    @property
    def height(self) -> float:
        ys = [i.y for i in self.items.values()] or [0.0]
        return max(ys) - min(ys) + 1.0

    def draw(self, ax) -> None:
        from matplotlib.patches import FancyArrowPatch, Rectangle

        ax.set_title(self.title, loc="left", fontsize=11, fontweight="bold")
        ax.set_axis_off()
        texts = {}
        for item in self.items.values():
            text = ax.text(item.x, item.y, item.label, ha="center", va="center", fontsize=item.size, zorder=3,
                           bbox={**_BOX, "facecolor": item.colour, "hatch": item.hatch, "edgecolor": "#555555"})
            text.set_gid(item.gid)
            texts[item.gid] = text
        for group in self.groups:
            members = [self.items[m] for m in group.members]
            left = min(m.x - _half_width(m) for m in members) - 0.15
            right = max(m.x + _half_width(m) for m in members) + 0.15
            xs, ys = [left], [m.y for m in members]
            frame = Rectangle((left, min(ys) - 0.4), right - left, max(ys) - min(ys) + 1.0,
                              fill=False, linestyle="-", edgecolor="#999999", linewidth=1.0, zorder=1)
            frame.set_gid(group.gid)
            ax.add_patch(frame)
            ax.text(left + 0.05, max(ys) + 0.5, group.title, ha="left", va="bottom", fontsize=8,
                    color="#555555", fontweight="bold")
        loops: dict[str, int] = {}
        for arrow in self.arrows:
            a, b = self.items[arrow.start], self.items[arrow.end]
            if arrow.start == arrow.end:  # a self-loop: out of the right side and back in, nested
                k = loops[a.gid] = loops.get(a.gid, -1) + 1
                edge, chord, reach = a.x + _half_width(a), 0.3 + 0.12 * k, 0.3 + 0.25 * k
                patch = FancyArrowPatch((edge, a.y + chord / 2), (edge, a.y - chord / 2),
                                        connectionstyle=f"arc3,rad={-4 * reach / chord}", arrowstyle="-|>",
                                        mutation_scale=10, color=arrow.colour, linestyle=arrow.style,
                                        linewidth=arrow.width, zorder=2)
                n = sum(1 for other in self.arrows if other.start == other.end == a.gid)
                middle = (edge + 0.3 + 0.25 * (n - 1) + 0.1, a.y + 0.25 * ((n - 1) / 2 - k))  # beside them all
            else:
                patch = FancyArrowPatch(posA=(a.x, a.y), posB=(b.x, b.y), patchA=texts[a.gid].get_bbox_patch(),
                                        patchB=texts[b.gid].get_bbox_patch(), arrowstyle="-|>", mutation_scale=10,
                                        connectionstyle=f"arc3,rad={arrow.bend}", color=arrow.colour,
                                        linestyle=arrow.style, linewidth=arrow.width, zorder=2, shrinkA=2, shrinkB=2)
                # the arc is a quadratic Bezier through matplotlib's arc3 control point
                control = (0.5 * (a.x + b.x) + arrow.bend * (b.y - a.y), 0.5 * (a.y + b.y) - arrow.bend * (b.x - a.x))
                t = arrow.at
                mx, my = ((1 - t) ** 2 * p + 2 * t * (1 - t) * c + t**2 * q
                          for p, c, q in zip((a.x, a.y), control, (b.x, b.y)))
                middle = (mx, my)
            patch.set_gid(arrow.gid)
            ax.add_patch(patch)
            if arrow.label:
                text = ax.text(*middle, arrow.label, fontsize=7, ha="left" if arrow.start == arrow.end else "center",
                               va="center", color=arrow.colour, zorder=4,
                               bbox={"boxstyle": "square,pad=0.1", "facecolor": "white", "edgecolor": "none",
                                     "alpha": 0.8})
                text.set_gid(f"{arrow.gid}-label")
        xs = [i.x for i in self.items.values()] or [0.0]
        ys = [i.y for i in self.items.values()] or [0.0]
        right = max(loops.values(), default=-1) + 1  # room for self-loops
        left = min((i.x - _half_width(i) for i in self.items.values()), default=0.0) - 0.4
        extent = max((i.x + _half_width(i) for i in self.items.values()), default=0.0) + 0.4
        ax.set_xlim(min(left, min(xs) - 0.8), max(extent, max(xs) + 0.8) + (0.25 * right + 1.4 if right else 0.0))
        ax.set_ylim(min(ys) - 0.8, max(ys) + 1.1)
        ax.set_aspect("equal", adjustable="box")  # arcs and their labels agree


def _half_width(item: _Item) -> float:
    """About half an item's box width in chart units (its longest line of text)."""
    return 0.034 * max(len(line) for line in item.label.splitlines()) * item.size / 8 + 0.12


def _tree_positions(parents: Sequence[int], spacing: float = 1.6, level: float = 1.4) -> list[tuple[float, float]]:
    """Tidy-tree positions of items given each one's parent (-1: a root): leaves side by side,
    a parent above the middle of its children, depth downwards."""
    children: list[list[int]] = [[] for _ in parents]
    for i, p in enumerate(parents):
        if p >= 0:
            children[p].append(i)
    x = [0.0] * len(parents)
    depth = [0] * len(parents)
    next_leaf = [0.0]

    def place(i: int, d: int) -> None:
        depth[i] = d
        for c in children[i]:
            place(c, d + 1)
        if children[i]:
            x[i] = 0.5 * (x[children[i][0]] + x[children[i][-1]])
        else:
            x[i] = next_leaf[0]
            next_leaf[0] += spacing

    for i, p in enumerate(parents):
        if p < 0:
            place(i, 0)
    return [(x[i], -level * depth[i]) for i in range(len(parents))]


def _dot_positions(names: Sequence[str], edges: Sequence[tuple[str, str]]) -> dict[str, tuple[float, float]] | None:
    """Graphviz's layout of the graph (in chart units), or None when `dot` is not installed or fails."""
    dot = shutil.which("dot")
    if dot is None:
        return None
    lines = ["digraph g {", "node [shape=box, width=1.2, height=0.7];"]
    lines += [f'"{n}";' for n in names] + [f'"{a}" -> "{b}";' for a, b in edges] + ["}"]
    try:
        out = subprocess.run([dot, "-Tplain"], input="\n".join(lines), capture_output=True, text=True,
                             timeout=30, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    found = {}
    for line in out.splitlines():
        words = line.split()
        if words[:1] == ["node"] and len(words) >= 4:
            found[words[1].strip('"')] = (float(words[2]) * 1.0, float(words[3]) * 1.0)
    return found if set(found) == set(names) else None


def _place(chart: _Chart, parents: Sequence[int], gids: Sequence[str], edges: Sequence[tuple[str, str]]) -> None:
    """Position a chart's items: `dot` when present, else the tidy tree of `parents`."""
    spots = _dot_positions(gids, edges)
    if spots is None:
        spots = dict(zip(gids, _tree_positions(parents)))
    for gid in gids:
        chart.items[gid].x, chart.items[gid].y = spots[gid]


# ---------------------------------------------------------------------------------------------
# The three panels


def _joint(joint, limits: Sequence[float]) -> str:
    if not limits:
        return joint.value
    return f"{joint.value} ±" + "/".join(f"{v:.2g}" for v in limits)


def _morphology(genome: Genome) -> _Chart:
    chart = _Chart("morphology: nodes and connections (R reflected, T terminal-only)")
    gids = [f"node-{i}" for i in range(len(genome.nodes))]
    for i, node in enumerate(genome.nodes):
        dims = " × ".join(f"{d:.2g}" for d in node.dimensions)
        chart.add(_Item(gids[i], f"node {i}{' (root)' if i == 0 else ''}\n{dims} m\n"
                                 f"{_joint(node.joint, node.limits)}\nrecursive limit {node.recursive_limit}"))
    parents = [-1] * len(genome.nodes)  # the breadth-first spanning tree from the root
    seen, queue = {0}, [0]
    while queue:
        i = queue.pop(0)
        for c in genome.nodes[i].connections:
            if c.child not in seen and 0 <= c.child < len(genome.nodes):
                seen.add(c.child)
                parents[c.child] = i
                queue.append(c.child)
    edges = []
    for i, node in enumerate(genome.nodes):
        count = {c.child: sum(d.child == c.child for d in node.connections) for c in node.connections}
        seen_pair: dict[int, int] = {}
        for k, c in enumerate(node.connections):
            marks = ("R" if c.reflection else "") + ("T" if c.terminal_only else "")
            label = f"c{k} {FACES[c.face]}" + (f" ×{c.scale:.2g}" if c.scale != 1.0 else "") + (f" {marks}" if marks else "")
            style = "dotted" if c.terminal_only else "dashed" if c.reflection else "solid"
            n = seen_pair[c.child] = seen_pair.get(c.child, -1) + 1  # parallel arrows fan out
            bend = 0.0 if c.child == i else 0.4 * (n - (count[c.child] - 1) / 2)
            at = 0.5 if count[c.child] < 2 else 0.35 + 0.3 * n / (count[c.child] - 1)  # labels staggered
            chart.arrows.append(_Arrow(f"connection-{i}-{k}", gids[i], gids[c.child], label, style, bend=bend,
                                       at=at))
            edges.append((gids[i], gids[c.child]))
    _place(chart, parents, gids, edges)
    return chart


def _body(genome: Genome) -> _Chart:
    from bestiary.develop.body import grow

    body = grow(genome)
    title = f"developed body: {len(body.parts)} parts" + (" (over the part bound: not viable)" if body.over_limit else "")
    chart = _Chart(title + " (purple: mirrored)")
    gids = [f"part-{p}" for p in range(len(body.parts))]
    for p, part in enumerate(body.parts):
        size = " × ".join(f"{s:.2g}" for s in part.size)
        joint = "root" if part.parent < 0 else _joint(part.joint, part.limits)
        chart.add(_Item(gids[p], f"part {p}: node {part.node}\n{size}\n{joint}" + ("\nmirrored" if part.mirrored else ""),
                        colour="#eadcf5" if part.mirrored else "#e8f0f8"))
        if part.parent >= 0:
            chart.arrows.append(_Arrow(f"part-edge-{p}", gids[part.parent], gids[p], f"c{part.connection}"))
    _place(chart, [p.parent for p in body.parts], gids, [(a.start, a.end) for a in chart.arrows])
    return chart


def _brain(genome: Genome) -> _Chart:
    """Per node (then the globals) a column: its inputs (sensors, ports) left, neurons in the
    middle, effectors right, stacked."""
    chart = _Chart("brain: sensors, neurons and effectors per node (P: the parent's, C: a child's, G: global)")
    column = 0.0

    def neuron_gid(node: int | None, k: int) -> str:
        return f"global-{k}" if node is None else f"neuron-{node}-{k}"

    pending: list[tuple[Input, str, int | None]] = []  # (input, the reader's gid, its node)
    owners = [(i, n.neurons, n.effectors) for i, n in enumerate(genome.nodes)] + [(None, genome.global_neurons, ())]
    for node, neurons, effectors in owners:
        if node is not None and not neurons and not effectors:
            continue
        if node is None and not neurons:
            continue
        group = _Group(f"brain-{'global' if node is None else f'node-{node}'}",
                       "global neurons" if node is None else f"node {node}")
        for k, neuron in enumerate(neurons):
            gid = neuron_gid(node, k)
            chart.add(_Item(gid, f"{'G' if node is None else 'n'}{k} {neuron.function.value}", x=column + 1.3,
                            y=-0.8 * k, colour="#fdf3d0"))
            group.members.append(gid)
            pending += [(inp, gid, node) for inp in neuron.inputs]
        for d, effector in enumerate(effectors):
            gid = f"effector-{node}-{d}"
            chart.add(_Item(gid, f"effector {d}", x=column + 2.6, y=-0.8 * d, colour="#e3f1e0"))
            group.members.append(gid)
            pending.append((effector, gid, node))
        chart.groups.append(group)
        chart.items[f"_column-{group.gid}"] = _Item(f"_column-{group.gid}", "", x=column)  # the inputs' column
        column += 4.0
    inputs_in: dict[str, int] = {}  # how many input items each column holds
    for inp, reader, node in pending:
        _wire(chart, inp, reader, node, inputs_in)
    for gid in [g for g in chart.items if g.startswith("_column-")]:
        del chart.items[gid]
    return chart


def _wire(chart: _Chart, inp: Input, reader: str, node: int | None, inputs_in: dict[str, int]) -> None:
    """The arrow of one input into `reader`, adding the sensor, port or constant it comes from."""
    group = next(g for g in chart.groups if reader in g.members)
    x0 = chart.items[f"_column-{group.gid}"].x

    def source_item(gid: str, label: str, colour: str) -> str:
        if gid not in chart.items:
            row = inputs_in.get(group.gid, 0)
            inputs_in[group.gid] = row + 1
            chart.add(_Item(gid, label, x=x0, y=-0.8 * row, colour=colour, size=7))
            group.members.append(gid)
        return gid

    w = inp.weight
    if inp.source is Source.CONSTANT:
        gid = source_item(f"constant-{reader}-{len(chart.arrows)}", f"{w:.3g}", "#eeeeee")
        chart.arrows.append(_Arrow(f"input-{len(chart.arrows)}", gid, reader, colour="#888888", width=0.8))
        return
    if inp.source is Source.GLOBAL:  # a port in the reader's box: long arrows across boxes mislead
        place = "global" if node is None else node
        exists = inp.index < sum(1 for g in chart.items if g.startswith("global-"))
        start = source_item(f"sensor-{place}-global-{inp.index}", f"G{inp.index}" + ("" if exists else " (none)"),
                            "#fdf3d0")
    else:
        what = (SENSOR_NAMES[inp.index] if inp.source is Source.SENSOR and 0 <= inp.index < len(SENSOR_NAMES)
                else f"n{inp.index}" if inp.source is Source.NEURON else f"sensor {inp.index}")
        if inp.where is Where.SELF and inp.source is Source.NEURON and node is not None:
            start = f"neuron-{node}-{inp.index}"
            if start not in chart.items:
                start = source_item(f"missing-{reader}-{inp.index}", f"n{inp.index} (none)", "#eeeeee")
        else:
            port = {Where.SELF: "", Where.PARENT: "P ", Where.CHILD: f"C{inp.connection} ",
                    Where.NODE: f"node {inp.node}#{inp.instance} "}[inp.where]
            key = f"{inp.where.value}-{inp.connection}-{inp.node}-{inp.instance}-{inp.source.value}-{inp.index}"
            place = "global" if node is None else node
            start = source_item(f"sensor-{place}-{key}", port + what,
                                "#dfe8f5" if inp.source is Source.SENSOR else "#fdf3d0")
    colour = _POSITIVE if w >= 0 else _NEGATIVE
    bend = 0.3 if chart.items[start].x == chart.items[reader].x else 0.0
    chart.arrows.append(_Arrow(f"input-{len(chart.arrows)}", start, reader, f"{w:.2g}", colour=colour,
                               width=0.6 + min(2.5, abs(w)), bend=bend))

