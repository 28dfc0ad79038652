"""The README's Python snippet, exactly as written there, runs as a plain script."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def python_snippet() -> str:
    """The README's first ```python block."""
    match = re.search(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), re.S | re.M)
    assert match, "README.md has no ```python block"
    return match.group(1)


def test_the_snippet_uses_packaged_examples_and_writes_a_run() -> None:
    snippet = python_snippet()
    assert 'load_genome("example:' in snippet  # works outside the source tree
    assert "examples/genomes" not in snippet
    assert 'out="runs/nb"' in snippet


def test_the_readme_snippet_runs_as_a_script(tmp_path: Path) -> None:
    script = tmp_path / "snippet.py"
    script.write_text(python_snippet(), encoding="utf-8")
    env = {**os.environ, "MUJOCO_GL": "egl"}
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "runs" / "nb" / "run.db").is_file()
    assert (tmp_path / "champ.json").is_file()
    assert "already exists" not in done.stderr  # no worker re-ran the script
