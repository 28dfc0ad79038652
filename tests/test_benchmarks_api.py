"""The maintained benchmarks use the public API only (benchmarks/README.md): every bestiary
module they import has a page in the API reference (a `::: module` line under docs/reference/),
and no name they import or reach through such a module starts with an underscore.

Read from the source with `ast`, at the top level and inside functions; the studies (`studies/`)
are free to reach further, and say so.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "benchmarks").glob("*.py"))


def documented() -> set[str]:
    """The modules the API reference documents, and the package itself (its facade)."""
    names = {"bestiary"}
    for page in (ROOT / "docs" / "reference").glob("*.md"):
        names.update(re.findall(r"^::: ([\w.]+)\s*$", page.read_text(), flags=re.M))
    return names


def violations(source: str, public: set[str]) -> list[str]:
    """What in one script's source reaches past the public API, one line each."""
    tree = ast.parse(source)
    found: list[str] = []
    bound: set[str] = set()  # local names bound to bestiary modules or objects
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "bestiary":
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                module_ok = node.module in public or full in public  # `from bestiary import contest`
                if not module_ok:
                    found.append(f"line {node.lineno}: from {node.module} import {alias.name} (no reference page)")
                if alias.name.startswith("_"):
                    found.append(f"line {node.lineno}: imports the private {full}")
                bound.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "bestiary":
                    if alias.name not in public:
                        found.append(f"line {node.lineno}: import {alias.name} (no reference page)")
                    bound.add((alias.asname or alias.name).split(".")[0])
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in bound:
                found.append(f"line {node.lineno}: reaches the private {ast.unparse(node)}")
    return found


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_benchmark_imports_only_the_public_api(script: Path) -> None:
    assert violations(script.read_text(), documented()) == [], script.name


def test_the_rule_catches_private_reaches() -> None:
    """The check itself: each of these lines is a reach past the public API, and is found."""
    public = {"bestiary", "bestiary.contest", "bestiary.world.loop"}
    cheats = {
        "from bestiary.world import tables": "no reference page",
        "from bestiary.contest import _PREPARED": "private bestiary.contest._PREPARED",
        "from bestiary import contest as C\nC._PREPARED.clear()": "private C._PREPARED",
        "import bestiary.evolution.run as r\nr._continue()": "no reference page",
        "from bestiary.world.loop import Ticker\nTicker._advance": "private Ticker._advance",
    }
    for source, message in cheats.items():
        found = violations(source, public)
        assert any(message in line for line in found), (source, found)
    assert violations("from bestiary import contest\nfrom bestiary.world.loop import Ticker\nTicker.advance", public) == []
