"""Process pools started from a plain script: workers never re-run the script's top level."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

UNGUARDED = """
import os, sys
from bestiary.compute import Check, ProcessEvaluator, crashed
from bestiary.genome.model import Genome, Node

with open(sys.argv[1], "a") as f:  # one line per run of this top level
    f.write(f"{os.getpid()}\\n")
tasks = [Check(Genome((Node((0.1, 0.1, 0.1)),)), None)] * 4
with ProcessEvaluator(2, crashed) as pool:
    assert pool.evaluate(tasks) == [crashed(t) for t in tasks]
print("done")
"""

GUARDED_MAIN_FUNCTION = """
import os
from bestiary.compute import ProcessEvaluator

def where(task):
    return os.getpid()

if __name__ == "__main__":
    with ProcessEvaluator(2, where) as pool:
        pids = pool.evaluate(list(range(4)))
    print(os.getpid() not in pids)
"""


def run_script(tmp_path: Path, text: str, *args: str) -> subprocess.CompletedProcess[str]:
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(text))
    return subprocess.run([sys.executable, str(script), *args], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)


def test_an_unguarded_script_runs_its_top_level_once(tmp_path: Path) -> None:
    log = tmp_path / "runs.txt"
    done = run_script(tmp_path, UNGUARDED, str(log))
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "done"
    assert len(log.read_text().splitlines()) == 1  # workers did not import the script


def test_a_task_function_defined_in_a_guarded_main_still_runs_in_workers(tmp_path: Path) -> None:
    done = run_script(tmp_path, GUARDED_MAIN_FUNCTION)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "True"
