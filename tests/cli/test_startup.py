"""The CLI starts without MuJoCo: `bestiary --help` (and every command's module) must not pay for
loading the simulator, which only the commands that simulate import, when they run.

Each check runs in a fresh interpreter and reads `sys.modules` there: deterministic, not a timing.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("mujoco", "numba")  # the simulator, and the compiler of its loop and of the brains


def _loaded_after(code: str) -> list[str]:
    """The HEAVY modules (and their submodules) loaded in a new interpreter after running `code`."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize("code", ["import bestiary.cli", "import bestiary.trial", "import bestiary.evolution.config",
                                  "import bestiary; bestiary.ContestConfig; bestiary.RunConfig"])
def test_importing_the_cli_does_not_import_mujoco(code):
    """The CLI, and what its modules load at import: a trial's and a run's configuration (also
    through the package's API)."""
    assert _loaded_after(code) == []


@pytest.mark.parametrize("args", [["--help"], ["evolve", "--help"], ["status", "--help"], ["contest", "--help"]])
def test_help_does_not_import_mujoco(args):
    """Help builds every option and its default (a RunConfig, a ContestConfig) without the simulator."""
    code = ("import contextlib, io\nfrom bestiary.cli import app\n"
            "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
            f"    app({args!r}, prog_name='bestiary')")
    assert _loaded_after(code) == []


def test_the_probe_sees_mujoco_when_it_is_loaded():
    """The check can fail: a command that simulates does bring MuJoCo in."""
    assert "mujoco" in _loaded_after("import bestiary.contest")
    assert "mujoco" in _loaded_after("from bestiary.contest import ContestConfig")
