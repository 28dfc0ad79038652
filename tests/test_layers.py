"""The package's layers: data flows one way (docs/design.md), and no module imports upward.

Every `import`/`from ... import` of a bestiary module anywhere in a module (top level or inside
a function) is read from the source with `ast`; an import of a module in a higher layer than
the importer's fails the test, naming both.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import bestiary

PACKAGE = Path(bestiary.__file__).parent

# Lowest first; a module may import its own layer and those below. Prefixes of dotted names
# relative to the package: "genome" covers bestiary.genome and bestiary.genome.*.
LAYERS: list[tuple[str, ...]] = [
    ("checks", "versions", "examples", "palette"),
    ("genome",),
    ("develop",),
    ("brain",),
    ("world",),
    ("tasks", "trial", "contest", "export"),
    ("compute", "store", "cluster", "batch", "gym"),
    ("evolution",),
    ("tournament", "analysis", "viz"),
    ("commands", "cli", "notebook"),  # notebook: the displays in Jupyter, a front end like the CLI
]


def layer_of(module: str) -> int | None:
    """The layer of a dotted module name relative to the package ("world.build"), or None for
    the package root (its facade imports everything lazily and is above every layer)."""
    if not module:
        return None
    for level, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return level
    raise AssertionError(f"bestiary.{module}: in no layer of tests/test_layers.py; add it where it belongs")


def _relative(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported(path: Path) -> set[str]:
    """The bestiary modules a source file imports, relative to the package."""
    here = _relative(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import
                base = package.split(".") if package else []
                base = base[: len(base) - node.level + 1]
                module = ".".join(["bestiary", *base, *(node.module or "").split(".")]).strip(".")
            else:
                module = node.module or ""
            # `from bestiary import checks` names a module; `from bestiary import __version__` does not
            names = [module] + [f"{module}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            if name == "bestiary" or name.startswith("bestiary."):
                relative = name.removeprefix("bestiary").lstrip(".")
                if relative and not (PACKAGE / Path(*relative.split("."))).exists() and not (
                        PACKAGE / (Path(*relative.split(".")).as_posix() + ".py")).exists():
                    continue  # an attribute, not a module
                found.add(relative)
    return found


SOURCES = sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" or p.parent != PACKAGE)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: _relative(p))
def test_no_module_imports_a_higher_layer(path: Path) -> None:
    mine = layer_of(_relative(path))
    upward = sorted(m for m in imported(path) if (layer_of(m) or -1) > mine)
    assert not upward, f"bestiary.{_relative(path)} (layer {mine}) imports higher layers: {upward}"


def test_the_check_sees_an_upward_import(tmp_path: Path) -> None:
    """The parser finds imports at any depth, absolute and relative, so a violation cannot hide."""
    fake = PACKAGE / "world" / "_layers_probe.py"
    fake.write_text("def f():\n    from bestiary.evolution import run\n    from ..compute import perform\n",
                    encoding="utf-8")
    try:
        assert {"evolution", "evolution.run", "compute"} <= imported(fake)
        assert layer_of("evolution.run") > layer_of("world._layers_probe")
    finally:
        fake.unlink()


def test_the_design_page_draws_the_same_order() -> None:
    """The design page's diagram (docs/design.md) lists the layers in this order (first mention of each)."""
    page = (PACKAGE.parents[1] / "docs" / "design.md").read_text(encoding="utf-8")
    diagram = page.split("# Design", 1)[1].split("```", 2)[1]
    heads = [line.split()[0].rstrip("/").removesuffix(".py") for line in diagram.splitlines()
             if line.strip() and not line[0].isspace()]  # an indented line continues the one above
    order = [layer_of(h) for h in heads]
    assert order == sorted(order), f"README design diagram out of layer order: {list(zip(heads, order))}"
