"""Fuzzing genome files with a fixed seed: every malformed file is a GenomeError (exit 1 from
`bestiary genome check`) whose every message names a field path or a line and column.

The cases are the packaged examples mutated: keys deleted or duplicated, values of the wrong
type, huge or non-finite numbers, long strings, huge arrays, deep nesting, truncated text,
flipped bytes. Most run in-process through `load`; a few through the CLI.
"""

from __future__ import annotations

import json
import random
import re
import subprocess
import sys
from collections.abc import Iterator
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.genome.io import example_names, load
from bestiary.genome.validate import GenomeError

SEED = 8
CASES = 600

# A message starts with a field path as written in a file, or with a JSON position.
FIELD_PATH = r"(top level|format|nodes|global_neurons)(\[\d+\]|\.[a-z_]+)*"
LOCATED = re.compile(rf"^({FIELD_PATH}|line \d+, column \d+): \S")

GENOMES = resources.files("bestiary.examples").joinpath("genomes")
EXAMPLES = {name: json.loads(GENOMES.joinpath(f"{name}.json").read_text()) for name in example_names()}

# Values that are wrong somewhere (and some right elsewhere), as JSON text.
ODD_VALUES = ["null", "true", "false", "0", "-1", "2.5", "-0.0", '""', '"x"', '"+x"', '"revolute"',
              "[]", "{}", "[[]]", '{"a": 1}', "NaN", "Infinity", "-Infinity", "1e999", "-1e999",
              "9" * 5000, "-" + "9" * 4400, "0." + "1" * 5000, '"' + "z" * 20_000 + '"',
              "[" + ", ".join(["0.5"] * 50_000) + "]", "[" + ", ".join(['{"source": "constant"}'] * 5000) + "]",
              "[" * 5000 + "]" * 5000, "[" * 50 + "]" * 50]


def paths(data: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every path to a value inside parsed JSON."""
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from paths(value, prefix + (i,))


def encode(data: Any, raw: dict[int, str], duplicate: int | None) -> str:
    """JSON text of data, with the values whose id is in `raw` written as that raw text and the
    object whose id is `duplicate` given its first key twice."""
    if id(data) in raw:
        return raw[id(data)]
    if isinstance(data, dict):
        items = [f"{json.dumps(k)}: {encode(v, raw, duplicate)}" for k, v in data.items()]
        if id(data) == duplicate and items:
            items.append(items[0])
        return "{" + ", ".join(items) + "}"
    if isinstance(data, list):
        return "[" + ", ".join(encode(v, raw, duplicate) for v in data) + "]"
    return json.dumps(data)


class Box:
    """A placeholder value whose raw JSON text is substituted on encoding."""


def mutate(rng: random.Random) -> bytes:
    """One malformed (or occasionally still valid) genome file."""
    data = json.loads(json.dumps(EXAMPLES[rng.choice(sorted(EXAMPLES))]))
    raw: dict[int, str] = {}
    duplicate = None
    for _ in range(rng.randint(1, 3)):
        path = rng.choice(list(paths(data)))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        kind = rng.random()
        if not path:
            box = Box()
            raw[id(box)] = rng.choice(ODD_VALUES)
            data = box
            break
        if kind < 0.25:  # delete a key or an item
            del parent[path[-1]]
        elif kind < 0.35 and isinstance(parent, dict):
            duplicate = id(parent)
        elif kind < 0.45 and isinstance(parent, dict):  # an unknown key
            parent[rng.choice(["colour", "Dimensions", "", "nodes", "x" * 1000])] = 1
        else:  # a value of the wrong type or size
            box = Box()
            raw[id(box)] = rng.choice(ODD_VALUES)
            parent[path[-1]] = box
    text = encode(data, raw, duplicate).encode()
    damage = rng.random()
    if damage < 0.15:  # truncated
        text = text[:rng.randrange(len(text))]
    elif damage < 0.25:  # bytes flipped, possibly breaking UTF-8 or the syntax
        chars = bytearray(text)
        for _ in range(rng.randint(1, 4)):
            chars[rng.randrange(len(chars))] = rng.randrange(256)
        text = bytes(chars)
    return text


def problems_of(path: Path) -> list[str] | None:
    """The messages of loading path, or None if it is a valid genome."""
    try:
        load(path)
    except GenomeError as e:
        return e.errors
    return None


def test_fuzzed_files_give_located_genome_errors(tmp_path: Path) -> None:
    rng = random.Random(SEED)
    path = tmp_path / "fuzz.json"
    failures = 0
    for case in range(CASES):
        text = mutate(rng)
        path.write_bytes(text)
        errors = problems_of(path)  # anything but a GenomeError escapes and fails the test
        if errors is None:
            continue
        failures += 1
        assert errors, f"case {case}: an empty GenomeError"
        for message in errors:
            assert "\n" not in message and LOCATED.match(message), f"case {case}: {message[:300]!r}"
            assert len(message) < 400, f"case {case}: a {len(message)}-character message"
    assert failures > CASES * 0.8  # the fuzzer does break files


def test_fuzzed_files_through_the_cli(tmp_path: Path) -> None:
    rng = random.Random(SEED + 1)
    runner = CliRunner()
    path = tmp_path / "fuzz.json"
    checked = 0
    while checked < 12:
        path.write_bytes(mutate(rng))
        if problems_of(path) is None:
            continue
        checked += 1
        result = runner.invoke(app, ["genome", "check", str(path)])
        assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output[-500:]
        lines = result.output.splitlines()
        assert lines and all(line.startswith(f"{path}: ") for line in lines)
        for line in lines[1:] if len(lines) > 1 else lines:  # after the "N errors" header
            assert LOCATED.match(line.removeprefix(f"{path}: ")), line[:300]


@pytest.mark.parametrize("name", ["huge-int", "many-nodes"])
def test_the_reported_files_fail_cleanly_in_a_real_process(tmp_path: Path, name: str) -> None:
    data = json.loads(json.dumps(EXAMPLES["worm"]))
    if name == "huge-int":
        text = json.dumps(data).replace('"recursive_limit": 4', '"recursive_limit": ' + "9" * 5000)
        expected = "nodes[1].recursive_limit: an integer of 5,000 digits is far too large"
    else:  # just under the size bound, the costliest shape to parse: empty objects
        text = '{"format": 1, "nodes": [' + "{}, " * 250_000 + "{}]}"
        expected = "nodes: 250,001 nodes is more than MAX_NODES (24)"
    path = tmp_path / f"{name}.json"
    path.write_text(text)
    probe = ("import resource, sys; from bestiary.cli import app; sys.argv = ['bestiary', 'genome', 'check', "
             f"{str(path)!r}]; before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\ntry:\n    app()\n"
             "finally:\n    print('grew', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before, "
             "file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    assert done.stdout.splitlines() == [f"{path}: {expected}"]
    assert "Traceback" not in done.stderr
    grew_kb = int(done.stderr.split("grew")[-1])
    assert grew_kb < 100 * 1024  # peak memory beyond what the CLI itself takes
