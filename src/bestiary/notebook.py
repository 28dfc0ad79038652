"""Bestiary in a Jupyter notebook: rich displays of genomes, contests and runs.

    import bestiary                      # under IPython this registers the displays below
    genome = bestiary.load_genome("example:reacher")
    genome                               # its diagram (SVG)
    contest = bestiary.replay(genome, "example:still")
    contest                              # the contest's 3D replay, with its outcome
    run = bestiary.evolve(config, progress="notebook")   # a progress bar (NotebookProgress)
    run                                  # its status table and Figure 8
    run.frame()                          # Run.metrics as a pandas DataFrame

What each object shows (IPython's display formatters, registered by `register`):

- a `Genome`: its diagram (`viz.diagram`: morphology, body and brain), as SVG;
- a contest `Recording`: the 3D replay of the run report (`viz.report`: its three.js player and
  `replay_data`), inline; a `ContestResult`: its outcome as a table (a result holds no frames:
  `replay` plays a contest and keeps both, shown together);
- a `Run`: its summary, the status table (`viz.report.status_table`, as `bestiary status`
  prints it) and the paper's Figure 8 (`viz.plot.fitness_figure`) as a PNG.

A replay is an iframe whose document holds everything it needs (three.js, the player, the
contest's frames: about 0.8 MB), so a notebook saved with its outputs, or exported to HTML,
plays it offline. When its first frame is drawn, the iframe element gets `data-replay="drawn"`
and `data-canvas` (left, top, width and height of the 3D view on the page), as the report's
page body does.

The package imports this module when it is imported under IPython (so `import bestiary` is
enough); `%load_ext bestiary.notebook` registers the displays too. The displays are registered
by class name, so nothing heavy (MuJoCo, matplotlib) is imported until an object is shown.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import re
import sys
import tempfile
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["Replay", "genome_svg", "load_ipython_extension", "recording_html", "register", "replay",
           "replay_html", "replay_page", "result_html", "run_html"]

# (module, class name, MIME type, the function that draws it); by name, so nothing is imported
# until an object of the class is shown
DISPLAYS: tuple[tuple[str, str, str, str], ...] = (
    ("bestiary.genome.model", "Genome", "image/svg+xml", "genome_svg"),
    ("bestiary.contest", "Recording", "text/html", "recording_html"),
    ("bestiary.trial", "ContestResult", "text/html", "result_html"),
    ("bestiary.evolution.record", "Run", "text/html", "run_html"),
)
REPLAY_HEIGHT = 460  # px: the iframe of a replay in a notebook's output


def register(shell: Any = None) -> bool:
    """Register the displays with IPython's display formatters (`shell`, default the running
    IPython); False, doing nothing, outside IPython. Safe to call again."""
    if shell is None:
        ipython = sys.modules.get("IPython")
        shell = ipython.get_ipython() if ipython is not None else None
    if shell is None:
        return False
    formatters = shell.display_formatter.formatters
    for module, name, mime, function in DISPLAYS:
        formatters[mime].for_type_by_name(module, name, globals()[function])
    return True


def load_ipython_extension(shell: Any) -> None:
    """`%load_ext bestiary.notebook`: register the displays."""
    register(shell)


# ---------------------------------------------------------------------------------------------
# Genomes


def genome_svg(genome: Any) -> str:
    """A genome's diagram (`bestiary.viz.diagram.draw_genome`, its three panels) as SVG text."""
    from bestiary.viz.diagram import draw_genome

    with tempfile.TemporaryDirectory(prefix="bestiary-") as folder:
        path = draw_genome(genome, Path(folder) / "genome.svg")
        return path.read_text(encoding="utf-8")


# ---------------------------------------------------------------------------------------------
# Contests


def _inline(script: str) -> str:
    """A script's text made safe inside <script>...</script>: no "</script" ends it early."""
    return re.sub(r"</(script)", r"<\\/\1", script, flags=re.IGNORECASE).replace("<!--", "<\\!--")


# In the iframe: tell the page around it when the replay's first frame is drawn (the player marks
# its body data-replay="drawn", data-canvas="left,top,width,height"), and again when asked.
_TELL = """(function () {
  function tell() {
    if (document.body.getAttribute("data-replay") !== "drawn" || window.parent === window) { return; }
    window.parent.postMessage({ bestiary: "replay-drawn",
      canvas: (document.body.getAttribute("data-canvas") || "").split(",").map(Number) }, "*");
  }
  new MutationObserver(tell).observe(document.body, { attributes: true, attributeFilter: ["data-replay"] });
  window.addEventListener("message", function (e) {
    if (e.data && e.data.bestiary === "replay-asked") { tell(); }
  });
  tell();
})();
"""

# Beside the iframe: mark it when told (data-replay, data-canvas in the page's coordinates).
_HEAR = """(function () {
  var frame = document.getElementById(%s);
  if (!frame) { return; }
  window.addEventListener("message", function (e) {
    if (e.source !== frame.contentWindow || !e.data || e.data.bestiary !== "replay-drawn") { return; }
    var r = frame.getBoundingClientRect(), c = e.data.canvas;
    frame.setAttribute("data-replay", "drawn");
    frame.setAttribute("data-canvas", [Math.round(r.left + window.scrollX + (c[0] || 0)),
      Math.round(r.top + window.scrollY + (c[1] || 0)), c[2] || 0, c[3] || 0].join(","));
  });
  if (frame.contentWindow) { frame.contentWindow.postMessage({ bestiary: "replay-asked" }, "*"); }
})();
"""

_PAGE_STYLE = """
html, body { height: 100%; }
body { display: flex; flex-direction: column; padding: 6px 8px; background: #fff; }
.replay-bar { margin-bottom: 6px; font-size: 14px; }
.replay { flex: 1 1 auto; aspect-ratio: auto; max-height: none; min-height: 0; }
.title { font-weight: 600; }
.hint { font-size: 12px; color: var(--dim); margin-top: 4px; }
"""


def replay_page(data: dict[str, Any], title: str = "") -> str:
    """A whole HTML page playing one replay (`bestiary.viz.report.replay_data`) with the run
    report's player: three.js, the player and the frames inline, nothing fetched."""
    from bestiary.viz.report import WEB, replay_controls, replay_script

    def asset(name: str) -> str:
        return (WEB / name).read_text(encoding="utf-8")

    title = title or " vs ".join(data.get("labels", ())) or "contest"
    name = html.escape(title)
    pick = f'<span class="title">{name}</span>\n<select id="replay-pick" hidden><option value="replay" selected>{name}</option></select>'
    return f"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{html.escape(title)}: Bestiary replay</title>
<style>
{asset("report.css")}
{_PAGE_STYLE}
</style>
</head>
<body>
{replay_controls(pick)}
<div class="hint">Drag to turn, right-drag to pan, scroll to zoom. Space plays and pauses.
3D drawn with three.js (MIT licence).</div>
<script>{_inline(asset("three.bundle.min.js"))}</script>
<script>{_inline(replay_script("replay", data))}</script>
<script>{_inline(asset("replay.js"))}</script>
<script>{_TELL}</script>
</body>
</html>
"""


def replay_html(data: dict[str, Any], title: str = "", height: int = REPLAY_HEIGHT) -> str:
    """HTML for a notebook's output: an iframe holding `replay_page(data, title)` (its own
    document, so several replays in one notebook never meet) and the script that marks the
    iframe once its first frame is drawn."""
    page = replay_page(data, title)
    ident = f"bestiary-replay-{uuid.uuid4().hex[:12]}"
    srcdoc = page.replace("&", "&amp;").replace('"', "&quot;")  # a double-quoted attribute's value
    return (f'<iframe id="{ident}" class="bestiary-replay" title="{html.escape(title or "3D replay")}" '
            f'style="width: 100%; height: {int(height)}px; border: 0;" srcdoc="{srcdoc}"></iframe>\n'
            f"<script>{_HEAR % json.dumps(ident)}</script>")


def recording_html(recording: Any, labels: Sequence[str] = (), title: str = "", height: int = REPLAY_HEIGHT) -> str:
    """A recorded contest (`bestiary.contest.Recording`) as its inline 3D replay (`replay_html`)."""
    from bestiary.viz.report import replay_data

    if recording.model is None or not recording.frames:
        return "<p><i>Nothing to replay: the contest never started (a creature was not viable).</i></p>"
    return replay_html(replay_data(recording, labels), title, height)


def _score(value: float | None) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.3f}"


def result_html(result: Any, labels: Sequence[str] = ()) -> str:
    """A `ContestResult` as a table: each creature's fitness, score and disqualification, and
    how and when the contest ended."""
    from bestiary import tasks
    from bestiary.commands.common import describe_end

    kind = tasks.get(result.task).score_kind
    sides = 1 if result.solo else 2
    rows = []
    for k in range(sides):
        name = labels[k] if k < len(labels) else "ab"[k]
        reason = result.disqualified[k]
        rows.append(f"<tr><td style=\"text-align: left\">{html.escape(name)}</td><td>{result.fitness[k]:.3f}</td>"
                    f"<td>{_score(result.distance[k])}</td>"
                    f"<td style=\"text-align: left\">{html.escape(reason or '')}</td></tr>")
    return (f'<table class="bestiary-result"><thead><tr><th style="text-align: left">creature</th><th>fitness</th>'
            f"<th>{html.escape(kind.title)}</th><th style=\"text-align: left\">disqualified</th></tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table>\n"
            f"<p>Task {html.escape(result.task)}: {html.escape(describe_end(result.ended, result.solo))}, after "
            f"{result.sim_time:.2f} s of simulated time.</p>")


@dataclass(frozen=True, eq=False)
class Replay:
    """A contest played and recorded by `replay`: its `result` (a ContestResult), its
    `recording` (a contest.Recording) and the creatures' `labels`. Shown in a notebook as the
    3D replay with the outcome below it."""

    result: Any
    recording: Any
    labels: tuple[str, ...]

    @property
    def title(self) -> str:
        return " vs ".join(self.labels)

    def to_html(self, height: int = REPLAY_HEIGHT) -> str:
        """The output's HTML: the 3D replay and the outcome."""
        return recording_html(self.recording, self.labels, self.title, height) + "\n" + result_html(self.result, self.labels)

    def _repr_html_(self) -> str:
        return self.to_html()

    def save(self, path: str | Path) -> Path:
        """Write the replay as a page of its own (HTML, opens offline from disk); returns the path."""
        from bestiary.viz.report import replay_data

        path = Path(path)
        path.write_text(replay_page(replay_data(self.recording, self.labels), self.title), encoding="utf-8")
        return path

    def __repr__(self) -> str:
        fitness = ", ".join(f"{label} {f:.3f}" for label, f in zip(self.labels, self.result.fitness))
        return f"Replay({self.title}: fitness {fitness}, {len(self.recording.frames)} frames)"


def replay(a: Any, b: Any = None, config: Any = None, *, fps: float = 30.0,
           labels: Sequence[str] | None = None) -> Replay:
    """Play a contest of `a` and `b` (genomes, or what `load_genome` takes: a path or
    "example:NAME"; `b` None: `a` alone, as `solo`) under `config` (a ContestConfig, default
    the standard one) and record it at `fps` frames per second, for its 3D replay.

    `labels` name the creatures in the replay's legend and the outcome's table (default: the
    example's name, the file's stem, or "a" and "b").
    """
    from bestiary.contest import Recording, run_contest
    from bestiary.genome.io import load
    from bestiary.trial import ContestConfig

    creatures = [c for c in (a, b) if c is not None]
    named = [_label(c, "ab"[k]) for k, c in enumerate(creatures)]
    if labels is not None:
        named = [labels[k] if k < len(labels) else named[k] for k in range(len(creatures))]
    genomes = [load(c) if isinstance(c, (str, Path)) else c for c in creatures]
    record = Recording(fps=fps)
    result = run_contest(genomes[0], genomes[1] if len(genomes) > 1 else None, config or ContestConfig(),
                         record=record)
    return Replay(result, record, tuple(named))


def _label(creature: Any, default: str) -> str:
    if isinstance(creature, str) and creature.startswith("example:"):
        return creature.removeprefix("example:")
    if isinstance(creature, (str, Path)):
        return Path(creature).stem
    return default


# ---------------------------------------------------------------------------------------------
# Runs


def run_html(run: Any) -> str:
    """A `Run` as its summary, the status table (as `bestiary status` prints it) and the paper's
    Figure 8 (best fitness and score of each species per generation) as an inline PNG."""
    from bestiary.viz.plot import fitness_figure
    from bestiary.viz.report import status_table, summary

    config, metrics = run.config, run.metrics
    name = Path(run.path).resolve().name
    done = f"{len(metrics)} of {config.generations} generations complete"
    note = run.reproducibility_note
    head = (f"<p><b>{html.escape(name)}</b>: {html.escape(summary(config))}.<br>{done}"
            f"{'; not reproducible: ' + html.escape(note) if note else ''}.</p>")
    if not metrics:
        return head
    table = status_table(config, metrics)
    cells = "".join(f"<th>{html.escape(c)}</th>" for c in table.columns)
    rows = "\n".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in table.rows)
    image = io.BytesIO()
    fitness_figure(metrics, f"{name}: best of each species", config.task).savefig(image, format="png", dpi=90)
    png = base64.b64encode(image.getvalue()).decode("ascii")
    return (f'<div class="bestiary-run">{head}\n'
            f'<div style="max-height: 22em; overflow: auto;"><table class="bestiary-status"><thead><tr>{cells}'
            f"</tr></thead><tbody>\n{rows}\n</tbody></table></div>\n"
            f"<p><small>{html.escape(table.legend)}</small></p>\n"
            f'<img class="bestiary-figure" alt="best fitness and score of each species per generation" '
            f'style="max-width: 100%;" src="data:image/png;base64,{png}">\n</div>')
