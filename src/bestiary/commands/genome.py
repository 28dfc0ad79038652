"""`bestiary genome random|show|check`: make, inspect and check genome files."""

from __future__ import annotations

import secrets
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.tree import Tree

from bestiary.genome.model import FACES, SENSORS_PER_PART, Genome, Input, Source, Where
from bestiary.genome.validate import GenomeError

if TYPE_CHECKING:
    from bestiary.develop.phenotype import Phenotype

group = typer.Typer(help="Make, inspect and check genome files (JSON).", no_args_is_help=True)

_SENSOR_NAMES = (
    ("angle-0", "angle-1", "angle-2")
    + tuple(f"contact{f}" for f in FACES)
    + ("cube-x", "cube-y", "cube-z", "opponent-x", "opponent-y", "opponent-z")
)
assert len(_SENSOR_NAMES) == SENSORS_PER_PART

GenomePath = Annotated[Path, typer.Argument(help="A genome JSON file.", show_default=False)]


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


@group.command("random")
def random_command(
    seed: Annotated[Optional[int], typer.Option(help="Random seed; a fresh one is drawn and "
                                                "printed if left out.")] = None,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="File to write; "
                                                   "standard output if left out.")] = None,
    nodes: Annotated[str, typer.Option(help="Morphology nodes, MIN:MAX or N.")] = "1:4",
    connections: Annotated[str, typer.Option(help="Connections per node, MIN:MAX or N.")] = "0:3",
    neurons: Annotated[str, typer.Option(help="Neurons per node, MIN:MAX or N.")] = "0:3",
    global_neurons: Annotated[str, typer.Option(help="Global neurons, MIN:MAX or N.")] = "0:2",
    recursive_limit: Annotated[str, typer.Option(help="Each node's recursive limit, MIN:MAX or N.")] = "1:3",
) -> None:
    """Write a random valid genome (the same seed and sizes always give the same genome)."""
    import numpy as np

    from bestiary.genome.io import dumps, save
    from bestiary.genome.random import RandomSize, random_genome

    try:
        size = RandomSize(nodes=_span(nodes, "--nodes"), connections=_span(connections, "--connections"),
                          neurons=_span(neurons, "--neurons"),
                          global_neurons=_span(global_neurons, "--global-neurons"),
                          recursive_limit=_span(recursive_limit, "--recursive-limit"))
    except ValueError as e:  # "RandomSize.<field>: ..." names the option
        field = str(e).split(":", 1)[0].removeprefix("RandomSize.")
        raise typer.BadParameter(str(e).split(": ", 1)[-1], param_hint="--" + field.replace("_", "-")) from None
    if seed is None:
        seed = secrets.randbelow(2**31)
    genome = random_genome(np.random.default_rng(seed), size)
    if output is None:
        typer.echo(dumps(genome))
        typer.echo(f"seed {seed}", err=True)
        return
    try:
        save(genome, output)
    except OSError as e:
        typer.echo(f"error: cannot write {output}: {e.strerror or e}", err=True)
        raise typer.Exit(1) from None
    typer.echo(f"wrote {output} (seed {seed}, {_counts(genome)})")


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
    console = Console(highlight=False)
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


def load_or_exit(path: Path, err: bool) -> Genome:
    """Load a genome, or print every error (one per line) and exit with status 1."""
    from bestiary.genome.io import load

    try:
        return load(path)
    except GenomeError as e:
        if len(e.errors) > 1:
            typer.echo(f"{path}: {len(e.errors)} errors", err=err)
        for message in e.errors:
            typer.echo(f"{path}: {message}" if not message.startswith(str(path)) else message, err=err)
        raise typer.Exit(1) from None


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
    table = Table(title="nodes")
    for column in ("node", "dimensions m", "joint", "DOFs", "limits rad", "rec. limit",
                   "neurons", "effectors", "connections"):
        table.add_column(column, justify="right" if column in ("node", "DOFs", "rec. limit") else "left")
    for i, node in enumerate(genome.nodes):
        table.add_row(str(i) + (" root" if i == 0 else ""),
                      " x ".join(f"{d:.3g}" for d in node.dimensions),
                      node.joint.value, str(node.joint.dofs), escape(_numbers(node.limits)),
                      str(node.recursive_limit),
                      escape(_functions(node.neurons)),
                      escape(", ".join(describe_input(e) for e in node.effectors) or "-"),
                      str(len(node.connections)))
    return table


def _functions(neurons: tuple) -> str:  # type: ignore[type-arg]
    return f"{len(neurons)}: " + ", ".join(n.function.value for n in neurons) if neurons else "0"


def _connections_table(genome: Genome) -> Table:
    table = Table(title="connections")
    for column in ("from", "#", "child", "face", "position", "orientation rad", "scale",
                   "reflection", "terminal-only"):
        table.add_column(column)
    for i, node in enumerate(genome.nodes):
        for k, c in enumerate(node.connections):
            table.add_row(str(i), str(k), str(c.child), FACES[c.face], escape(_numbers(c.position)),
                          escape(_numbers(c.orientation)), f"{c.scale:.3g}",
                          "yes" if c.reflection else "no", "yes" if c.terminal_only else "no")
    return table


def _global_table(genome: Genome) -> Table:
    table = Table(title="global neurons")
    table.add_column("#", justify="right")
    table.add_column("function")
    table.add_column("inputs")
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
