"""Genome diagrams: every node, connection, part, neuron and effector drawn and named."""

from __future__ import annotations

import os
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.develop.body import grow
from bestiary.genome.io import load, save
from bestiary.genome.model import Connection, Genome, Input, JointType, Neuron, NeuronFn, Node, Source, Where
from bestiary.viz import diagram

SVG = "{http://www.w3.org/2000/svg}"

# A small genome with one of everything the diagrams mark: a self-loop with a recursive limit,
# a reflected and a terminal-only connection, inputs from a parent, a child, a global neuron,
# constants, and weights of both signs.
LIMB = Node(dimensions=(0.3, 0.08, 0.08), joint=JointType.REVOLUTE, limits=(0.7,), recursive_limit=2,
            neurons=(Neuron(NeuronFn.SIN, (Input(Source.GLOBAL, 0.8, index=0),)),),
            effectors=(Input(Source.NEURON, -0.6, Where.SELF, index=0),),
            connections=(Connection(child=1, face=0, scale=0.8),  # the self-loop
                         Connection(child=2, face=0, terminal_only=True)))
HAND = Node(dimensions=(0.1, 0.1, 0.05), joint=JointType.TWIST, limits=(1.0,),
            effectors=(Input(Source.SENSOR, 0.5, Where.PARENT, index=0),))
EXAMPLE = Genome(
    nodes=(Node(dimensions=(0.4, 0.3, 0.1),
                neurons=(Neuron(NeuronFn.SUM, (Input(Source.NEURON, 1.5, Where.CHILD, index=0, connection=0),
                                               Input(Source.CONSTANT, 0.25))),),
                connections=(Connection(child=1, face=2), Connection(child=1, face=2, reflection=True))),
           LIMB, HAND),
    global_neurons=(Neuron(NeuronFn.OSCILLATE_WAVE, (Input(Source.CONSTANT, 1.0), Input(Source.CONSTANT, 0.0))),),
)


def _svg(tmp_path: Path, genome: Genome = EXAMPLE, **kw) -> tuple[dict[str, ET.Element], str]:
    path = diagram.draw_genome(genome, tmp_path / "g.svg", **kw)
    root = ET.parse(path).getroot()
    groups = {g.get("id"): g for g in root.iter(f"{SVG}g") if g.get("id")}
    return groups, "\n".join("".join(t.itertext()) for t in root.iter(f"{SVG}text"))


def _text(group: ET.Element) -> str:
    return "\n".join("".join(t.itertext()) for t in group.iter(f"{SVG}text"))


def _style(group: ET.Element) -> str:
    return next(group.iter(f"{SVG}path")).get("style", "")


def test_the_svg_names_every_node_connection_part_neuron_and_effector(tmp_path):
    groups, text = _svg(tmp_path)
    for i, node in enumerate(EXAMPLE.nodes):
        assert f"node-{i}" in groups
        assert _text(groups[f"node-{i}"]).startswith(f"node {i}")
        for k in range(len(node.connections)):
            assert f"connection-{i}-{k}" in groups
        for k in range(len(node.neurons)):
            assert f"neuron-{i}-{k}" in groups
        for d in range(len(node.effectors)):
            assert f"effector-{i}-{d}" in groups
    assert "global-0" in groups and "oscillate-wave" in _text(groups["global-0"])
    parts = grow(EXAMPLE).parts
    assert len(parts) == 7  # root, two limbs of two parts each (recursive limit 2), a hand at each end
    assert sum(1 for g in groups if g.startswith("part-") and g[5:].isdigit()) == len(parts)
    assert "revolute ±0.7" in _text(groups["node-1"]) and "recursive limit 2" in _text(groups["node-1"])
    assert "0.4 × 0.3 × 0.1 m" in _text(groups["node-0"])
    assert "sin" in _text(groups["neuron-1-0"]) and "sum" in _text(groups["neuron-0-0"])


def test_connections_show_faces_reflection_terminal_only_and_self_loops(tmp_path):
    groups, _ = _svg(tmp_path)
    label = {g: _text(groups[f"{g}-label"]) for g in ("connection-0-0", "connection-0-1", "connection-1-0",
                                                          "connection-1-1")}
    assert label["connection-0-0"] == "c0 +y"
    assert label["connection-0-1"] == "c1 +y R"  # reflected
    assert label["connection-1-0"] == "c0 +x ×0.8"  # the self-loop, scaled
    assert label["connection-1-1"] == "c1 +x T"  # terminal-only
    plain, reflected, terminal = (_style(groups[g]) for g in ("connection-0-0", "connection-0-1", "connection-1-1"))
    assert "dasharray" not in plain
    assert "dasharray" in reflected and "dasharray" in terminal and reflected != terminal
    loop = next(groups["connection-1-0"].iter(f"{SVG}path")).get("d").split()
    assert loop[0] == "M" and loop[3] == "Q"
    x0, y0, cx, _, x1, y1 = (float(v) for v in loop[1:3] + loop[4:8])
    assert abs(x0 - x1) < 3 and abs(y0 - y1) > 5 and cx > x0 + 20  # out of the node's side and back: a loop
    assert "mirrored" in _text(groups["part-4"]) or any("mirrored" in _text(groups[f"part-{p}"]) for p in range(7))


def test_the_brain_shows_where_inputs_come_from_and_their_weights(tmp_path):
    groups, text = _svg(tmp_path)
    labels = {gid: _text(g) for gid, g in groups.items() if gid.startswith("sensor-")}
    assert "C0 n0" in labels.values()  # node 0's sum reads neuron 0 of the child of connection 0
    assert "P θ0" in labels.values()  # the hand's effector reads its parent's first joint angle
    weights = {_text(g) for gid, g in groups.items() if gid.startswith("input-") and gid.endswith("-label")}
    assert {"1.5", "0.8", "-0.6", "0.5"} <= weights
    negative = next(gid[:-6] for gid, g in groups.items() if gid.endswith("-label") and _text(g) == "-0.6")
    assert "#c0392b" in _style(groups[negative])  # negative weights are red
    positive = next(gid[:-6] for gid, g in groups.items() if gid.endswith("-label") and _text(g) == "1.5")
    assert "#2c6fbb" in _style(groups[positive])
    assert "0.25" in text  # the constant input


def test_panels_can_be_chosen(tmp_path):
    groups, _ = _svg(tmp_path, panels=("brain",))
    assert "neuron-0-0" in groups and "node-0" not in groups and "part-0" not in groups
    with pytest.raises(diagram.DiagramError, match="panels"):
        diagram.draw_genome(EXAMPLE, tmp_path / "g.svg", panels=("legs",))


@pytest.mark.parametrize("name", ["worm", "tree", "legs_mirrored", "reacher"])
def test_png_of_each_example_is_a_picture(tmp_path, name):
    path = diagram.draw_genome(load(f"example:{name}"), tmp_path / f"{name}.png")
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    assert min(image.shape[:2]) > 300
    ink = (image.max(axis=-1) < 200).mean()  # dark pixels: text, lines, frames
    assert 0.005 < ink < 0.3
    coloured = (image.max(axis=-1) - image.min(axis=-1) > 20).mean()  # boxes and coloured arrows
    assert coloured > 0.0005


def test_without_dot_the_tree_layout_is_used_and_with_it_dots(tmp_path, monkeypatch):
    monkeypatch.setattr(diagram.shutil, "which", lambda name: None)
    assert diagram._dot_positions(["a", "b"], [("a", "b")]) is None
    # a stand-in `dot` answering in Graphviz's plain format: its positions are used
    fake = tmp_path / "dot"
    fake.write_text("#!/bin/sh\ncat > /dev/null\necho 'graph 1 4 4'\n"
                    "echo 'node \"node-0\" 1.5 3.0 1 1 x solid box black lightgrey'\n"
                    "echo 'node \"node-1\" 2.5 1.0 1 1 x solid box black lightgrey'\necho stop\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(diagram.shutil, "which", lambda name: str(fake) if name == "dot" else None)
    assert diagram._dot_positions(["node-0", "node-1"], [("node-0", "node-1")]) == {"node-0": (1.5, 3.0),
                                                                                   "node-1": (2.5, 1.0)}
    assert diagram._dot_positions(["node-0", "node-7"], []) is None  # an answer that misses a node
    monkeypatch.setenv("PATH", os.environ.get("PATH", ""))


def test_tree_layout_puts_parents_above_the_middle_of_their_children():
    spots = diagram._tree_positions([-1, 0, 0, 1, 1])
    assert spots[0][1] > spots[1][1] > spots[3][1]
    assert spots[1][0] == pytest.approx(0.5 * (spots[3][0] + spots[4][0]))
    assert spots[0][0] == pytest.approx(0.5 * (spots[1][0] + spots[2][0]))
    assert len({x for x, _ in spots[2:]}) == 3  # leaves side by side


def test_genome_draw_command(tmp_path):
    runner = CliRunner()
    save(EXAMPLE, tmp_path / "g.json")
    for suffix in (".svg", ".png"):
        out = tmp_path / f"g{suffix}"
        result = runner.invoke(app, ["genome", "draw", str(tmp_path / "g.json"), "-o", str(out)])
        assert result.exit_code == 0, result.output
        assert out.stat().st_size > 1000
    assert Image.open(tmp_path / "g.png").size[0] > 300
    for args, words in ((["-o", str(tmp_path / "g.pdf")], "error: --output: '.pdf' is not a picture format"),
                        (["-o", str(tmp_path / "g.svg"), "--panels", "brain,legs"], "error: --panels: 'brain,legs'")):
        result = runner.invoke(app, ["genome", "draw", "example:worm", *args])
        assert result.exit_code == 2
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(words), lines
    missing = runner.invoke(app, ["genome", "draw", "example:worm", "-o", str(tmp_path / "no" / "g.svg")])
    assert missing.exit_code == 1 and "no such directory" in missing.output
