"""common.OutputFile: a file a command reserves before its work and writes at the end leaves
nothing else behind, however the command ends (a kill included)."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer

from bestiary.commands.common import OutputFile


def test_reserving_checks_the_folder_and_leaves_nothing_there(tmp_path: Path) -> None:
    OutputFile(tmp_path / "t.png", "--output")  # the command's work would run now, and may be killed
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(typer.Exit):
        OutputFile(tmp_path / "no" / "t.png", "--output")


def test_a_write_takes_over_the_hidden_file_a_killed_write_left(tmp_path: Path) -> None:
    (tmp_path / ".t-partial.png").write_bytes(b"half")  # a command killed while writing t.png
    with OutputFile(tmp_path / "t.png", "--output") as target:
        target.write(lambda path: path.write_bytes(b"whole"))
    assert [p.name for p in tmp_path.iterdir()] == ["t.png"]
    assert (tmp_path / "t.png").read_bytes() == b"whole"


def test_a_failed_write_leaves_nothing(tmp_path: Path) -> None:
    def fails(path: Path) -> None:
        path.write_bytes(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(typer.Exit), OutputFile(tmp_path / "t.png", "--output") as target:
        target.write(fails)
    assert list(tmp_path.iterdir()) == []
