"""`bestiary report` and the live views (`status --follow`, `report --follow`), on a real tiny run.

The report is opened in a real headless browser (Debian's `chromium`, which `make test` installs
as root when missing; skipped without it): no console errors, the replay drawn, the 3D canvas not
blank, and a screenshot kept in tests/artifacts/report.png. The live views follow a copy of the
run written generation by generation by the test while the command runs in another process.
"""

from __future__ import annotations

import html.parser
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from importlib import resources
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.contest import ContestConfig, Recording, run_contest
from bestiary.develop import develop
from bestiary.evolution.run import open_run
from bestiary.genome.io import load
from bestiary.palette import CREATURE_RGBA
from bestiary.store import Store
from bestiary.viz import report
from bestiary.viz.render import Scene

pytestmark = pytest.mark.xdist_group("report")  # one worker runs them all: the tiny run and its report are made once
runner = CliRunner(env={"COLUMNS": "200"})
ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
BESTIARY = [sys.executable, "-c", "from bestiary.cli import app; app()"]
SECONDS = 0.5


def run(*args: str | Path):  # type: ignore[no-untyped-def]
    return runner.invoke(app, [str(a) for a in args])


def output(result) -> str:  # type: ignore[no-untyped-def]
    return " ".join((result.output + (result.stderr if result.stderr_bytes is not None else "")).split())


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "tiny"
    result = run("evolve", "--population", "4", "--generations", "3", "--seconds", str(SECONDS), "--workers", "1",
                 "--seed", "2", "--out", out)
    assert result.exit_code == 0, output(result)
    # what `bestiary analyze` leaves (figures and numbers), drawn here to keep the test short
    (out / "analysis").mkdir()
    for k, name in enumerate(("ciao", "master", "dominance", "panel", "strategies")):
        Image.new("RGB", (60, 40), (40 * k, 90, 160)).save(out / "analysis" / f"{name}.png")
    (out / "analysis" / "analysis.json").write_text(json.dumps({"dominance": [
        {"level": 1, "species": 0, "generation": 0}, {"level": 2, "species": 1, "generation": 2}],
        "lead_changes": [{"says": "A's reach beats B's cover from generation 0"},
                         {"says": "B's push the opponent beats A's reach from generation 2 (a new strategy)"}],
        "adaptivity": [{"generation": 2, "species": 1, "home": 4, "reached_home": 4, "moved": 8, "reached_moved": 7,
                        "adaptive": True}, {"generation": 2, "species": 0, "home": 4, "reached_home": 0, "moved": 8,
                                            "reached_moved": 0, "adaptive": False}]}))
    return out


@pytest.fixture(scope="module")
def made(tiny_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The report folder of the tiny run, written by the command."""
    out = tmp_path_factory.mktemp("made") / "report"
    result = run("report", tiny_run, "-o", out)
    assert result.exit_code == 0, output(result)
    assert f"wrote {out / 'index.html'}" in output(result)
    return out


class _Links(html.parser.HTMLParser):
    """Every file an HTML page refers to (src, href, poster, data-src) and the status table's cells."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.rows: list[list[str]] = []
        self._in_status = False
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.links += [v for k, v in attrs if k in ("src", "href", "poster", "data-src") and v]
        if tag == "table" and a.get("class") == "status":
            self._in_status = True
        elif tag == "tr" and self._in_status:
            self.rows.append([])
        elif tag in ("td", "th") and self._in_status:
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "table":
            self._in_status = False
        elif tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def _page(folder: Path) -> tuple[str, _Links]:
    text = (folder / "index.html").read_text(encoding="utf-8")
    links = _Links()
    links.feed(text)
    return text, links


def _replay(path: Path) -> dict:
    text = path.read_text(encoding="utf-8")
    key = path.stem
    prefix = f'window.BESTIARY_REPLAYS["{key}"] = '
    assert prefix in text
    return json.loads(text.split(prefix, 1)[1].rstrip().rstrip(";"))


# --- the folder ---


def test_every_linked_file_exists_and_nothing_is_fetched_from_elsewhere(made: Path) -> None:
    text, links = _page(made)
    assert links.links, "the page links nothing"
    for link in links.links:
        assert not re.match(r"[a-z]+:", link), f"{link}: the page must work from disk, offline"
        if link.startswith("#"):  # a place on the page itself
            assert f'id="{link[1:]}"' in text, f"{link} is linked but not on the page"
            continue
        assert (made / link).is_file(), f"{link} is linked but missing"
    for asset in report.ASSETS:  # the package's own files, copied
        assert f"web/{asset}" in links.links
        packaged = resources.files("bestiary.viz").joinpath("web", asset)
        assert (made / "web" / asset).read_bytes() == packaged.read_bytes()
    assert "http-equiv" not in text  # a complete run's page does not reload itself
    assert 'data-state="complete"' in text


def test_the_status_table_holds_the_numbers_of_bestiary_status(made: Path, tiny_run: Path) -> None:
    status = run("status", tiny_run)
    assert status.exit_code == 0, output(status)
    lines = status.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.split()[:3] == ["gen", "contests", "cut"])
    expected = [line.split() for line in lines[header + 1:header + 4]]
    _, links = _page(made)
    assert links.rows[0][:4] == ["gen", "contests", "cut", "A fit"]
    assert links.rows[1:] == expected
    assert [r[0] for r in links.rows[1:]] == ["0", "1", "2"]


def test_the_figures_and_the_analyses_are_there(made: Path) -> None:
    for name in ("fitness", "sizes"):
        assert Image.open(made / "figures" / f"{name}.png").size[0] > 400
    text, links = _page(made)
    assert [link for link in links.links if link.startswith("analysis/")] == [
        f"analysis/{n}.png" for n in ("ciao", "master", "dominance", "panel", "strategies")]
    assert "Dominance tournament" in text and "<td>2</td><td>B</td><td>2</td>" in text
    assert "<li>A&#x27;s reach beats B&#x27;s cover from generation 0</li>" in text
    assert "B&#x27;s push the opponent beats A&#x27;s reach from generation 2 (a new strategy)" in text
    assert "B of generation 2 (7 of 8 contests with the cube moved), of 2 tested." in text


def test_the_gallery_shows_the_first_champion_of_each_strategy_with_its_still(made: Path) -> None:
    from bestiary.analysis.strategy import strategies
    from bestiary.trial import Behaviour

    shown = json.loads((made / "report.json").read_text())["champions"]
    expected: dict[str, str] = {}
    for c in sorted((c["champion"] for c in shown.values()), key=lambda c: c["generation"]):
        for k, b in enumerate(c["result"]["behaviour"]):
            d = c["result"]["distance"][k]
            label = " + ".join(strategies(Behaviour(**b), d)) or "no named strategy"
            expected.setdefault(label, f'{"AB"[c["species"][k]]} of generation {c["generation"]}')
    text, links = _page(made)
    gallery = text.split('<section id="gallery">', 1)[1].split("</section>", 1)[0]
    assert expected and gallery.count('<figure class="strategy">') == len(expected)
    for label, who in expected.items():
        assert f"<b>{html.escape(label, quote=True)}</b>" in gallery and who in gallery
    assert gallery.count('<img src="videos/gen-') == len(expected)  # each with its contest's still
    sides = sum(len(c["champion"]["result"]["behaviour"]) for c in shown.values())
    assert text.count('<p class="did">') == sides  # each card says what each side did


def test_each_champions_contest_has_a_video_a_poster_a_replay_and_diagrams(made: Path, tiny_run: Path) -> None:
    opened = open_run(tiny_run)
    _, links = _page(made)
    for g in (0, 1, 2):  # 3 generations: every one is shown
        frames = imageio.mimread(made / "videos" / f"gen-{g}.mp4")
        assert frames[0].shape == (240, 320, 3) and len(frames) == round(SECONDS * 30) + 1
        assert Image.open(made / "videos" / f"gen-{g}.png").size == (320, 240)
        assert f"videos/gen-{g}.png" in links.links and f"replays/gen-{g}.js" in links.links
        data = _replay(made / "replays" / f"gen-{g}.js")
        champions = [opened.best(g, s) for s in (0, 1)]
        parts = [len(develop(c).body.parts) for c in champions]
        owners = [b["creature"] for b in data["boxes"]]
        assert owners.count(0) == parts[0] and owners.count(1) == parts[1] and owners.count(-1) == 1  # the cube
        for box in data["boxes"]:
            if box["creature"] >= 0:
                assert box["rgba"] == pytest.approx(CREATURE_RGBA[box["creature"]], abs=1e-3)
        assert len(data["frames"]) == len(data["times"]) == len(frames)
        assert data["labels"] == [f"A gen {g}", f"B gen {g}"] and data["ground"]
        for s in "AB":
            svg = (made / "genomes" / f"gen-{g}-{s}.svg").read_text()
            assert 'id="node-0"' in svg


def test_the_replay_poses_are_the_bodies_of_the_recorded_contest() -> None:
    """Each box's pose in the replay is its body's (mj_forward's xpos, xquat) at that frame,
    up to the quaternion's sign: an independent path to the same numbers."""
    record = Recording(fps=30)
    run_contest(load("example:reacher"), load("example:worm"), ContestConfig(seconds=0.3), record=record)
    data = report.replay_data(record, ["reacher", "worm"])
    model, d = record.model, mujoco.MjData(record.model)
    geoms = [int(g) for ids in Scene.of(model).creatures for g in ids]
    assert data["labels"] == ["reacher", "worm"] and len(data["frames"]) == len(record.frames) == 10
    box_of = {}
    for k, g in enumerate(sorted(i for i in range(model.ngeom) if model.geom_type[i] == mujoco.mjtGeom.mjGEOM_BOX
                                 and model.geom_group[i] != 3)):
        box_of[g] = k
    moved = 0.0
    for f, qpos in enumerate(record.qpos):
        d.qpos[:] = qpos
        mujoco.mj_forward(model, d)
        pose = np.array(data["frames"][f]).reshape(-1, 7)
        for g in geoms:
            body = model.geom_bodyid[g]
            p = pose[box_of[g]]
            assert p[:3] == pytest.approx(d.xpos[body], abs=2e-4)
            q = d.xquat[body]
            assert min(np.abs(p[3:] - q).max(), np.abs(p[3:] + q).max()) < 2e-4
        moved = max(moved, float(np.abs(pose[:, :3] - np.array(data["frames"][0]).reshape(-1, 7)[:, :3]).max()))
    assert moved > 1e-3  # the creatures move: frames are not copies of the first
    assert len(data["distances"]) == len(data["frames"]) and all(len(x) == 2 for x in data["distances"])


@pytest.mark.parametrize("task, ground", [("walk", True), ("swim", False)])
def test_a_replay_without_a_cube(task: str, ground: bool) -> None:
    record = Recording(fps=30)
    run_contest(load("example:worm"), None, ContestConfig(seconds=0.2, task=task), record=record)
    data = report.replay_data(record, ["worm"])
    assert [b["creature"] for b in data["boxes"]] == [0] * len(develop(load("example:worm")).body.parts)
    assert data["distances"] == [] and data["ground"] is ground and data["labels"] == ["worm"]


def test_shown_generations() -> None:
    assert report.default_every(100) == 10 and report.default_every(3) == 1 and report.default_every(25) == 3
    assert report.shown_generations(5, 2) == [0, 2, 4]
    assert report.shown_generations(6, 2) == [0, 2, 4, 5]  # the last always
    assert report.shown_generations(1, 10) == [0] and report.shown_generations(0, 1) == []
    assert [report._every(k) for k in (1, 2, 3, 4, 11, 22)] == [
        "Every generation", "Every 2nd generation", "Every 3rd generation", "Every 4th generation",
        "Every 11th generation", "Every 22nd generation"]


def test_a_second_report_renders_nothing_again(tiny_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "r"
    report.write_report(tiny_run, out, report.ReportOptions(every=2, videos=False))
    _, links = _page(out)
    assert "replays/gen-0.js" in links.links and "replays/gen-2.js" in links.links
    assert "replays/gen-1.js" not in links.links and not list((out / "videos").iterdir())

    def played(*args, **kwargs):  # noqa: ANN002, ANN003
        raise AssertionError("a cached champions' contest was played again")

    monkeypatch.setattr("bestiary.contest.run_contest", played)
    report.write_report(tiny_run, out, report.ReportOptions(every=2, videos=False))
    assert (out / "replays" / "gen-2.js").is_file()


_KILLED = """
import os, sys
from pathlib import Path
import bestiary.viz.{module} as module

def killed(*args, **kwargs):
    path = next(a for a in args if isinstance(a, Path))
    path.write_bytes(b"half")  # half a file, then the process dies
    os._exit(9)

module.{name} = killed
from bestiary.viz.report import ReportOptions, write_report
write_report(sys.argv[1], sys.argv[2], ReportOptions(videos={videos}))
"""


@pytest.mark.parametrize("module, name, videos", [("plot", "plot_fitness", False),
                                                   ("diagram", "draw_genome", False),
                                                   ("render", "render_recording", True)])
def test_a_report_killed_at_any_moment_reruns_into_its_folder(tiny_run: Path, tmp_path: Path, module: str,
                                                              name: str, videos: bool) -> None:
    out = tmp_path / "report"
    if videos:  # an earlier whole report whose manifest trusts its files; one of them is then lost
        assert run("report", tiny_run, "-o", out).exit_code == 0
        whole = (out / "videos" / "gen-0.mp4").read_bytes()
        (out / "videos" / "gen-0.mp4").unlink()
    script = _KILLED.format(module=module, name=name, videos=videos)
    killed = subprocess.run([sys.executable, "-c", script, str(tiny_run), str(out)], capture_output=True,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    assert killed.returncode == 9, killed.stderr.decode()[-2000:]
    result = run("report", tiny_run, "-o", out, *([] if videos else ["--no-videos"]))
    assert result.exit_code == 0, output(result)
    _, links = _page(out)
    for link in links.links:
        if not link.startswith(("#", "http")):
            assert (out / link).is_file() and (out / link).read_bytes() != b"half", link
    if videos:
        assert (out / "videos" / "gen-0.mp4").read_bytes() == whole


def test_one_line_errors(tiny_run: Path, tmp_path: Path) -> None:
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    cases = [
        (("report", tiny_run, "-o", tmp_path / "other"), 1, "--output: ", "holds no Bestiary report"),
        (("report", tiny_run, "--every", "0"), 2, "--every: 0 is outside [1, inf)", ""),
        (("report", tiny_run, "--size", "33x20"), 2, "--size: '33x20'", "[32, 3840]"),
        (("report", tiny_run, "--seconds", "0"), 2, "--seconds: 0.0 is outside (0, 600]", ""),
        (("report", tiny_run, "--follow", "--interval", "0"), 2, "--interval: 0 is outside [0.1, 3600]", ""),
        (("status", tiny_run, "--follow", "--interval", "-1"), 2, "--interval: -1 is outside [0.1, 3600]", ""),
        (("report", tmp_path / "nothing"), 1, "no such run directory", ""),
    ]
    for args, code, first, second in cases:
        result = run(*args)
        text = result.stderr.strip()
        assert result.exit_code == code, (args, text)
        assert len(text.splitlines()) == 1 and text.startswith("error: ") and first in text and second in text, text
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"


# --- the page in a browser ---

BROWSER_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",  # WebGL in software
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--hide-scrollbars", "--virtual-time-budget=5000", "--window-size=1280,1800"]
DRIVER_NOTE = "GL Driver Message"  # the software GL driver's own performance notes, not the page's


def _chromium(folder: Path, profile: Path, *flags: str, fragment: str = "") -> subprocess.CompletedProcess:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium is not installed (Debian's chromium; `make test` installs it as root)")
    return subprocess.run([browser, *BROWSER_FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
                           *flags, (folder / "index.html").resolve().as_uri() + fragment],
                          capture_output=True, text=True, timeout=180)


def _console(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if ":CONSOLE" in line and DRIVER_NOTE not in line]


def test_the_page_in_a_browser_plays_the_replay_with_no_console_errors(made: Path, tmp_path: Path) -> None:
    dom = _chromium(made, tmp_path / "profile-dom", "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert _console(dom.stderr) == []
    body = re.search(r"<body[^>]*>", dom.stdout).group(0)
    assert 'data-replay="drawn"' in body, body
    # the last generation's contest is shown first, and it plays (how far in the browser's virtual
    # time budget depends on how many frames a loaded machine draws): paused only at its end
    end = _replay(made / "replays" / "gen-2.js")["times"][-1]
    assert re.search(r'<option value="gen-2"[^>]*selected', dom.stdout)
    shown = float(re.search(r'<span id="replay-time">([\d.]+) s</span>', dom.stdout).group(1))
    button = re.search(r'<button id="replay-play" type="button">(\w+)</button>', dom.stdout).group(1)
    assert 0 < shown <= round(end, 2) and button == ("Play" if shown == round(end, 2) else "Pause"), (shown, button)
    assert dom.stdout.count('class="swatch"') == 2  # the replay's legend: both creatures

    left, top, width, height = (int(v) for v in re.search(r'data-canvas="([\d,]+)"', body).group(1).split(","))
    shot = tmp_path / "report.png"
    done = _chromium(made, tmp_path / "profile-shot", f"--screenshot={shot}")
    assert done.returncode == 0 and shot.is_file(), done.stderr[-2000:]
    assert _console(done.stderr) == []
    ARTIFACTS.mkdir(exist_ok=True)
    shutil.copyfile(shot, ARTIFACTS / "report.png")
    print(f"screenshot: {ARTIFACTS / 'report.png'}")
    image = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    canvas = image[top + 4:top + height - 4, left + 4:left + width - 4]
    assert canvas.shape[0] > 200 and canvas.shape[1] > 400
    assert canvas.std(axis=(0, 1)).mean() > 8  # not blank
    r, g, b = canvas[..., 0], canvas[..., 1], canvas[..., 2]
    assert ((r - g > 60) & (r - b > 60)).sum() > 30, "no red creature in the 3D view"
    assert ((b - r > 80) & (b - g > 50)).sum() > 30, "no blue creature in the 3D view"
    assert ((r - b > 80) & (np.abs(r - g) < 40)).sum() > 200, "no yellow cube in the 3D view"


def test_a_link_to_a_contest_loads_its_replay(made: Path, tmp_path: Path) -> None:
    """index.html#gen-0 loads that contest's replay script and draws it (not the default, the last)."""
    dom = _chromium(made, tmp_path / "profile", "--dump-dom", fragment="#gen-0")
    assert dom.returncode == 0 and _console(dom.stderr) == [], dom.stderr[-2000:]
    assert 'data-replay="drawn"' in re.search(r"<body[^>]*>", dom.stdout).group(0)
    assert '<script src="replays/gen-0.js"></script>' in dom.stdout and "replays/gen-2.js\"></script>" not in dom.stdout
    assert "A gen 0" in dom.stdout and "B gen 0" in dom.stdout


def test_the_browser_plays_the_champions_videos(made: Path, tmp_path: Path) -> None:
    """Each video decodes in the browser at its size (a probe page beside the report's index)."""
    videos = sorted(p.relative_to(made).as_posix() for p in (made / "videos").glob("*.mp4"))
    probe = tmp_path / "probe"
    shutil.copytree(made, probe)
    (probe / "index.html").write_text("<!doctype html><body><pre id=out></pre><script>\n" + f"""
        var out = document.getElementById("out");
        {json.dumps(videos)}.forEach(function (src) {{
          var v = document.createElement("video");
          v.muted = true; v.preload = "auto"; v.src = src;
          v.addEventListener("loadeddata", function () {{
            out.textContent += src + " " + v.videoWidth + "x" + v.videoHeight + "\\n"; }});
          v.addEventListener("error", function () {{ out.textContent += src + " error\\n"; }});
          document.body.appendChild(v);
        }});
        </script>""")
    dom = _chromium(probe, tmp_path / "profile-video", "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    shown = re.search(r'<pre id="out">([^<]*)</pre>', dom.stdout).group(1).split("\n")
    assert sorted(line for line in shown if line) == [f"{v} 320x240" for v in videos]


# --- following a run that another process writes ---


def _empty_copy(source: Path, target: Path) -> Store:
    """A run.db in `target` with `source`'s meta and no generation yet (open for writing)."""
    target.mkdir(parents=True)
    with Store.open(source) as src:
        meta = {r["key"]: r["value"] for r in src.query("SELECT key, value FROM meta")
                if r["key"] not in ("schema", "created")}
    return Store.create(target, meta)


def _copy_generation(source: Path, store: Store, g: int) -> None:
    with Store.open(source) as src:
        tables = {name: src.table(name, g) for name in ("generations", "species_metrics", "individuals", "contests")}
    store.write_generation(tables["generations"][0], tables["species_metrics"], tables["individuals"],
                           tables["contests"])


def _lines(stream) -> queue.Queue:  # noqa: ANN001
    """A queue filled with the stream's lines by a thread (None at its end)."""
    found: queue.Queue = queue.Queue()

    def read() -> None:
        for line in stream:
            found.put(line)
        found.put(None)

    threading.Thread(target=read, daemon=True).start()
    return found


@pytest.fixture
def following(tiny_run: Path, tmp_path: Path) -> Iterator:
    """Start a command on an empty copy of the tiny run: (copy, store to write it, start(args))."""
    copy = tmp_path / "copy"
    store = _empty_copy(tiny_run, copy)
    processes: list[subprocess.Popen] = []

    def start(*args: str | Path) -> subprocess.Popen:
        process = subprocess.Popen([*BESTIARY, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   text=True, env={**os.environ, "COLUMNS": "200"})
        processes.append(process)
        return process

    yield copy, store, start
    store.close()
    for p in processes:
        if p.poll() is None:
            p.kill()
        p.wait(30)


def test_status_follow_shows_each_generation_as_another_process_writes_it(following, tiny_run: Path) -> None:
    copy, store, start = following
    process = start("status", copy, "--follow", "--interval", "0.2")
    lines = _lines(process.stdout)
    assert lines.get(timeout=120).startswith(f"{copy}: task cube, 2 species x 4, 3 generations")
    expected = [re.sub(r"\s+", " ", line).strip() for line in
                run("status", tiny_run, "--follow").stdout.splitlines() if line.startswith("gen ")]
    assert len(expected) == 3
    for g in range(3):
        _copy_generation(tiny_run, store, g)  # the next generation lands only once this one was shown
        line = lines.get(timeout=120)
        assert line is not None and line.startswith(f"gen {g:>3}  A: best "), line
        assert re.sub(r"\s+", " ", line).strip() == expected[g]
    assert lines.get(timeout=120).strip() == "3 of 3 generations complete."
    assert process.wait(60) == 0 and lines.get(timeout=10) is None


def test_status_follow_stops_on_ctrl_c_with_status_130(following) -> None:
    copy, store, start = following
    process = start("status", copy, "--follow", "--interval", "0.2")
    lines = _lines(process.stdout)
    assert "3 generations" in lines.get(timeout=120)
    process.send_signal(signal.SIGINT)
    assert process.wait(60) == 130
    assert process.stderr.read().strip() == "error: interrupted"


def test_status_follow_on_a_terminal_redraws_the_table(following, tiny_run: Path) -> None:
    """On a terminal (a pseudo-terminal here, 10 lines high) the whole status is drawn again as
    generations land, the newest rows kept in view."""
    import fcntl
    import pty
    import struct
    import termios

    copy, store, start = following
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 10, 160, 0, 0))
    process = subprocess.Popen([*BESTIARY, "status", str(copy), "--follow", "--interval", "0.2"], stdout=slave,
                               stderr=subprocess.PIPE, env={**os.environ, "COLUMNS": "160", "LINES": "10",
                                                            "TERM": "xterm"})
    os.close(slave)
    seen = bytearray()

    def read_until(text: str) -> None:
        while text.encode() not in seen:
            chunk = os.read(master, 65536)
            assert chunk, f"the terminal closed before {text!r}: {seen.decode(errors='replace')[-500:]}"
            seen.extend(chunk)

    try:
        read_until("0 of 3 generations complete.")
        for g in range(3):
            _copy_generation(tiny_run, store, g)
            read_until(f"{g + 1} of 3 generations complete.")
        assert process.wait(60) == 0
    finally:
        if process.poll() is None:
            process.kill()
        os.close(master)
    text = seen.decode(errors="replace")
    assert text.count("A fit") >= 4  # the table's header drawn with every update
    assert "\x1b[" in text  # redrawn in place
    final = text.rsplit("3 of 3 generations complete.", 1)[1]
    assert "... 1 earlier generation not shown" in final  # 10 lines: the last two rows of three
    assert re.search(r"^\s*2\s+\d+\s+\d+\s+[\d.]+", final, re.M) and not re.search(r"^\s*0\s+\d+\s+\d+\s", final, re.M)


def test_report_follow_rewrites_the_page_until_the_run_is_complete(following, tiny_run: Path) -> None:
    copy, store, start = following
    out = copy / "live"
    process = start("report", copy, "-o", out, "--follow", "--interval", "0.2", "--no-videos", "--seconds", "0.2")
    notes = _lines(process.stderr)
    assert "waiting for the first generation" in notes.get(timeout=120)
    _copy_generation(tiny_run, store, 0)
    assert "(1 of 3 generations)" in notes.get(timeout=300)
    text, _ = _page(out)
    assert '<meta http-equiv="refresh" content="10">' in text and 'data-state="in progress"' in text
    assert "1 of 3 generations complete" in text
    for g in (1, 2):
        _copy_generation(tiny_run, store, g)
    while "(3 of 3 generations)" not in (line := notes.get(timeout=300)):
        assert line is not None
    assert process.wait(60) == 0
    text, links = _page(out)
    assert "http-equiv" not in text and 'data-state="complete"' in text
    assert "replays/gen-2.js" in links.links
