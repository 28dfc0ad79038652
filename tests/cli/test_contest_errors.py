"""The one home of `tournament`'s and `analyze`'s one-line errors while they play contests
(bestiary.commands.tournament._one_line_errors): each failure becomes one line and its exit status."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer

from bestiary.commands.common import EXIT_FAILURE, EXIT_INTERRUPTED
from bestiary.commands.tournament import _one_line_errors
from bestiary.store import StoreError

CACHE = Path("runs/x/analysis.db")


@pytest.mark.parametrize("raised, code, message", [
    (StoreError("runs/x: no run.db"), EXIT_FAILURE, "error: runs/x: no run.db"),
    (ValueError("--address: cannot reach 10.0.0.1"), EXIT_FAILURE, "error: --address: cannot reach 10.0.0.1"),
    (PermissionError(13, "Permission denied"), EXIT_FAILURE, "error: --cache: [Errno 13] Permission denied"),
    (KeyboardInterrupt(), EXIT_INTERRUPTED,
     f"error: interrupted; the same command continues (results so far are in {CACHE})"),
])
def test_each_failure_is_one_line_with_its_exit_status(raised, code, message, capsys):
    with pytest.raises(typer.Exit) as exit_, _one_line_errors(CACHE, "--cache", StoreError, ValueError):
        raise raised
    assert exit_.value.exit_code == code
    err = capsys.readouterr().err
    assert err == message + "\n"


def test_errors_not_listed_are_not_hidden():
    """Only the listed errors (and OSError, Ctrl-C) are messages; a bug still shows as itself."""
    with pytest.raises(ValueError, match="a bug"), _one_line_errors(CACHE, "--cache", StoreError):
        raise ValueError("a bug")
