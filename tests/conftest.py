"""Shared test set-up."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

import bestiary  # noqa: F401  (first, so it picks MuJoCo's headless GL backend before MuJoCo loads)


def kill_after_generations(child: subprocess.Popen, run: Path, generations: int = 2, timeout: float = 60.0,
                           settle: float = 0.15) -> None:
    """SIGKILL `child` (an evolution writing the run directory `run`, with its stderr a pipe) once
    run.db holds `generations` complete generations and `settle` more seconds have passed (into the
    next one); fails, with the child's stderr, if it ended first or `timeout` seconds went by."""
    db_path = run / "run.db"
    deadline = time.monotonic() + timeout
    complete = -1
    while time.monotonic() < deadline and child.poll() is None:
        if db_path.exists():
            try:
                with sqlite3.connect(db_path, timeout=1) as db:
                    complete = db.execute("SELECT COUNT(*) FROM generations").fetchone()[0]
            except sqlite3.OperationalError:
                pass  # being created or written: look again
        if complete >= generations:
            time.sleep(settle)
            break
        time.sleep(0.02)
    assert child.poll() is None, child.stderr.read().decode() if child.stderr else "the child ended"
    assert complete >= generations, f"{db_path}: {complete} complete generations after {timeout:g} s"
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    if child.stderr:
        child.stderr.close()


@pytest.fixture
def kill_mid_run() -> Callable[..., None]:
    """`kill_after_generations`, for tests that kill an evolution in a subprocess mid-run."""
    return kill_after_generations
