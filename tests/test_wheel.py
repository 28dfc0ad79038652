"""An installed Bestiary: what the wheel holds, a new virtual environment that runs it from
anywhere, and what its first run says (the compile notice, hints named as the user typed them).

The end-to-end test (marked `wheel`, about two minutes) builds the wheel from a copy of the
source, installs it into a new virtual environment under the test's temporary directory, and
from a directory outside the checkout runs `genome examples`, a one-generation evolve (numba's
cache empty: the first run compiles, and says so), a second one (which does not), a contest
video and the run's report. The dependencies come from a wheelhouse outside the repository
($BESTIARY_WHEELHOUSE, default ~/.cache/bestiary/wheelhouse), filled from the package index the
first time and whenever the requirements change, so later runs install offline.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
from rich.console import Console

from bestiary.commands import common
from bestiary.commands.evolve import _Bars
from bestiary.examples import DESCRIPTIONS
from bestiary.genome.io import example_names

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "bestiary"
NOT_SHIPPED = {"viz/web/BUILD.md"}  # how the three.js bundle was made: for developers, read by nothing
OFFLINE = ("NewConnectionError", "Temporary failure in name resolution", "Network is unreachable",
           "ConnectTimeoutError", "No route to host")  # pip could not reach the index at all
TINY = ["--population", "4", "--generations", "1", "--seconds", "0.5", "--workers", "1", "--seed", "1"]


def _wheelhouse() -> Path:
    if os.environ.get("BESTIARY_WHEELHOUSE"):
        return Path(os.environ["BESTIARY_WHEELHOUSE"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "bestiary" / "wheelhouse"


def _pip(python: Path | str, *args: str | Path, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(python), "-m", "pip", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel `pip wheel .` builds, from a copy of the source (the build leaves nothing in
    the work tree)."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    done = _pip(sys.executable, "wheel", "--no-deps", "--quiet", "-w", tmp, source, timeout=300)
    if done.returncode and ("satisfies the requirement setuptools" in done.stderr
                            or any(s in done.stderr for s in OFFLINE)):
        pytest.skip("the build backend cannot be installed here (no package index)")
    assert done.returncode == 0, done.stderr[-2000:]
    (built,) = tmp.glob("bestiary-*.whl")
    return built


# --- what the wheel holds ---


@pytest.mark.xdist_group("wheel")  # one worker builds the wheel for the three
def test_the_wheel_ships_the_examples_and_the_licence(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    for example in example_names():
        assert f"bestiary/examples/genomes/{example}.json" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(wheel).read(metadata).decode()
    assert "License-Expression: MIT" in text
    assert "Requires-Dist: pillow>=10.1" in text  # imported by the videos, not only through matplotlib
    assert "Provides-Extra: ray" in text


@pytest.mark.xdist_group("wheel")
def test_the_wheel_holds_every_file_of_the_package(wheel: Path) -> None:
    """Every file under src/bestiary but caches ships: package data missing from pyproject's
    [tool.setuptools.package-data] (a new asset, example or font) fails here, by name."""
    names = set(zipfile.ZipFile(wheel).namelist())
    files = {p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"}
    assert {"viz/web/three.bundle.min.js", "viz/web/replay.js", "examples/genomes/worm.json"} <= files
    missing = sorted(f for f in files - NOT_SHIPPED if f"bestiary/{f}" not in names)
    assert not missing, f"not in the wheel (add them to [tool.setuptools.package-data]): {missing}"
    from bestiary.viz.report import ASSETS

    assert all(f"bestiary/viz/web/{a}" in names for a in ASSETS)


# --- a new virtual environment, outside the checkout ---


def _install(python: Path, wheel: Path) -> None:
    """Install `wheel` with its dependencies into the environment of `python`: from the
    wheelhouse alone if it has them all, else fetched into it from the index first."""
    house = _wheelhouse()
    house.mkdir(parents=True, exist_ok=True)
    offline = ("install", "--quiet", "--no-index", "--find-links", house, wheel)
    if _pip(python, *offline).returncode == 0:
        return
    fetched = _pip(python, "download", "--quiet", "--dest", house, wheel)
    for own in house.glob("bestiary-*.whl"):  # the wheel under test is never taken from there
        own.unlink()
    if fetched.returncode and any(s in fetched.stderr for s in OFFLINE):
        pytest.skip(f"no package index, and {house} lacks some dependencies")
    assert fetched.returncode == 0, fetched.stderr[-3000:]
    done = _pip(python, *offline)
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.mark.wheel
@pytest.mark.xdist_group("wheel")
def test_the_wheel_installed_in_a_new_venv_runs_from_anywhere(wheel: Path, tmp_path: Path) -> None:
    started = time.perf_counter()
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    python, exe = venv / "bin" / "python", venv / "bin" / "bestiary"
    _install(python, wheel)
    installed = time.perf_counter()

    work = tmp_path / "elsewhere"  # not the checkout: nothing of the source tree is importable
    work.mkdir()
    hidden = {str(ROOT / ".venv" / "bin"), str(venv / "bin")}  # so hints name the script as typed
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env.update(PATH=os.pathsep.join(p for p in os.environ.get("PATH", "").split(os.pathsep) if p not in hidden),
               MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), NUMBA_CACHE_DIR=str(tmp_path / "numba"))

    def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
        done = subprocess.run([str(exe), *args], cwd=work, env=env, capture_output=True, text=True,
                              timeout=timeout)
        assert done.returncode == 0, f"bestiary {' '.join(args)}:\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
        return done

    where = subprocess.run([str(python), "-c", "import bestiary; print(bestiary.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert Path(where).is_relative_to(venv) and not Path(where).is_relative_to(ROOT), where

    listed = cli("genome", "examples").stdout
    assert all(name in listed for name in DESCRIPTIONS), listed

    first = cli("evolve", *TINY, "--out", "run")
    assert (work / "run" / "run.db").is_file()
    assert first.stdout.startswith("gen   0  A: best ")
    assert first.stderr.count(common.COMPILING) == 1, first.stderr  # numba's cache was empty: it compiled
    assert f"Next: `{exe} status run`, `{exe} plot run`." in first.stderr  # as typed: exe is not on PATH
    again = cli("evolve", *TINY, "--out", "run2")
    assert common.COMPILING not in again.stderr, again.stderr  # once

    cli("contest", "example:worm", "example:reacher", "--seconds", "0.5", "--video", "x.mp4")
    assert (work / "x.mp4").stat().st_size > 10_000  # frames drawn, labels in Pillow's font, ffmpeg's file

    cli("report", "run", "-o", "report", "--no-videos")
    page = (work / "report" / "index.html").read_text(encoding="utf-8")
    assert "web/three.bundle.min.js" in page and "web/replay.js" in page
    from bestiary.viz.report import ASSETS

    for asset in ASSETS:  # copied from the installed package
        assert (work / "report" / "web" / asset).stat().st_size > 0, asset
    print(f"installed in {installed - started:.0f} s, commands {time.perf_counter() - installed:.0f} s")


# --- the first run: numba's cache, the notice ---


def test_physics_compiled_sees_an_empty_cache(tmp_path: Path) -> None:
    """With NUMBA_CACHE_DIR an empty folder, the loop is not compiled; reading the cache
    compiled nothing (no file is written there)."""
    code = "from bestiary.commands.common import physics_compiled; print(physics_compiled())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]  # numba makes its folders on import, no more


def test_physics_compiled_after_a_contest() -> None:
    import bestiary

    a, b = bestiary.load_genome("example:reacher"), bestiary.load_genome("example:worm")
    bestiary.compete(a, b, bestiary.ContestConfig(seconds=0.2))  # compiles or loads, and caches
    assert common.physics_compiled() is True


def test_physics_compiled_does_not_know_without_numba_s_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    from bestiary.world import loop

    monkeypatch.setattr(loop, "_advance", lambda *args: None)  # as under NUMBA_DISABLE_JIT
    assert common.physics_compiled() is None


def _bars(compiling: bool, monkeypatch: pytest.MonkeyPatch) -> tuple[_Bars, io.StringIO]:
    err = io.StringIO()
    monkeypatch.setattr(common, "console", lambda stderr=False: Console(file=err, width=200))  # a pipe: no bar
    return _Bars(banner="Evolving into runs/x: ...", compiling=compiling), err


def test_the_bars_say_once_that_the_loop_compiles(monkeypatch: pytest.MonkeyPatch) -> None:
    bars, err = _bars(True, monkeypatch)
    with bars:
        bars.batch(0, "viability", 8)
        assert bars.bar.tasks[0].description == "gen 0 viability (compiling)"
        bars.advance(0, 8)
        assert bars.bar.tasks[0].description == "gen 0 viability (compiling)"
        bars.advance(1, 8)  # the first task done: compiled
        assert bars.bar.tasks[0].description == "gen 0 viability"
        bars.batch(0, "contests", 3)
        assert bars.bar.tasks[-1].description == "gen 0 contests"
    assert err.getvalue().splitlines() == ["Evolving into runs/x: ...", common.COMPILING]


def test_the_bars_say_nothing_of_compiling_on_a_warm_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    bars, err = _bars(False, monkeypatch)
    with bars:
        bars.batch(0, "viability", 8)
        assert bars.bar.tasks[0].description == "gen 0 viability"
    assert common.COMPILING not in err.getvalue()


def test_evolve_tells_of_the_compile_when_the_cache_is_cold(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    from bestiary.cli import app

    runner = CliRunner()
    for cold, run in ((True, "cold"), (False, "warm")):
        monkeypatch.setattr(common, "physics_compiled", lambda cold=cold: not cold)
        result = runner.invoke(app, ["evolve", *TINY, "--out", str(tmp_path / run)])
        assert result.exit_code == 0, result.output
        assert result.stderr.count(common.COMPILING) == (1 if cold else 0), result.stderr
        assert result.stderr.splitlines()[0].startswith(f"Evolving into {tmp_path / run}")


def test_a_contest_tells_of_the_compile_when_the_cache_is_cold(monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    from bestiary.cli import app

    runner = CliRunner()
    for cold in (True, False):
        monkeypatch.setattr(common, "physics_compiled", lambda cold=cold: not cold)
        result = runner.invoke(app, ["contest", "example:still", "--solo", "--seconds", "0.1"])
        assert result.exit_code == 0, result.output
        assert result.stderr.count(common.COMPILING) == (1 if cold else 0), result.stderr


# --- hints: the command as the user typed it ---


@pytest.fixture
def tools(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A bin folder with a `bestiary` script and a `python`, and a working directory beside it."""
    bin_ = tmp_path / "venv" / "bin"
    bin_.mkdir(parents=True)
    for name in ("bestiary", "python"):
        (bin_ / name).write_text("#!/bin/sh\n")
        (bin_ / name).chmod(0o755)
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.chdir(tmp_path)
    return bin_


def test_program_is_the_script_as_typed(tools: Path) -> None:
    assert common.program("venv/bin/bestiary") == "venv/bin/bestiary"
    assert common.program(str(tools / "bestiary")) == "venv/bin/bestiary"  # under the working directory
    os.chdir(tools)
    assert common.program(str(tools / "bestiary")) == "./bestiary"  # not a bare name PATH would look up


def test_program_is_bestiary_when_path_finds_that_script(tools: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tools))
    assert common.program(str(tools / "bestiary")) == "bestiary"
    other = tools.parent / "other"
    other.mkdir()
    shutil.copy(tools / "bestiary", other / "bestiary")
    assert common.program(str(other / "bestiary")) == "venv/other/bestiary"  # PATH finds another one


def test_program_under_python_m(tools: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cli, main = str(PACKAGE / "cli.py"), str(PACKAGE / "__main__.py")
    monkeypatch.setattr(sys, "executable", str(tools / "python"))
    assert common.program(cli) == "venv/bin/python -m bestiary.cli"
    assert common.program(main) == "venv/bin/python -m bestiary"
    monkeypatch.setenv("PATH", str(tools))
    assert common.program(cli) == "python -m bestiary.cli"


def test_program_is_bestiary_when_argv0_is_not_bestiary_s(tools: Path) -> None:
    for argv0 in ("", "-c", "/usr/lib/python3/site-packages/pytest/__main__.py", str(tools / "python"),
                  "venv/bin/missing/bestiary"):
        assert common.program(argv0) == "bestiary", argv0


def test_hints_name_the_command_as_invoked(tools: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "argv", ["venv/bin/bestiary", "evolve"])
    assert common.command("status", "runs/x") == "`venv/bin/bestiary status runs/x`"
    assert common.command("resume", "runs/a b") == "`venv/bin/bestiary resume 'runs/a b'`"
    message = "runs/x already exists; use `bestiary resume runs/x` to continue a run there (`bestiary.resume`)"
    assert common.as_invoked(message) == ("runs/x already exists; use `venv/bin/bestiary resume runs/x` to "
                                          "continue a run there (`bestiary.resume`)")
    monkeypatch.setattr(sys, "argv", ["/usr/lib/python3/site-packages/pytest/__main__.py"])
    assert common.command("status", "runs/x") == "`bestiary status runs/x`"
    assert common.as_invoked(message) == message


def test_a_real_invocation_hints_with_its_own_path(tmp_path: Path) -> None:
    """`.venv/bin/bestiary` run by its path (not on PATH): the error's hint names that path; the
    usage error's "see ... --help" too."""
    exe = Path(sys.executable).parent / "bestiary"
    if not exe.is_file():
        pytest.skip(f"no console script beside {sys.executable}")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "stray").write_text("")
    env = {**os.environ, "PATH": "/usr/bin:/bin", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    done = subprocess.run([str(exe), "evolve", *TINY, "--out", "run"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    assert f"use `{exe} resume run`" in done.stderr, done.stderr
    bad = subprocess.run([str(exe), "evolve", "--population", "abc"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and f"(see {exe} evolve --help)" in bad.stderr, bad.stderr
