"""A CLI that reads well (issue 28 item 5): help that flows, options in panels, flags as flags,
plain defaults, species named A, B, ...; and examples/run.toml, the commented sample of every
setting."""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import fields, is_dataclass
from pathlib import Path

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.commands import common

ROOT = get_command(app)
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "run.toml"


def _walk(command, path=()):  # type: ignore[no-untyped-def]
    yield path, command
    for name, sub in getattr(command, "commands", {}).items():
        yield from _walk(sub, (*path, name))


COMMANDS = list(_walk(ROOT))
IDS = [" ".join(p) or "bestiary" for p, _ in COMMANDS]


def _help(path: tuple[str, ...], columns: int) -> str:
    result = CliRunner(env={"COLUMNS": str(columns)}).invoke(app, [*path, "--help"])
    assert result.exit_code == 0, result.output
    return result.stdout


def _rows(text: str) -> list[str]:
    """The help's lines without the panels' borders."""
    return [" ".join(re.sub(r"[│╭╮╰╯─]", " ", line).split()) for line in text.splitlines()]


# --- help paragraphs flow ---


@pytest.mark.parametrize("path, command", COMMANDS, ids=IDS)
def test_no_help_paragraph_keeps_a_docstring_line_break(path, command) -> None:  # type: ignore[no-untyped-def]
    """typer's rich help shows a docstring's single line breaks as they are in the command list
    and in every paragraph after the first: each one broke a row mid-sentence."""
    for paragraph in (command.help or "").split("\n\n"):
        assert "\n" not in paragraph, paragraph


def test_the_command_list_shows_each_summary_on_one_row_when_it_fits() -> None:
    rows = _rows(_help((), 200))
    for name, command in ROOT.commands.items():
        summary = " ".join(command.help.split("\n\n")[0].split())
        if len(summary) < 160:  # the description column is about 180 wide
            assert f"{name} {summary}" in rows, name


@pytest.mark.parametrize("path, command", COMMANDS, ids=IDS)
@pytest.mark.parametrize("columns", [100, 200])
def test_every_paragraph_is_wrapped_to_the_terminal(path, command, columns) -> None:  # type: ignore[no-untyped-def]
    """A paragraph takes as few rows as the width allows (a hard-wrapped one took a row per
    docstring line, whatever the width)."""
    rows = _rows(_help(path, columns))
    for paragraph in (command.help or "").split("\n\n"):
        words = paragraph.split()
        first = next(k for k, row in enumerate(rows) if row.startswith(" ".join(words[:4])))
        last = next(k for k in range(first, len(rows)) if len(" ".join(rows[first:k + 1])) >= len(" ".join(words)))
        assert " ".join(rows[first:last + 1]) == " ".join(words)
        assert last - first + 1 <= math.ceil(len(paragraph) / (columns - 25)), (paragraph, rows[first:last + 1])


# --- options in panels ---

PANELS = {common.RUN_PANEL, common.EVOLUTION_PANEL, common.CONTEST_PANEL, common.COMPUTE_PANEL, common.OUTPUT_PANEL}


def test_evolve_groups_its_options_in_panels() -> None:
    evolve = ROOT.commands["evolve"]
    panels = {p.name: p.rich_help_panel for p in evolve.params}
    assert set(panels.values()) == {common.RUN_PANEL, common.EVOLUTION_PANEL, common.CONTEST_PANEL,
                                    common.COMPUTE_PANEL}
    assert panels["seed"] == panels["config"] == common.RUN_PANEL
    assert panels["survival"] == panels["hall_of_fame_only"] == common.EVOLUTION_PANEL
    assert panels["task"] == panels["seconds"] == common.CONTEST_PANEL
    assert panels["workers"] == panels["evaluator"] == panels["address"] == common.COMPUTE_PANEL  # Ray's apart
    shown = _help(("evolve",), 100)
    titles = re.findall(r"╭─ (\w+) ─", shown)
    assert titles == ["Run", "Evolution", "Contest", "Compute"], titles  # --help in the last: no "Options" of its own
    assert max(list(panels.values()).count(p) for p in PANELS) <= 12


@pytest.mark.parametrize("name", ["evolve", "resume", "contest", "watch", "report", "tournament", "analyze"])
def test_commands_with_many_options_put_each_in_a_named_panel(name: str) -> None:
    command = ROOT.commands[name]
    options = [p for p in command.params if p.param_type_name == "option"]
    assert all(p.rich_help_panel in PANELS for p in options), [p.name for p in options if p.rich_help_panel not in PANELS]
    assert "╭─ Options ─" not in _help((name,), 100)


# --- flags as flags, defaults plain ---


def _bool_options():  # type: ignore[no-untyped-def]
    for path, command in COMMANDS:
        for param in command.params:
            if param.param_type_name == "option" and getattr(param, "is_flag", False):
                yield path, command, param


BOOLS = list(_bool_options())


def test_every_bool_option_is_a_flag() -> None:
    names = {(" ".join(path), p.name) for path, _, p in BOOLS}
    assert {("evolve", "hall_of_fame_only"), ("report", "videos"), ("contest", "overlay"), ("resume", "force"),
            ("genome random", "viable"), ("status", "follow")} <= names
    for path, command in COMMANDS:  # no bool option takes a value
        for param in command.params:
            annotation = getattr(getattr(param, "type_descriptor", None), "annotation", None)
            if param.param_type_name == "option" and annotation is bool:
                assert param.is_flag, (path, param.name)


@pytest.mark.parametrize("path, command, param", BOOLS, ids=[f"{' '.join(p)} {o.name}" for p, _, o in BOOLS])
def test_a_flag_is_given_alone_and_shown_without_a_type(path, command, param) -> None:  # type: ignore[no-untyped-def]
    arguments = ["x"] * sum(1 for p in command.params if p.param_type_name == "argument" and p.required)
    for flag, value in [(o, True) for o in param.opts if o.startswith("--")] + [(o, False) for o in param.secondary_opts]:
        ctx = command.make_context(command.name, [*arguments, flag])
        assert ctx.params[param.name] is value, flag
    row = next(r for r in _rows(_help(path, 200)) if r.startswith(param.opts[0] + " ") or r == param.opts[0]
               or r.startswith(max(param.opts, key=len) + " "))
    assert "<bool>" not in row, row


def test_hall_of_fame_only_works_as_a_flag(tmp_path: Path) -> None:
    evolve = ROOT.commands["evolve"]
    assert evolve.make_context("evolve", ["--hall-of-fame-only", "--hall-of-fame", "1"]).params["hall_of_fame_only"]
    result = CliRunner().invoke(app, ["evolve", "--hall-of-fame-only", "--out", str(tmp_path / "r")])
    assert result.exit_code == 2  # parsed as a flag; the configuration then says what it needs
    assert "hall_of_fame_only: true needs hall_of_fame >= 1" in result.stderr


@pytest.mark.parametrize("path, command", COMMANDS, ids=IDS)
def test_no_help_shows_bool_types_or_defaults_in_parentheses(path, command) -> None:  # type: ignore[no-untyped-def]
    text = " ".join(_help(path, 200).split())
    assert "<bool>" not in text
    assert "[default: (" not in text


def test_defaults_are_plain() -> None:
    text = " ".join(_help(("evolve",), 200).split())
    for plain in ("[default: 2]", "[default: 30]", "[default: all-vs-best]", "[default: runs/<date>-<time>]",
                  "[default: none]", "[default: random]"):
        assert plain in text, plain
    assert "[default: the last complete]" in " ".join(_help(("best",), 200).split())


# --- species named A, B, ... ---


@pytest.mark.parametrize("given, index", [("A", 0), ("b", 1), ("P", 15), ("0", 0), ("1", 1), ("15", 15)])
def test_a_species_is_named_by_its_letter_or_its_index(given: str, index: int) -> None:
    assert common.species_index(given) == index


@pytest.mark.parametrize("given", ["Z", "-1", "16", "AB", "", "1.0"])
def test_anything_else_is_no_species(given: str) -> None:
    import typer

    with pytest.raises(typer.BadParameter, match="is not a species"):
        common.species_index(given)


def test_the_species_names_are_the_plots() -> None:
    from bestiary.viz.plot import SPECIES_NAMES

    assert common.SPECIES_NAMES == SPECIES_NAMES


@pytest.mark.parametrize("name", ["best", "analyze"])
def test_species_options_take_names_and_say_so(name: str) -> None:
    text = " ".join(_help((name,), 200).split())
    assert "A, B, ... (or its 0-based index: 0 = A, 1 = B)" in text
    assert "--species" in text and "<int" not in text.split("--species")[1][:20]
    species = next(p for p in ROOT.commands[name].params if p.name == "species")
    parsed = ROOT.commands[name].make_context(name, ["x", "--species", *(["B"] if name == "best" else ["B", "A"])])
    assert parsed.params["species"] in ("B", ("B", "A"))
    assert species.default in ("A", ("A", "B"))


def test_evolve_species_is_a_count_whose_help_names_them() -> None:
    text = " ".join(_help(("evolve",), 200).split())
    assert "Number of species; they are named A, B, ..." in text
    assert ROOT.commands["evolve"].make_context("evolve", ["--species", "3"]).params["species"] == 3


# --- examples/run.toml ---


def _keys(cls: type, prefix: str = "") -> set[str]:
    """Every setting of a configuration dataclass, as dotted TOML keys."""
    out = set()
    for f in fields(cls):
        default = f.default_factory() if callable(f.default_factory) else f.default  # type: ignore[misc]
        if f.name in ("max_cost", "task", "placement_seed") and prefix == "contest.":
            continue  # set elsewhere (contest_max_cost, task) or per contest only (not in a run's TOML)
        if is_dataclass(default):
            out |= _keys(type(default), f"{prefix}{f.name}.")
        else:
            out.add(prefix + f.name)
    return out


def test_the_sample_run_toml_is_the_defaults() -> None:
    """`bestiary evolve --config examples/run.toml` runs exactly what no --config runs."""
    from bestiary.evolution import config as config_io
    from bestiary.evolution.config import RunConfig

    assert config_io.load(EXAMPLE) == RunConfig()
    assert config_io.read(EXAMPLE) == config_io.to_dict(RunConfig())  # every setting written out, none extra


SETTING = re.compile(r"# (\[[a-z_.]+\]|[a-z_]+ = )")  # a setting commented out (an optional one)


def test_the_sample_run_toml_names_and_explains_every_setting() -> None:
    from bestiary.cluster import ClusterConfig
    from bestiary.evolution.config import RunConfig

    lines = EXAMPLE.read_text(encoding="utf-8").splitlines()
    table, seen = "", {}
    for line in lines:
        text = line[2:] if SETTING.match(line) else line
        if m := re.match(r"\[([a-z_.]+)\]", text):
            table = m[1] + "."
        elif m := re.match(r"([a-z_]+) = ", text):
            seen[table + m[1]] = text
    expected = _keys(RunConfig) - {"cluster"} | {f"cluster.{f.name}" for f in fields(ClusterConfig)}
    assert set(seen) == expected, set(seen) ^ expected
    for key, text in seen.items():
        assert re.search(r"\S\s+#\s+\S.{8,}", text), f"{key}: no comment: {text!r}"
    commented = [line for line in lines if SETTING.match(line) and " = " in line]
    assert {line.split()[1] for line in commented} == {"contest_max_cost", "address", "straggler_seconds"}
    tomllib.loads("\n".join(line[2:] if SETTING.match(line) else line for line in lines))  # valid uncommented


# --- .gitignore covers what the README's tour writes ---


def test_gitignore_covers_the_tour_s_outputs() -> None:
    import subprocess

    repo = EXAMPLE.parents[1]
    written = ["report/index.html", "tournament.db", "tree.svg", "g.json", "champ.json", "c.mp4", "walker.gif",
               "worm.xml", "arena.xml", "fitness.png", "t.png", "runs/demo/run.db"]
    done = subprocess.run(["git", "check-ignore", "--no-index", *written], cwd=repo, capture_output=True, text=True)
    if done.returncode == 128:
        pytest.skip(f"not a git checkout: {done.stderr.strip()}")
    assert sorted(done.stdout.split()) == sorted(written)
