"""Progress with a count and the time left where a command works for long (issue 28 item 5):
`contest --video` (frames rendered of all) and `report` (champions done of all), on a terminal;
nothing on a pipe."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest
from rich.console import Console
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.commands import common

runner = CliRunner()


@pytest.fixture
def terminal(monkeypatch: pytest.MonkeyPatch) -> io.StringIO:
    """Standard error as a 100-column terminal (what the bars draw, escapes and all)."""
    drawn = io.StringIO()
    plain = common.console

    def console(stderr: bool = False) -> Console:
        return Console(file=drawn, force_terminal=True, width=100, color_system=None) if stderr else plain(stderr)

    monkeypatch.setattr(common, "console", console)
    return drawn


def _states(drawn: str) -> list[str]:
    """The bar's states as drawn, one per redraw."""
    return [" ".join(s.split()) for s in re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "\r", drawn).split("\r") if s.strip()]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("progress") / "tiny"
    result = runner.invoke(app, ["evolve", "--population", "4", "--generations", "2", "--seconds", "0.3",
                                 "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_contest_video_counts_the_frames_with_the_time_left(tmp_path: Path, terminal: io.StringIO) -> None:
    video = tmp_path / "c.mp4"
    result = runner.invoke(app, ["contest", "example:reacher", "example:worm", "--seconds", "0.3", "--video",
                                 str(video), "--size", "160x120"])
    assert result.exit_code == 0, result.output
    frames = re.search(r"wrote .* \((\d+) frames", terminal.getvalue())
    assert frames, terminal.getvalue()
    total = int(frames[1])
    states = [s for s in _states(terminal.getvalue()) if s.startswith("rendering c.mp4")]
    assert states, terminal.getvalue()
    assert f" {total}/{total} frames " in states[-1] and " left " in states[-1], states[-1]
    assert all(re.search(rf" \d+/{total} frames ", s) and " left " in s for s in states), states


def test_contest_video_on_a_pipe_draws_no_bar(tmp_path: Path) -> None:
    result = runner.invoke(app, ["contest", "example:reacher", "example:worm", "--seconds", "0.2", "--video",
                                 str(tmp_path / "c.gif"), "--size", "160x120"])
    assert result.exit_code == 0, result.output
    assert "rendering" not in result.stderr and re.search(r"\d+/\d+ frames", result.stderr) is None
    assert result.stderr.strip().splitlines()[-1].startswith(f"wrote {tmp_path / 'c.gif'}")


def test_render_tells_each_frame_done_of_all(tmp_path: Path) -> None:
    from bestiary.contest import ContestConfig, Recording, run_contest
    from bestiary.genome.io import load
    from bestiary.viz.render import VideoOptions, render_recording

    record = Recording(fps=15)
    run_contest(load("example:reacher"), None, ContestConfig(seconds=0.3), record=record)
    n = len(record.frames)
    for suffix, extra in ((".mp4", 0), (".gif", min(n, 8))):  # a GIF renders its palette's samples first
        told: list[tuple[int, int]] = []
        render_recording(record, tmp_path / f"v{suffix}", VideoOptions(width=64, height=48),
                         progress=lambda done, total, told=told: told.append((done, total)))
        assert told == [(k, n + extra) for k in range(n + extra + 1)], suffix


def test_report_counts_the_champions_with_the_time_left(tiny_run: Path, tmp_path: Path,
                                                        terminal: io.StringIO) -> None:
    result = runner.invoke(app, ["report", str(tiny_run), "-o", str(tmp_path / "report"), "--no-videos"])
    assert result.exit_code == 0, result.output
    states = _states(terminal.getvalue())
    counted = [s for s in states if " champions elapsed " in s]
    assert any(s.startswith("figures") and " 0/2 champions" in s for s in counted), states
    assert any(s.startswith("generation 1: contest") and " 1/2 champions" in s for s in counted), states
    assert re.search(r" 2/2 champions elapsed \d+:\d\d:\d\d left \d+:\d\d:\d\d$", counted[-1]), counted[-1]


def test_write_report_tells_each_step_with_the_champions_done(tiny_run: Path, tmp_path: Path) -> None:
    from bestiary.viz.report import ReportOptions, write_report

    told: list[tuple[str, int, int]] = []
    write_report(tiny_run, tmp_path / "r", ReportOptions(videos=False), progress=lambda *step: told.append(step))
    assert told == [("figures", 0, 2), ("generation 0: contest, replay, diagrams", 0, 2),
                    ("generation 1: contest, replay, diagrams", 1, 2), ("page", 2, 2)]


def test_the_time_left_counts_down_at_the_pace_so_far() -> None:
    from bestiary.commands.common import Bar, _TimeLeft

    now = [0.0]
    bar = Bar("champions", "champions", clock=lambda: now[0])
    left = _TimeLeft()

    def shown() -> str:
        return left.render(bar.bar.tasks[-1]).plain

    bar(0, 4)
    assert shown() == "-:--:--"  # nothing done yet: no pace
    now[0] = 10.0
    bar(1, 4)
    assert shown() == "0:00:30"  # 3 more at 10 s each
    now[0] = 15.0
    assert shown() == "0:00:25"  # counting down meanwhile
    now[0] = 30.0
    bar(2, 4)
    assert shown() == "0:00:30"  # 2 more at 15 s each
    now[0] = 70.0
    assert shown() == "0:00:00"  # late: never below nothing
    bar(4, 4)
    assert shown() == "0:00:00"
