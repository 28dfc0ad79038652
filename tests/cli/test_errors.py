"""Bad command lines, each with the one-line message and the exit status it must give.

Every case runs with a narrow COLUMNS on a pipe (CliRunner's streams are not terminals), so a
message that wrapped would show here as more than one line. A case also checks that nothing is
printed to standard output and that no file, whole or partial, is left where it was refused.
The run-directory cases (`evolve --out F/sub`, `resume FILE`, damaged runs) are tested with
the run store.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bestiary.cli import app

EXAMPLES = Path(__file__).parents[2] / "examples" / "genomes"
WORM, STILL = (str(EXAMPLES / f"{n}.json") for n in ("worm", "still"))
runner = CliRunner(env={"COLUMNS": "30"})

USAGE, FAILURE = 2, 1

# (command line, the key part of the message, exit status). In the command lines, {run} is a
# tiny complete run, {tmp} an empty directory, {file} a regular file in it, {ro} a directory
# nobody may write into; {worm} and {still} are example genomes, {bushy} a valid genome that grows
# past the part bound (so it cannot enter a contest).
CASES = [
    # values of the wrong type, for any command: typer's own checks, said on one line
    ("evolve --population abc", "error: --population: 'abc' is not a valid integer (see bestiary evolve --help)", USAGE),
    ("evolve --survival x", "error: --survival: 'x' is not a valid number", USAGE),
    ("evolve --seed 1.5", "error: --seed: '1.5' is not a valid integer", USAGE),
    ("evolve --pattern best", "error: --pattern: 'best' is not one of 'all-vs-all', 'random', 'k-random', "
                              "'tournament', 'all-vs-best'", USAGE),
    ("evolve --population", "error: option '--population' requires an argument", USAGE),
    ("evolve --popu 3", "error: no such option: --popu", USAGE),
    ("contest {worm} --seconds soon", "error: --seconds: 'soon' is not a valid number", USAGE),
    ("best {run} --gen last", "error: --gen: 'last' is not a valid integer (see bestiary best --help)", USAGE),
    ("genome random --seed x", "error: --seed: 'x' is not a valid integer (see bestiary genome random --help)", USAGE),
    ("status {run} {run}", "error: got unexpected extra argument(s)", USAGE),
    ("contest", "error: missing argument 'a' (see bestiary contest --help)", USAGE),
    ("evolv", "error: no such command 'evolv'. Did you mean 'evolve'? (see bestiary --help)", USAGE),
    ("genome chek", "error: no such command 'chek'", USAGE),
    # values out of range, and options that do not go together
    ("evolve --population 1 --out {tmp}/run", "error: population: 1 is outside [2, 10000]", USAGE),
    ("contest {worm} {still} --seconds -1", "error: --seconds: -1.0 is outside ", USAGE),
    ("contest {worm} --solo {still}", "error: --solo takes one genome file, but two were given", USAGE),
    ("contest {worm}", "error: B: the opponent's genome file is missing (or give --solo for one creature alone)",
     USAGE),
    # files to write: checked before any work, refused on one line, nothing left behind
    ("best {run} -o {tmp}/missing/g.json", "error: --output: cannot write {tmp}/missing/g.json: "
                                           "no such directory {tmp}/missing", FAILURE),
    ("best {run} -o {file}/g.json", "error: --output: cannot write {file}/g.json: {file} is a file, "
                                    "not a directory", FAILURE),
    ("best {run} -o {tmp}", "error: --output: {tmp} is a directory, not a file", FAILURE),
    ("best {run} -o {ro}/g.json", "error: --output: cannot write {ro}/g.json: permission denied", FAILURE),
    ("plot {run} -o {tmp}/missing/f.png", "error: --output: cannot write {tmp}/missing/f.png: "
                                          "no such directory {tmp}/missing", FAILURE),
    ("plot {run} -o {ro}/f.png", "error: --output: cannot write {ro}/f.png: permission denied", FAILURE),
    ("plot {run} -o {tmp}/f.xyz", "error: --output: '.xyz' is not an image format (use one of ", FAILURE),
    ("plot {run} -o {tmp}/fitness", "error: --output: {tmp}/fitness has no suffix to say its image format", FAILURE),
    ("export {worm} --mjcf {ro}/w.xml", "error: --mjcf: cannot write {ro}/w.xml: permission denied", FAILURE),
    ("export {worm} --mjcf {file}/w.xml", "error: --mjcf: cannot write {file}/w.xml: {file} is a file", FAILURE),
    ("export {bushy} {worm} --mjcf {tmp}/arena.xml", "error: cannot export: creature a: too many parts", FAILURE),
    ("contest {worm} {still} --video {tmp}/v.avi", "error: --video: '.avi' is not a video format (use .mp4 or .gif)",
     FAILURE),
    ("contest {worm} {still} --video {tmp}/v", "error: --video: {tmp}/v has no suffix to say its format", FAILURE),
    ("contest {worm} {still} --video {tmp}/missing/v.gif", "error: --video: cannot write {tmp}/missing/v.gif: "
                                                           "no such directory {tmp}/missing", FAILURE),
    ("contest {worm} {still} --video {file}/v.mp4", "error: --video: cannot write {file}/v.mp4: {file} is a file",
     FAILURE),
    ("contest {worm} {still} --video {ro}/v.mp4", "error: --video: cannot write {ro}/v.mp4: permission denied",
     FAILURE),
]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("errors") / "run"
    args = ["evolve", "--population", "4", "--generations", "1", "--seconds", "0.2", "--workers", "1", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def bushy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The worm with three copies of its segment on each segment, six deep: far over 40 parts."""
    worm = json.loads(Path(WORM).read_text())
    segment = worm["nodes"][1]
    segment["recursive_limit"] = 6
    segment["connections"] = [{**segment["connections"][0], "face": face} for face in ("+x", "+y", "-y")]
    path = tmp_path_factory.mktemp("genomes") / "bushy.json"
    path.write_text(json.dumps(worm))
    return path


@pytest.fixture(scope="module")
def read_only(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory in which creating a file fails with "permission denied", for root too."""
    if os.geteuid() != 0:
        directory = tmp_path_factory.mktemp("read-only")
        directory.chmod(0o555)
        return directory
    # Root writes through any mode bits; sysfs refuses new files even to root.
    directory = Path("/sys")
    try:
        os.close(os.open(directory / "bestiary-probe", os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except PermissionError:
        return directory
    except OSError:
        pass
    else:
        (directory / "bestiary-probe").unlink()
    pytest.skip("no directory here refuses root's new files")


def _fill(text: str, paths: dict[str, str]) -> str:
    for key, value in paths.items():
        text = text.replace("{" + key + "}", value)
    return text


@pytest.mark.parametrize("line, message, status", CASES, ids=[c[0] for c in CASES])
def test_a_bad_command_line_is_one_clear_line(line: str, message: str, status: int, tiny_run: Path,
                                              read_only: Path, bushy: Path, tmp_path: Path) -> None:
    (tmp_path / "a-file").write_text("not a directory\n")
    paths = {"run": str(tiny_run), "tmp": str(tmp_path), "file": str(tmp_path / "a-file"), "ro": str(read_only),
             "worm": WORM, "still": STILL, "bushy": str(bushy)}
    before = {p.name for p in (*tmp_path.iterdir(), *read_only.iterdir())}
    run_before = sorted(p.name for p in tiny_run.iterdir())
    result = runner.invoke(app, _fill(line, paths).split())
    assert result.exit_code == status, result.output
    assert result.stdout == ""
    [printed] = result.stderr.splitlines()  # one line, even at COLUMNS=30
    assert _fill(message, paths) in printed
    assert "Traceback" not in result.output
    assert {p.name for p in (*tmp_path.iterdir(), *read_only.iterdir())} == before  # nothing half-written
    assert sorted(p.name for p in tiny_run.iterdir()) == run_before

