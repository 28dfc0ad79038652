"""`bestiary genome random|show|check`: make, inspect and check genome files."""

from __future__ import annotations

import secrets
from contextlib import nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.tree import Tree

from bestiary.commands import common
from bestiary.genome.model import FACES, SENSORS_PER_PART, Genome, Input, JointType, Source, Where
from bestiary.genome.validate import GenomeError

if TYPE_CHECKING:
    from bestiary.develop.phenotype import Phenotype
    from bestiary.genome.random import RandomSize

group = typer.Typer(help="Make, inspect and check genome files (JSON).", no_args_is_help=True)

_SENSOR_NAMES = (
    ("angle-0", "angle-1", "angle-2")
    + tuple(f"contact{f}" for f in FACES)
    + ("cube-x", "cube-y", "cube-z", "opponent-x", "opponent-y", "opponent-z")
)
assert len(_SENSOR_NAMES) == SENSORS_PER_PART

GenomePath = Annotated[Path, typer.Argument(help='A genome JSON file, or "example:NAME" (see '
                                            '`bestiary genome examples`).', show_default=False)]


def register(app: typer.Typer) -> None:
    """Add this group's commands to the CLI."""
    app.add_typer(group, name="genome")


def _span(text: str, option: str) -> tuple[int, int]:
    """Parse "MIN:MAX" or "N" (meaning N:N) into an inclusive range."""
    try:
        parts = [int(p) for p in text.split(":")]
    except ValueError:
        parts = []
    if len(parts) == 1:
        parts *= 2
    if len(parts) != 2:
        raise typer.BadParameter(f"{text!r} is not MIN:MAX or N (integers)", param_hint=option)
    return parts[0], parts[1]


SEED_RANGE = (0, 2**63 - 1)


@group.command("random")
def random_command(
    seed: Annotated[Optional[int], typer.Option(help="Random seed, 0 to 2^63-1; a fresh one is drawn "
                                                "and printed if left out.")] = None,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="File to write; "
                                                   "standard output if left out.")] = None,
    viable: Annotated[bool, typer.Option("--viable", help="Keep drawing from the seed until the "
                                         "creature is viable (can compete).")] = False,
    tries: Annotated[int, typer.Option(help="With --viable: give up after this many draws.")] = 100,
    nodes: Annotated[str, typer.Option(help="Morphology nodes, MIN:MAX or N.")] = "1:4",
    connections: Annotated[str, typer.Option(help="Connections per node, MIN:MAX or N.")] = "0:3",
    neurons: Annotated[str, typer.Option(help="Neurons per node, MIN:MAX or N.")] = "0:3",
    global_neurons: Annotated[str, typer.Option(help="Global neurons, MIN:MAX or N.")] = "0:2",
    recursive_limit: Annotated[str, typer.Option(help="Each node's recursive limit, MIN:MAX or N.")] = "1:3",
) -> None:
    """Write a random valid genome and say whether it is viable (the same seed and sizes always
    give the same genome).

    With --viable, genomes are drawn one after another from the seed's random stream until one
    is viable; the output says which draw it was. Exit status 1 if none is within --tries.
    The genome is data (standard output, or --output); the seed and the verdict are a note on
    standard error.
    """
    from bestiary.checks import Invalid
    from bestiary.genome.io import dumps, save
    from bestiary.genome.random import RandomSize

    try:
        size = RandomSize(nodes=_span(nodes, "--nodes"), connections=_span(connections, "--connections"),
                          neurons=_span(neurons, "--neurons"),
                          global_neurons=_span(global_neurons, "--global-neurons"),
                          recursive_limit=_span(recursive_limit, "--recursive-limit"))
    except Invalid as e:
        field, message = e.problems[0]
        raise typer.BadParameter(message, param_hint="--" + field.replace("_", "-")) from None
    if seed is not None and not SEED_RANGE[0] <= seed <= SEED_RANGE[1]:
        raise typer.BadParameter(f"{seed} is outside [0, 2^63-1]", param_hint="--seed")
    if not 1 <= tries <= 100_000:
        raise typer.BadParameter(f"{tries} is outside [1, 100000]", param_hint="--tries")
    if seed is None:
        seed = secrets.randbelow(2**31)
    with common.OutputFile(output, "--output") if output is not None else nullcontext() as target:
        genome, verdict = _draw(seed, size, tries if viable else None)
        if target is None:
            typer.echo(dumps(genome))
            common.note(f"seed {seed} ({verdict})")
            return
        target.write(lambda path: save(genome, path))
    common.note(f"wrote {output} (seed {seed}, {_counts(genome)}; {verdict})")


def _draw(seed: int, size: RandomSize, tries: int | None) -> tuple[Genome, str]:
    """(the genome, its verdict): the seed's first genome, or with `tries` the first viable one
    among that many draws from the seed's stream (none is a one-line error, exit status 1)."""
    import numpy as np

    from bestiary.genome.random import random_genome

    rng = np.random.default_rng(seed)
    for draw in range(1, (tries or 1) + 1):  # noqa: B007 (the last draw is reported after the loop)
        genome = random_genome(rng, size)
        parts, reason = _viability(genome)
        if reason is None or tries is None:
            break
    else:
        raise common.fail(f"no viable creature in {_count(draw, 'draw')} from seed {seed} (the last: "
                          f"{parts}, {reason}); try another --seed, more --tries or smaller sizes")
    verdict = f"{parts}, " + ("viable" if reason is None else f"not viable: {reason}")
    return genome, verdict + (f", draw {draw}" if tries is not None else "")


def _viability(genome: Genome) -> tuple[str, str | None]:
    """(how many parts it grows, None if it is viable else why not)."""
    from bestiary.contest import viability
    from bestiary.develop import develop
    from bestiary.genome.bounds import MAX_PARTS

    phenotype = develop(genome)
    body = phenotype.body
    parts = f"more than {MAX_PARTS} parts" if body.over_limit else _count(len(body.parts), "part")
    return parts, viability(phenotype)


@group.command("examples")
def examples_command() -> None:
    """List the example genomes shipped with Bestiary: use "example:NAME" wherever a genome
    file is asked for (e.g. `bestiary contest example:reacher example:worm`)."""
    from bestiary.develop import develop
    from bestiary.examples import DESCRIPTIONS
    from bestiary.genome.io import EXAMPLE_PREFIX, example_names, load

    rows = []
    for name in example_names():
        body = develop(load(EXAMPLE_PREFIX + name)).body
        joints = sorted({p.joint.value for p in body.parts[1:]}, key=[j.value for j in JointType].index)
        shape = f"{_count(len(body.parts), 'part')}, {_count(body.dofs, 'DOF')}"
        rows.append((EXAMPLE_PREFIX + name, shape + (f" ({', '.join(joints)})" if joints else ""),
                     DESCRIPTIONS.get(name, "")))
    widths = [max(len(r[k]) for r in rows) for k in range(2)]
    for row in rows:
        typer.echo(f"{row[0]:<{widths[0]}}  {row[1]:<{widths[1]}}  {row[2]}".rstrip())


@group.command("check")
def check_command(path: GenomePath) -> None:
    """Check a genome file: print "ok" and exit 0, or print every error (one per line) and exit 1."""
    genome = load_or_exit(path, err=False)
    typer.echo(f"ok: {_counts(genome)}")


@group.command("show")
def show_command(
    path: GenomePath,
    develop: Annotated[bool, typer.Option(help="Also develop the genome and show the body.")] = True,
) -> None:
    """Summarise a genome: nodes, connections, global neurons and the developed body."""
    genome = load_or_exit(path, err=True)
    console = common.console()  # on a pipe, tables are as wide as they need: nothing wraps or is cut
    console.print(f"[bold]{escape(str(path))}[/bold]: {_counts(genome)}")
    console.print(_nodes_table(genome))
    if any(n.connections for n in genome.nodes):
        console.print(_connections_table(genome))
    if genome.global_neurons:
        console.print(_global_table(genome))
    else:
        console.print("no global neurons")
    if develop:
        _show_development(console, genome)


def _table(title: str, columns: tuple[str, ...], right: tuple[str, ...] = ()) -> Table:
    """A table whose headers and cells fold instead of being cut short with an ellipsis."""
    table = Table(title=title)
    for column in columns:
        table.add_column(column, justify="right" if column in right else "left", overflow="fold")
    return table


def load_or_exit(path: Path, err: bool) -> Genome:
    """Load a genome file or "example:NAME", or print every problem (one per line) and exit
    with status 1: as `error: PATH: problem` lines on standard error when `err` (a command
    that needed the genome), as `PATH: problem` lines on standard output otherwise (`check`,
    whose report they are)."""
    from bestiary.genome.io import MAX_ERRORS, load

    try:
        return load(path)
    except GenomeError as e:
        # a count first when there are several; beyond MAX_ERRORS, the last line counts the rest
        lines = [f"{path}: {len(e.errors)} errors"] if 1 < len(e.errors) <= MAX_ERRORS else []
        lines += [m if m.startswith(f"{path}:") else f"{path}: {m}" for m in e.errors]
    if not err:
        for line in lines:
            typer.echo(line)
        raise typer.Exit(common.EXIT_FAILURE)
    for line in lines[:-1]:
        common.error(line)
    raise common.fail(lines[-1])


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _counts(genome: Genome) -> str:
    n_neurons = sum(len(n.neurons) for n in genome.nodes)
    n_connections = sum(len(n.connections) for n in genome.nodes)
    return ", ".join((_count(len(genome.nodes), "node"), _count(n_connections, "connection"),
                      _count(n_neurons, "neuron"), _count(len(genome.global_neurons), "global neuron")))


def _numbers(values: tuple[float, ...], unit: str = "") -> str:
    return "(" + ", ".join(f"{v:.3g}" for v in values) + ")" + unit if values else "-"


def _nodes_table(genome: Genome) -> Table:
    table = _table("nodes", ("node", "dimensions m", "joint", "DOFs", "limits rad", "rec. limit",
                             "neurons", "effectors", "connections"), right=("node", "DOFs", "rec. limit"))
    for i, node in enumerate(genome.nodes):
        table.add_row(str(i) + (" root" if i == 0 else ""),
                      " x ".join(f"{d:.3g}" for d in node.dimensions),
                      node.joint.value, str(node.joint.dofs), escape(_numbers(node.limits)),
                      str(node.recursive_limit),
                      escape(_functions(node.neurons)),
                      escape(", ".join(describe_input(e) for e in node.effectors) or "-"),
                      str(len(node.connections)))
    return table


def _functions(neurons: tuple) -> str:
    return f"{len(neurons)}: " + ", ".join(n.function.value for n in neurons) if neurons else "0"


def _connections_table(genome: Genome) -> Table:
    table = _table("connections", ("from", "#", "child", "face", "position", "orientation rad", "scale",
                                   "reflection", "terminal-only"))
    for i, node in enumerate(genome.nodes):
        for k, c in enumerate(node.connections):
            table.add_row(str(i), str(k), str(c.child), FACES[c.face], escape(_numbers(c.position)),
                          escape(_numbers(c.orientation)), f"{c.scale:.3g}",
                          "yes" if c.reflection else "no", "yes" if c.terminal_only else "no")
    return table


def _global_table(genome: Genome) -> Table:
    table = _table("global neurons", ("#", "function", "inputs"), right=("#",))
    for i, neuron in enumerate(genome.global_neurons):
        table.add_row(str(i), neuron.function.value,
                      escape(", ".join(describe_input(x) for x in neuron.inputs)))
    return table


def describe_input(inp: Input) -> str:
    """A short human-readable form of an input, e.g. "0.5*sensor contact+x@self"."""
    weight = f"{inp.weight:.3g}"
    if inp.source is Source.CONSTANT:
        return weight
    if inp.source is Source.GLOBAL:
        return f"{weight}*global {inp.index}"
    what = (f"sensor {_SENSOR_NAMES[inp.index]}" if inp.source is Source.SENSOR
            and 0 <= inp.index < len(_SENSOR_NAMES) else f"{inp.source.value} {inp.index}")
    if inp.where is Where.CHILD:
        where = f"child[{inp.connection}]"
    elif inp.where is Where.NODE:
        where = f"node {inp.node}#{inp.instance}"
    else:
        where = inp.where.value
    return f"{weight}*{what}@{where}"


def _show_development(console: Console, genome: Genome) -> None:
    from bestiary.develop import develop

    phenotype: Phenotype = develop(genome)
    body = phenotype.body
    bound = "[red]yes: over the bound, not viable[/red]" if body.over_limit else "no"
    console.print(f"developed: {_count(len(body.parts), 'part')}, {_count(body.dofs, 'DOF')}, "
                  f"{_count(phenotype.wiring.n_neurons, 'neuron')}; over the part bound: {bound}")
    console.print(_body_tree(phenotype))


def _body_tree(phenotype: Phenotype) -> Tree:
    parts = phenotype.body.parts
    branches: list[Tree] = []
    root = Tree(_part_label(0, phenotype))
    branches.append(root)
    for i, part in enumerate(parts[1:], start=1):
        branches.append(branches[part.parent].add(_part_label(i, phenotype)))
    return root


def _part_label(i: int, phenotype: Phenotype) -> str:
    part = phenotype.body.parts[i]
    size = " x ".join(f"{s:.3g}" for s in part.size)
    joint = "root" if part.parent < 0 else f"{part.joint.value} via connection {part.connection}"
    mirrored = ", mirrored" if part.mirrored else ""
    return escape(f"part {i}: node {part.node}, {size} m, {joint}{mirrored}")


@group.command("draw")
def draw_command(
    path: GenomePath,
    output: Annotated[Path, typer.Option("--output", "-o", help="The picture to write: .svg or .png.")],
    panels: Annotated[str, typer.Option(help="Which panels, comma-separated: morphology, body, brain.")]
    = "morphology,body,brain",
) -> None:
    """Draw a genome as the paper's Figures 3, 5 and 6 do: its morphology graph, the body it
    develops into and its brain (neurons by part, sensors, effectors, weights)."""
    from bestiary.viz.diagram import PANELS, DiagramError, check_format, draw_genome

    chosen = tuple(p.strip() for p in panels.split(",") if p.strip())
    if not chosen or any(p not in PANELS for p in chosen):
        raise typer.BadParameter(f"{panels!r} is not a comma-separated choice of {', '.join(PANELS)}",
                                 param_hint="--panels")
    try:
        check_format(output)
    except DiagramError as e:
        raise typer.BadParameter(str(e), param_hint="--output") from None
    genome = load_or_exit(path, err=True)
    with common.OutputFile(output, "--output") as target:
        target.write(lambda partial: draw_genome(genome, partial, chosen))
    common.note(f"wrote {output}")
