"""Bestiary in Jupyter (bestiary.notebook, NotebookProgress, Run.frame) and the example notebook.

examples/tour.ipynb is executed by nbclient in a real IPython kernel; its outputs are checked
against what the library computes here, then written out as one HTML page (each output as a
notebook's HTML export places it) and opened in headless chromium (Debian's, as
tests/viz/test_report.py does; skipped without it): no console errors, the replay's iframe
marked drawn by the report's player, and its 3D view not blank (a screenshot kept in
tests/artifacts/notebook.png).
"""

from __future__ import annotations

import base64
import html
import html.parser
import io
import json
import math
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import markdown
import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient
from PIL import Image

import bestiary
from bestiary import notebook
from bestiary.contest import ContestConfig, Recording, run_contest
from bestiary.evolution.config import RunConfig
from bestiary.evolution.run import NotebookProgress, evolve, open_run
from bestiary.genome.io import load
from bestiary.trial import ContestResult
from bestiary.viz.report import WEB, replay_data, status_table

pytestmark = pytest.mark.xdist_group("notebook")  # one worker: the tour runs once
ROOT = Path(__file__).resolve().parents[1]
TOUR = ROOT / "examples" / "tour.ipynb"
ARTIFACTS = ROOT / "tests" / "artifacts"
TINY = RunConfig(population=4, generations=2, workers=1, seed=1, contest=ContestConfig(seconds=0.5))


# --- helpers ---


class _Tags(html.parser.HTMLParser):
    """Every tag's attributes, and the text of each <script>."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.scripts: list[str] = []
        self._script: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self._script = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "script" and self._script is not None:
            self.scripts.append("".join(self._script))
            self._script = None

    def handle_data(self, data: str) -> None:
        if self._script is not None:
            self._script.append(data)


def _tags(text: str) -> _Tags:
    parsed = _Tags()
    parsed.feed(text)
    parsed.close()
    return parsed


def _nothing_fetched(page: _Tags) -> None:
    """No tag of the page refers to anything outside it (inline data and #places only)."""
    for tag, attrs in page.tags:
        for name in ("src", "href", "xlink:href", "poster", "data-src"):
            value = attrs.get(name)
            if value and not value.startswith(("#", "data:")):
                raise AssertionError(f"<{tag} {name}={value[:80]!r}>: a notebook's output must work offline")


def _iframe(output_html: str) -> tuple[dict[str, str | None], str]:
    """The replay's iframe in an output's HTML: its attributes and its page (srcdoc)."""
    frames = [attrs for tag, attrs in _tags(output_html).tags if tag == "iframe"]
    assert len(frames) == 1, frames
    return frames[0], frames[0]["srcdoc"] or ""


def _replayed(page: str) -> dict[str, Any]:
    """The replay data a replay page registers."""
    scripts = _tags(page).scripts
    prefix = 'window.BESTIARY_REPLAYS["replay"] = '
    (script,) = [s for s in scripts if prefix in s]
    return json.loads(script.split(prefix, 1)[1].rstrip().rstrip(";"))


def _status_rows(output_html: str) -> list[list[str]]:
    body = output_html.split('<table class="bestiary-status">', 1)[1].split("</table>", 1)[0]
    return [re.findall(r"<t[hd]>([^<]*)</t[hd]>", row) for row in re.findall(r"<tr>(.*?)</tr>", body)]


def _png(output_html: str) -> Image.Image:
    data = re.search(r'src="data:image/png;base64,([^"]+)"', output_html).group(1)
    return Image.open(io.BytesIO(base64.b64decode(data)))


PRIORITY = ("text/html", "image/svg+xml", "image/png", "text/plain")  # as Jupyter and nbconvert pick


def notebook_html(nb: nbformat.NotebookNode) -> str:
    """An executed notebook as one HTML page, each output as Jupyter's HTML export places it:
    HTML raw (its scripts run), SVG inline, PNG as data, text in <pre>."""
    parts = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            parts.append(f'<div class="md">{markdown.markdown(cell.source)}</div>')
            continue
        parts.append(f'<pre class="in">{html.escape(cell.source)}</pre>')
        for out in cell.get("outputs", []):
            if out.output_type == "stream":
                parts.append(f'<pre class="stream">{html.escape(out.text)}</pre>')
            elif out.output_type == "error":
                parts.append(f'<pre class="error">{html.escape(chr(10).join(out.traceback))}</pre>')
            else:
                mime = next(m for m in PRIORITY if m in out.data)
                value = out.data[mime]
                if mime == "text/html":
                    parts.append(f'<div class="out">{value}</div>')
                elif mime == "image/svg+xml":
                    parts.append('<div class="out">' + value[value.index("<svg"):] + "</div>")
                elif mime == "image/png":
                    parts.append(f'<div class="out"><img src="data:image/png;base64,{value}"></div>')
                else:
                    parts.append(f'<pre class="out">{html.escape(value)}</pre>')
    return ('<!doctype html>\n<html lang="en"><head><meta charset="utf-8"><title>tour</title>'
            "<style>body { font-family: sans-serif; margin: 16px; } pre.in { background: #f3f3f3; }</style>"
            "</head><body>\n" + "\n".join(parts) + "\n</body></html>\n")


# --- the displays, in this process ---


def test_import_registers_the_displays_only_under_ipython() -> None:
    """Under IPython, `import bestiary` alone makes a genome show its diagram; in a plain
    program it imports neither IPython nor bestiary.notebook."""
    shell = ("from IPython.core.interactiveshell import InteractiveShell\n"
             "shell = InteractiveShell.instance()\n"
             "import bestiary\n"
             "data, _ = shell.display_formatter.format(bestiary.load_genome('example:worm'))\n"
             "print(sorted(data), 'id=\"node-0\"' in data.get('image/svg+xml', ''))\n"
             "import importlib\n"
             "from bestiary.notebook import DISPLAYS\n"
             "for module, name, mime, function in DISPLAYS:\n"
             "    kind = getattr(importlib.import_module(module), name)\n"
             "    print(name, shell.display_formatter.formatters[mime].lookup_by_type(kind).__name__)\n")
    done = subprocess.run([sys.executable, "-c", shell], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["['image/svg+xml', 'text/plain'] True", "Genome genome_svg",
                                        "Recording recording_html", "ContestResult result_html", "Run run_html"]
    plain = "import sys, bestiary; print('IPython' in sys.modules, 'bestiary.notebook' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", plain], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.split() == ["False", "False"], done.stderr


def test_a_genome_shows_its_diagram_with_every_node() -> None:
    genome = load("example:tree")
    svg = notebook.genome_svg(genome)
    assert "<svg" in svg and svg.rstrip().endswith("</svg>")
    assert sorted(set(re.findall(r'id="(node-\d+)"', svg))) == sorted(f"node-{n}" for n in range(len(genome.nodes)))
    assert notebook.register() is False  # not under IPython: nothing to register with


def test_a_recording_plays_from_a_page_that_holds_everything() -> None:
    a, b = load("example:reacher"), load("example:worm")
    record = Recording(fps=15)
    run_contest(a, b, ContestConfig(seconds=1.0), record=record)
    output = notebook.recording_html(record, ("reacher", "worm"))
    frame, page = _iframe(output)
    assert frame["id"].startswith("bestiary-replay-") and "height: 460px" in frame["style"]
    assert _replayed(page) == json.loads(json.dumps(replay_data(record, ("reacher", "worm"))))
    parsed = _tags(page)
    _nothing_fetched(parsed)
    _nothing_fetched(_tags(output))
    for asset in ("three.bundle.min.js", "replay.js"):  # the report's own player, whole
        assert (WEB / asset).read_text(encoding="utf-8") in parsed.scripts
    ids = {attrs.get("id") for _, attrs in parsed.tags}
    assert {"replay", "replay-pick", "replay-play", "replay-scrub", "replay-time", "replay-speed",
            "replay-legend", "replay-status"} <= ids  # what replay.js looks up
    assert notebook.recording_html(Recording()).startswith("<p><i>Nothing to replay")


def test_a_contest_result_shows_its_outcome() -> None:
    result = ContestResult(fitness=(0.0, 0.0), distance=(math.inf, math.inf), disqualified=("over 40 parts", None),
                           sim_time=0.0, steps=0, ended="not-viable", cost=0, solo=True, task="walk")
    text = notebook.result_html(result, ("worm",))
    assert text.count("<tr><td") == 1  # alone: one row
    assert "<td>0.000</td><td>-</td>" in text and "over 40 parts" in text and "distance walked (m)" in text
    played = bestiary.replay("example:reacher", "example:still", ContestConfig(seconds=1.0), fps=10)
    assert played.labels == ("reacher", "still") and len(played.recording.frames) == 11
    assert played.result == run_contest(load("example:reacher"), load("example:still"), ContestConfig(seconds=1.0))
    shown = played._repr_html_()
    assert "<iframe" in shown and f"<td>{played.result.fitness[0]:.3f}</td>" in shown and ">reacher</td>" in shown
    alone = bestiary.replay("example:worm", config=ContestConfig(task="walk", seconds=0.5), labels=["Wormy"])
    assert alone.result.solo and alone.labels == ("Wormy",)
    _, page = _iframe(alone.to_html())
    assert _replayed(page)["labels"] == ["Wormy"] and alone.to_html().count("<tr><td") == 1


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A run of two generations, its progress printed as plain lines (NotebookProgress(text=True))."""
    out = tmp_path_factory.mktemp("notebook") / "tiny"
    lines = io.StringIO()
    evolve(TINY, out=out, progress=NotebookProgress(text=True, out=lines))
    return out, lines.getvalue()


def test_plain_progress_prints_each_batch_and_generation(tiny: tuple[Path, str]) -> None:
    out, lines = tiny
    metrics = open_run(out).metrics
    printed = lines.splitlines()
    assert [line for line in printed if re.match(r"gen \d+ \w+: \d+ tasks$", line)] and printed[0].startswith("gen 0 ")
    generations = [line for line in printed if re.match(r"gen \d+: ", line)]
    assert generations == [f"gen {m['generation']}: A best {m['best_fitness'][0]:.3f}, {m['best_distance'][0]:.2f} m  "
                           f"B best {m['best_fitness'][1]:.3f}, {m['best_distance'][1]:.2f} m ({m['contests']} contests, "
                           f"{m['wall_seconds']:.1f} s)" for m in metrics]


def test_the_notebook_bar_updates_one_output_and_a_new_run_draws_another(tiny: tuple[Path, str],
                                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """In a kernel the bar is one display, updated in place (here IPython's display is watched)."""
    import IPython.display

    shown: list[list[dict[str, str]]] = []

    class Handle:
        def __init__(self, bundles: list[dict[str, str]]) -> None:
            self.bundles = bundles

        def update(self, bundle: dict[str, str], raw: bool = False) -> None:
            assert raw
            self.bundles.append(bundle)

    def display(bundle: dict[str, str], raw: bool = False, display_id: bool = False) -> Handle:
        assert raw and display_id
        shown.append([bundle])
        return Handle(shown[-1])

    monkeypatch.setattr(IPython.display, "display", display)
    metrics = open_run(tiny[0]).metrics
    bar = NotebookProgress(text=False, every=0.0)
    bar.plan(0, 2)
    bar.batch(0, "contests", 4)
    bar.advance(2, 4)
    assert len(shown) == 1 and '<progress class="batch" max="4" value="2"' in shown[0][-1]["text/html"]
    assert '<progress class="run" max="1000" value="250"' in shown[0][-1]["text/html"]  # half of one of two
    for m in metrics:
        bar.generation(m)
    last = shown[0][-1]
    assert '<progress class="run" max="1000" value="1000"' in last["text/html"] and "batch" not in last["text/html"]
    assert last["text/plain"].splitlines()[1:] == [line for line in tiny[1].splitlines() if re.match(r"gen \d+: ", line)]
    bar.plan(2, 3)  # used again: a new output, from scratch
    bar.batch(2, "contests", 4)
    assert len(shown) == 2 and "gen 0:" not in shown[1][-1]["text/plain"]


def test_progress_is_named_or_refused_before_anything_is_written(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="progress: 'bar' is neither a Progress nor one of 'notebook', 'text'"):
        evolve(TINY, out=tmp_path / "never", progress="bar")
    assert not (tmp_path / "never").exists()
    from bestiary.evolution.run import _progress

    assert _progress("notebook").text is True  # not in a kernel: plain lines
    assert _progress("text").text is True and _progress(None).__class__.__name__ == "Progress"


def test_a_run_shows_its_status_table_and_figure_8(tiny: tuple[Path, str]) -> None:
    run = open_run(tiny[0])
    shown = notebook.run_html(run)
    table = status_table(run.config, run.metrics)
    assert _status_rows(shown) == [list(table.columns), *map(list, table.rows)]
    assert "2 of 2 generations complete" in shown and html.escape(table.legend) in shown
    figure = _png(shown)
    assert figure.size[0] > 500 and np.asarray(figure.convert("L")).std() > 10
    _nothing_fetched(_tags(shown))


def test_the_metrics_as_a_data_frame(tiny: tuple[Path, str]) -> None:
    run = open_run(tiny[0])
    frame, metrics = run.frame(), run.metrics
    assert list(frame.columns) == ["generation", "species", "contests", "cut", "cost", "rounds", "wall_seconds",
                                   "best_index", "best_fitness", "best_distance", "mean_fitness", "mean_parts",
                                   "viable", "disqualified", "cut_individuals"]
    assert len(frame) == len(metrics) * run.config.species
    for row in frame.itertuples():
        m, s = metrics[row.generation], "AB".index(row.species)
        assert (row.contests, row.cost, row.wall_seconds) == (m["contests"], m["cost"], m["wall_seconds"])
        assert (row.best_index, row.best_fitness, row.best_distance, row.mean_parts, row.viable) == (
            m["best_index"][s], m["best_fitness"][s], m["best_distance"][s], m["mean_parts"][s], m["viable"][s])
    wide = frame.pivot(index="generation", columns="species", values="best_fitness")
    assert wide.loc[1, "B"] == metrics[1]["best_fitness"][1]


def test_the_frame_without_pandas_says_how_to_install_it(tiny: tuple[Path, str],
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    with pytest.raises(ImportError, match=r"Run.frame\(\) needs pandas, which is not installed: pip install pandas"):
        open_run(tiny[0]).frame()


# --- the tour, in a kernel ---


@pytest.fixture(scope="module")
def executed(tmp_path_factory: pytest.TempPathFactory) -> tuple[nbformat.NotebookNode, Path, float]:
    """examples/tour.ipynb executed in a new IPython kernel in a scratch folder (where its run goes)."""
    work = tmp_path_factory.mktemp("tour")
    nb = nbformat.read(TOUR, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "the tour is kept without outputs"
    started = time.perf_counter()
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(work)}}).execute()
    return nb, work, time.perf_counter() - started


def _outputs(nb: nbformat.NotebookNode, cell: str) -> list[Any]:
    (found,) = [c for c in nb.cells if c.get("id") == cell]
    return found.outputs


def test_the_tour_shows_each_thing_as_it_should(executed: tuple[nbformat.NotebookNode, Path, float]) -> None:
    nb, work, seconds = executed
    print(f"the tour ran in {seconds:.1f} s")
    assert not [o for c in nb.cells for o in c.get("outputs", []) if o.output_type == "error"]
    # the genome: its diagram
    (genome,) = _outputs(nb, "tour-02")
    assert re.findall(r'id="(node-\d+)"', genome.data["image/svg+xml"])[:1] == ["node-0"]
    # the contest: its replay, the very contest played here
    (contest,) = _outputs(nb, "tour-04")
    config = ContestConfig(seconds=2.0)
    record = Recording()
    result = run_contest(load("example:reacher"), load("example:legs_mirrored"), config, record=record)
    _, page = _iframe(contest.data["text/html"])
    assert _replayed(page) == json.loads(json.dumps(replay_data(record, ("reacher", "legs_mirrored"))))
    assert f"<td>{result.fitness[0]:.3f}</td>" in contest.data["text/html"]
    # the evolution: one progress output, updated in place to its end
    progress = [o for o in _outputs(nb, "tour-07") if o.output_type == "display_data"]
    assert len(progress) == 1, _outputs(nb, "tour-07")
    (folder,) = (work / "runs").iterdir()
    run = open_run(folder)
    bar = progress[0].data["text/html"]
    assert '<progress class="run" max="1000" value="1000"' in bar and "done: 2 of 2 generations" in bar
    assert [f"gen {m['generation']}: A best {m['best_fitness'][0]:.3f}" for m in run.metrics] == re.findall(
        r"gen \d+: A best [\d.]+", bar)
    assert progress[0].data["text/plain"].startswith("done: 2 of 2 generations")
    # the run: its status table and Figure 8
    (shown,) = _outputs(nb, "tour-09")
    table = status_table(run.config, run.metrics)
    assert _status_rows(shown.data["text/html"]) == [list(table.columns), *map(list, table.rows)]
    assert _png(shown.data["text/html"]).size[0] > 500
    # the metrics as a DataFrame, and pivoted
    (frame,) = _outputs(nb, "tour-11")
    assert "<table" in frame.data["text/html"] and "best_fitness" in frame.data["text/html"]
    assert len(re.findall(r"<tr>\s*<th>\d+</th>", frame.data["text/html"])) == 4  # 2 generations x 2 species
    (wide,) = _outputs(nb, "tour-12")
    assert f"{run.metrics[1]['best_fitness'][1]:.6f}" in wide.data["text/plain"]
    # the champion
    (champion,) = _outputs(nb, "tour-14")
    assert "image/svg+xml" in champion.data


BROWSER_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",  # WebGL in software
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--hide-scrollbars", "--virtual-time-budget=2000"]  # the first frames only
DRIVER_NOTE = "GL Driver Message"  # the software GL driver's own performance notes, not the page's


def _chromium(page: Path, profile: Path, *flags: str) -> subprocess.CompletedProcess:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium is not installed (Debian's chromium; `make test` installs it as root)")
    return subprocess.run([browser, *BROWSER_FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
                           *flags, page.resolve().as_uri()], capture_output=True, text=True, timeout=180)


def _console(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if ":CONSOLE" in line and DRIVER_NOTE not in line]


def test_the_tours_html_plays_the_replay_in_a_browser(executed: tuple[nbformat.NotebookNode, Path, float],
                                                      tmp_path: Path) -> None:
    page = tmp_path / "tour.html"
    page.write_text(notebook_html(executed[0]), encoding="utf-8")
    parsed = _tags(page.read_text(encoding="utf-8"))
    _nothing_fetched(parsed)
    frames = [attrs for tag, attrs in parsed.tags if tag == "iframe"]
    assert len(frames) == 1
    _nothing_fetched(_tags(frames[0]["srcdoc"] or ""))

    dom = _chromium(page, tmp_path / "profile-dom", "--dump-dom", "--window-size=1280,1800")
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert _console(dom.stderr) == []
    frame = re.search(r'<iframe id="bestiary-replay-[^>]*>', dom.stdout, re.S).group(0)
    assert 'data-replay="drawn"' in frame, "the replay's first frame was never drawn"
    left, top, width, height = (int(v) for v in re.search(r'data-canvas="([\d,]+)"', frame).group(1).split(","))
    assert width > 600 and height > 250, (width, height)

    shot = tmp_path / "tour.png"
    done = _chromium(page, tmp_path / "profile-shot", f"--screenshot={shot}", f"--window-size=1280,{top + height + 60}")
    assert done.returncode == 0 and shot.is_file(), done.stderr[-2000:]
    assert _console(done.stderr) == []
    ARTIFACTS.mkdir(exist_ok=True)
    shutil.copyfile(shot, ARTIFACTS / "notebook.png")
    image = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    canvas = image[top + 4:top + height - 4, left + 4:left + width - 4]
    assert canvas.shape[0] > 200 and canvas.shape[1] > 500
    assert canvas.std(axis=(0, 1)).mean() > 8  # not blank
    r, g, b = canvas[..., 0], canvas[..., 1], canvas[..., 2]
    assert ((r - g > 60) & (r - b > 60)).sum() > 30, "no red creature in the 3D view"
    assert ((b - r > 80) & (b - g > 50)).sum() > 30, "no blue creature in the 3D view"
    assert ((r - b > 80) & (np.abs(r - g) < 40)).sum() > 200, "no yellow cube in the 3D view"
