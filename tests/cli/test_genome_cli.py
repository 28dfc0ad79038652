"""`bestiary genome random|show|check` through the real CLI app."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.genome.io import load, save
from bestiary.genome.model import Connection, Genome, Input, JointType, Neuron, NeuronFn, Node, Source, Where
from bestiary.genome.random import RandomSize, random_genome

runner = CliRunner(env={"COLUMNS": "200"})


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, ["genome", *map(str, args)])


def hand_made() -> Genome:
    return Genome(
        nodes=(
            Node(dimensions=(0.4, 0.2, 0.1), joint=JointType.RIGID,
                 connections=(Connection(child=1, face=2), Connection(child=1, face=3, reflection=True))),
            Node(dimensions=(0.3, 0.1, 0.1), joint=JointType.TWIST_BEND, limits=(0.5, 0.5),
                 neurons=(Neuron(NeuronFn.OSCILLATE_WAVE, (Input(Source.CONSTANT, 1.0), Input(Source.CONSTANT))),),
                 effectors=(Input(Source.NEURON, index=0), Input(Source.NEURON, -1.0, index=0)),
                 connections=(Connection(child=2, scale=0.7, terminal_only=True),)),
            Node(dimensions=(0.1, 0.1, 0.1), joint=JointType.SPHERICAL, limits=(0.3, 0.3, 0.3),
                 effectors=(Input(Source.SENSOR, where=Where.PARENT, index=3),) * 3),
        ),
        global_neurons=(Neuron(NeuronFn.SIN, (Input(Source.NEURON, where=Where.NODE, node=1, index=0),)),),
    )


def test_random_writes_a_genome_that_check_accepts(tmp_path: Path) -> None:
    out = tmp_path / "g.json"
    result = run("random", "--seed", "3", "-o", out)
    assert result.exit_code == 0, result.output
    assert str(out) in result.output
    assert load(out) == random_genome(np.random.default_rng(3))
    result = run("check", out)
    assert result.exit_code == 0, result.output
    n = len(load(out).nodes)
    assert result.output.startswith(f"ok: {n} node{'s' if n != 1 else ''}, ")


def test_random_is_reproducible_and_sized(tmp_path: Path) -> None:
    a, b, c = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "c.json"
    assert run("random", "--seed", "11", "-o", a, "--nodes", "5", "--global-neurons", "2:3").exit_code == 0
    assert run("random", "--seed", "11", "-o", b, "--nodes", "5", "--global-neurons", "2:3").exit_code == 0
    assert a.read_text() == b.read_text()
    size = RandomSize(nodes=(5, 5), global_neurons=(2, 3))
    assert load(a) == random_genome(np.random.default_rng(11), size)
    assert len(load(a).nodes) == 5
    assert run("random", "--seed", "12", "-o", c, "--nodes", "5", "--global-neurons", "2:3").exit_code == 0
    assert a.read_text() != c.read_text()


def test_random_to_standard_output() -> None:
    result = runner.invoke(app, ["genome", "random", "--seed", "5"])
    assert result.exit_code == 0
    assert json.loads(result.stdout)["format"] == 1


@pytest.mark.parametrize("args", [("--nodes", "0:3"), ("--nodes", "x"), ("--neurons", "4:2")])
def test_random_rejects_bad_sizes(args: tuple[str, str]) -> None:
    result = run("random", "--seed", "1", *args)
    assert result.exit_code == 2
    assert args[0] in result.output


def test_check_reports_every_error_with_its_path(tmp_path: Path) -> None:
    data = json.loads(json.dumps({
        "format": 1,
        "nodes": [{"dimensions": [0.4, 0.2, 0.1], "colour": "red",
                   "connections": [{"child": 0, "scale": 7.5}]}],
    }))
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    result = run("check", path)
    assert result.exit_code == 1
    assert "nodes[0]: unknown field 'colour'" in result.output
    assert "Traceback" not in result.output
    del data["nodes"][0]["colour"]
    path.write_text(json.dumps(data))
    result = run("check", path)
    assert result.exit_code == 1
    assert "nodes[0].connections[0].scale: 7.5 is outside [0.2, 5]" in result.output


def test_check_malformed_and_missing_files(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{"format": 1,\n "nodes": [')
    result = run("check", path)
    assert result.exit_code == 1
    assert "line 2" in result.output and "malformed JSON" in result.output
    assert isinstance(result.exception, SystemExit)  # a clean exit, not a crash
    result = run("check", tmp_path / "missing.json")
    assert result.exit_code == 1
    assert "no such file" in result.output
    assert isinstance(result.exception, SystemExit)


def test_show_summarises_the_genome(tmp_path: Path) -> None:
    path = tmp_path / "g.json"
    save(hand_made(), path)
    result = run("show", path, "--no-develop")
    assert result.exit_code == 0, result.output
    assert "3 nodes" in result.output
    for joint in ("rigid", "twist-bend", "spherical"):
        assert joint in result.output
    assert "sin" in result.output  # the global neuron
    assert "-y" in result.output  # a connection's face


def test_show_develops_the_genome(tmp_path: Path) -> None:
    from bestiary.develop import develop

    path = tmp_path / "g.json"
    save(hand_made(), path)
    phenotype = develop(hand_made())
    result = run("show", path)
    assert result.exit_code == 0, result.output
    assert f"{len(phenotype.body.parts)} parts, {phenotype.body.dofs} DOFs" in result.output
    assert f"{phenotype.wiring.n_neurons} neurons" in result.output
    assert f"part {len(phenotype.body.parts) - 1}: node" in result.output


def test_show_of_a_broken_file_fails_cleanly(tmp_path: Path) -> None:
    result = run("show", tmp_path / "missing.json")
    assert result.exit_code == 1
    assert "no such file" in result.output
