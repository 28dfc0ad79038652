"""The cube task gives bit for bit what the contest gave before the task seam (issue 9).

The expected results in tests/data/cube_pins.json were written by `_compute` on main at commit
a5c0d24, before the refactor, and rewritten for physics version 14 (a deliberate change of
physics: the brains' clock, the motors' activation, slower joints), with the cases moved from
3 ms to the default 4 ms, which 3 ms does not divide (`python tests/tasks/test_cube_pinned.py
--write` rewrites them: only do that for a deliberate change of physics or scoring, and say so
in the commit).

A case's pin is one result, or a list of the results different CPUs give (`--add` appends this
machine's where it differs): the same binaries take other instruction paths on other CPUs
(OpenBLAS picks its kernels per CPU), which moves the last bits of a few numbers, and a contest
that hinges on a near miss amplifies them. The jittered pair does: its result on an AMD EPYC
(AVX2) differs from the one the pins were first written on. Every variant is still matched bit
for bit.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from bestiary import contest as C
from bestiary.genome import io

PINS = Path(__file__).resolve().parents[1] / "data" / "cube_pins.json"

# name -> (genome a, genome b or None for a solo, ContestConfig fields), at the default timestep
CASES: dict[str, tuple[str, str | None, dict]] = {
    "reacher-still": ("reacher", "still", {"seconds": 3.0}),
    "reacher-worm": ("reacher", "worm", {"seconds": 3.0}),
    "mirrored-tree-jittered": ("legs_mirrored", "tree", {"seconds": 3.0, "placement_seed": 1}),
    "worm-legs_many": ("worm", "legs_many", {"seconds": 2.0}),
    "solo-legs_many": ("legs_many", None, {"seconds": 3.0}),
    "solo-worm": ("worm", None, {"seconds": 3.0}),
    "cut": ("reacher", "worm", {"seconds": 3.0, "max_cost": 8_000}),
    "not-viable": ("legs_many", "still", {"seconds": 1.0, "max_parts": 2}),
}


def _compute(name: str) -> dict:
    a, b, fields = CASES[name]
    config = C.ContestConfig(**fields)
    ga = io.load(f"example:{a}")
    result = C.solo(ga, config) if b is None else C.contest(ga, io.load(f"example:{b}"), config)
    return result.to_dict()


@pytest.mark.parametrize("name", sorted(CASES))
def test_cube_results_are_unchanged(name):
    pinned = json.loads(PINS.read_text())[name]
    variants = pinned if isinstance(pinned, list) else [pinned]
    got = _compute(name)
    assert any({key: got[key] for key in expected} == expected for expected in variants), got  # fields added since may be extra


def _add_this_machine() -> None:
    """Append this machine's result to each case whose pins it matches none of."""
    pins = json.loads(PINS.read_text())
    for name in sorted(CASES):
        got = _compute(name)
        variants = pins[name] if isinstance(pins[name], list) else [pins[name]]
        if not any({key: got[key] for key in v} == v for v in variants):
            pins[name] = [*variants, got]
            print(f"{name}: this machine's result added")
    PINS.write_text(json.dumps(pins, indent=1) + "\n")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        PINS.write_text(json.dumps({n: _compute(n) for n in sorted(CASES)}, indent=1) + "\n")
    elif sys.argv[1:] == ["--add"]:
        _add_this_machine()
    else:
        sys.exit("usage: python tests/tasks/test_cube_pinned.py --write | --add")
    print(f"wrote {PINS}")
