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
narrow = CliRunner(env={"COLUMNS": "30"})  # a message that wrapped would show as more than one line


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


# --- viability, --viable, seeds ---


def viability_of(genome: Genome) -> str | None:
    from bestiary.contest import viability

    return viability(genome)


def test_random_says_whether_the_creature_is_viable(tmp_path: Path) -> None:
    verdicts = {}
    for seed in (2, 3):
        out = tmp_path / f"g{seed}.json"
        result = run("random", "--seed", str(seed), "-o", out)
        assert result.exit_code == 0, result.output
        reason = viability_of(load(out))
        verdicts[seed] = reason
        expected = "viable)" if reason is None else f"not viable: {reason})"
        assert result.output.strip().endswith(expected), result.output
    assert verdicts[2] is None and verdicts[3] == "too many parts"  # one of each
    assert "more than 40 parts, not viable" in run("random", "--seed", "3", "-o", tmp_path / "x.json").output


def test_viable_draws_from_the_seed_until_the_creature_can_compete(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    first = run("random", "--seed", "3", "--viable", "-o", a)
    assert first.exit_code == 0, first.output
    assert run("random", "--seed", "3", "--viable", "-o", b).output == first.output.replace("a.json", "b.json")
    assert a.read_text() == b.read_text()  # deterministic
    assert viability_of(load(a)) is None
    draw = int(first.output.strip().rstrip(")").rsplit("draw ", 1)[1])
    rng = np.random.default_rng(3)  # the draw it names, from the seed's one stream
    assert draw > 1 and [random_genome(rng) for _ in range(draw)][-1] == load(a)
    assert viability_of(random_genome(np.random.default_rng(3))) is not None  # draw 1 was not viable


def test_viable_gives_up_after_its_tries(tmp_path: Path) -> None:
    result = narrow.invoke(app, ["genome", "random", "--seed", "3", "--viable", "--tries", "1",
                                 "-o", str(tmp_path / "g.json")])
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr.splitlines() == ["error: no viable creature in 1 draw from seed 3 (the last: more than "
                                          "40 parts, too many parts); try another --seed, more --tries or "
                                          "smaller sizes"]
    assert list(tmp_path.iterdir()) == []  # neither the file nor its partial


@pytest.mark.parametrize(("args", "option", "fragment"), [
    (("--seed", "-1"), "--seed", "-1 is outside [0, 2^63-1]"),
    (("--seed", str(2**63)), "--seed", "is outside [0, 2^63-1]"),
    (("--viable", "--tries", "0"), "--tries", "0 is outside [1, 100000]"),
])
def test_random_rejects_bad_seeds_and_tries(args: tuple[str, ...], option: str, fragment: str) -> None:
    result = run("random", *args)
    assert result.exit_code == 2 and isinstance(result.exception, SystemExit)
    assert option in result.output and fragment in result.output


def test_random_to_standard_output_reports_viability_on_stderr() -> None:
    result = runner.invoke(app, ["genome", "random", "--seed", "2"])
    assert result.exit_code == 0
    assert json.loads(result.stdout)["format"] == 1
    assert result.stderr.strip() == "seed 2 (27 parts, viable)"


# --- examples by name ---


def test_examples_lists_every_name_with_its_body_and_purpose() -> None:
    from bestiary.develop import develop
    from bestiary.examples import DESCRIPTIONS
    from bestiary.genome.io import example_names

    result = run("examples")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert [line.split()[0] for line in lines] == [f"example:{n}" for n in example_names()]
    for name, line in zip(example_names(), lines):
        body = develop(load(f"example:{name}")).body
        assert f" {len(body.parts)} part" in line and f" {body.dofs} DOF" in line
        assert line.endswith(DESCRIPTIONS[name])
    assert "(revolute)" in next(line for line in lines if line.startswith("example:worm "))


def test_show_and_check_take_example_names() -> None:
    result = run("show", "example:worm")
    assert result.exit_code == 0, result.output
    assert result.output.startswith("example:worm: 2 nodes") and "5 parts" in result.output
    assert run("check", "example:tree").output.startswith("ok: 3 nodes")
    result = run("check", "example:wurm")
    assert result.exit_code == 1
    assert result.output.startswith("example:wurm: no such example; the examples are example:legs_many")


def test_errors_of_a_genome_a_command_needs_are_error_lines_on_stderr(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"format": 1, "nodes": [{"dimensions": [0.4, 0.2, 0.1], "colour": 1, "joint": "hinge"}]}')
    result = narrow.invoke(app, ["genome", "show", str(path)])
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr.splitlines() == [
        f"error: {path}: 2 errors",
        f"error: {path}: nodes[0]: unknown field 'colour' (allowed: dimensions, joint, limits, recursive_limit, "
        "neurons, effectors, connections)",
        f"error: {path}: nodes[0].joint: unknown joint type \"hinge\"; allowed: rigid, revolute, twist, "
        "universal, bend-twist, twist-bend, spherical",
    ]


# --- show: nothing cut short ---


def test_show_never_truncates_or_wraps_when_not_on_a_terminal(tmp_path: Path) -> None:
    path = tmp_path / "g.json"
    genome = random_genome(np.random.default_rng(3), RandomSize(nodes=(6, 6), neurons=(3, 3)))
    save(genome, path)
    narrow = CliRunner(env={"COLUMNS": "40"})
    result = narrow.invoke(app, ["genome", "show", str(path), "--no-develop"])
    assert result.exit_code == 0, result.output
    assert "…" not in result.output
    for header in ("dimensions m", "rec. limit", "connections", "orientation rad", "terminal-only"):
        assert header in result.output
    node_rows = [line for line in result.output.splitlines() if line.startswith("│ ")][:len(genome.nodes)]
    for i, node in enumerate(genome.nodes):  # one line per node, every neuron function on it
        assert all(n.function.value in node_rows[i] for n in node.neurons), node_rows[i]


# --- random -o: the CLI's output-file conventions ---


def test_random_writes_the_file_and_notes_it_on_stderr(tmp_path: Path) -> None:
    out = tmp_path / "g.json"
    result = run("random", "--seed", "2", "-o", out)
    assert result.exit_code == 0, result.output
    assert result.stdout == ""  # the genome is in the file; the line about it is a note
    assert result.stderr.splitlines() == [f"wrote {out} (seed 2, 4 nodes, 9 connections, 7 neurons, "
                                          "2 global neurons; 27 parts, viable)"]
    assert load(out) == random_genome(np.random.default_rng(2))
    assert [p.name for p in tmp_path.iterdir()] == ["g.json"]  # no partial file left beside it


@pytest.mark.parametrize(("target", "message"), [
    ("missing/g.json", "error: --output: cannot write {tmp}/missing/g.json: no such directory {tmp}/missing"),
    (".", "error: --output: {tmp} is a directory, not a file"),
    ("a-file/g.json", "error: --output: cannot write {tmp}/a-file/g.json: {tmp}/a-file is a file, not a directory"),
])
def test_random_refuses_a_bad_output_path_before_drawing(target: str, message: str, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import bestiary.genome.random

    def no_drawing(*args: object, **kwargs: object) -> Genome:
        raise AssertionError("drew a genome before checking --output")

    monkeypatch.setattr(bestiary.genome.random, "random_genome", no_drawing)
    (tmp_path / "a-file").write_text("not a directory\n")
    out = tmp_path if target == "." else tmp_path / target
    result = narrow.invoke(app, ["genome", "random", "--seed", "2", "-o", str(out)])
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert result.stdout == ""
    assert result.stderr.splitlines() == [message.replace("{tmp}", str(tmp_path))]
    assert [p.name for p in tmp_path.iterdir()] == ["a-file"] and (tmp_path / "a-file").read_text() == "not a directory\n"


def test_random_leaves_the_old_file_whole_when_writing_fails(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import errno

    import bestiary.genome.io

    def half_then_full_disk(genome: Genome, path: Path) -> None:
        Path(path).write_text('{"format": 1, "no')
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(bestiary.genome.io, "save", half_then_full_disk)
    out = tmp_path / "g.json"
    out.write_text("the old genome\n")
    result = narrow.invoke(app, ["genome", "random", "--seed", "2", "-o", str(out)])
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr.splitlines() == [f"error: --output: cannot write {out}: no space left on device"]
    assert [p.name for p in tmp_path.iterdir()] == ["g.json"] and out.read_text() == "the old genome\n"
