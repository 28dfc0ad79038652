"""A run report: one self-contained folder whose `index.html` opens from disk (file://), with no
server and no internet, and still works years later.

    from bestiary.viz.report import ReportOptions, write_report
    write_report("runs/demo", "runs/demo/report", ReportOptions(every=2))

What the page shows, all read from run.db through the public API (`bestiary.evolution.run`):

- the run's configuration and the table of `bestiary status` (`status_table`, the one home of
  its numbers);
- figures: the paper's Figure 8 with the task's score (`viz.plot`), and parts and neurons per
  creature over the generations (from the individuals table, genomes developed);
- the champions of every K-th generation (and always the last): the contest of the first two
  species' champions (one creature alone for a task of one, or a run of one species), as an
  mp4 video with a poster image (`viz.render`), each champion's fitness and score, what each
  side did (its strategies: `analysis.strategy`), and its genome drawn as a diagram (`viz.diagram`);
- a gallery in the manner of the paper's Figure 9: the first shown champion of each distinct
  strategy, the still of its contest's end and a line made from its descriptors;
- a 3D replay of any of those contests in the page itself, drawn by three.js shipped in the
  package (`web/`; a classic script: Chromium refuses ES modules from file://). Each contest's
  boxes and per-frame poses are a script `replays/<key>.js` assigning into the global
  `BESTIARY_REPLAYS` (a page from disk cannot `fetch` local files), loaded when picked;
- the arms-race analyses (`bestiary analyze`) when RUN/analysis/ holds them: their figures (the
  strategy timeline among them), the dominance levels, the lead changes in words and the
  adaptive champions.

Champions are rendered once: `report.json` in the folder remembers each shown contest by its
genomes and contest settings, so a report rewritten as a run goes on (`refresh`, `bestiary
report --follow`) renders only the new generations.
"""

from __future__ import annotations

import hashlib
import html
import json
import math
import os
import shutil
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import suppress
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from bestiary.palette import species_colour
from bestiary.viz.plot import SPECIES_NAMES

WEB = Path(__file__).parent / "web"
ASSETS = ("three.bundle.min.js", "replay.js", "report.css", "LICENSE-three.txt")  # copied into DIR/web/
SHOWN = 10  # champions shown by default: every K-th generation with K = ceil(generations / SHOWN)
MANIFEST = "report.json"
REPLAY_FPS = 30.0
FORMAT = 1  # of report.json; another is rebuilt from scratch


class ReportError(Exception):
    """The report cannot be written (a run without generations, an output folder that is not a
    report); `folder` says the output folder is the problem."""

    def __init__(self, message: str, folder: bool = False) -> None:
        super().__init__(message)
        self.folder = folder


@dataclass(frozen=True)
class ReportOptions:
    """How a report is made.

    every: show the champions of every `every`-th generation (and the last); None: about SHOWN
    of them over the run's planned generations (so the choice stays put while a run goes on).
    width, height: video size in pixels; seconds: contest length (None: the run's own);
    videos: render videos and posters (the 3D replays and diagrams are always there);
    refresh: seconds after which the page reloads itself (for a run in progress), None for never.
    """

    every: int | None = None
    width: int = 320
    height: int = 240
    seconds: float | None = None
    videos: bool = True
    refresh: float | None = None


def default_every(generations: int, shown: int = SHOWN) -> int:
    """K such that every K-th of `generations` shows about `shown` champions."""
    return max(1, math.ceil(generations / max(1, shown)))


def shown_generations(complete: int, every: int) -> list[int]:
    """The generations whose champions are shown: 0, every, 2 every, ... and the last complete."""
    if complete <= 0:
        return []
    picked = list(range(0, complete, every))
    if picked[-1] != complete - 1:
        picked.append(complete - 1)
    return picked


# ---------------------------------------------------------------------------------------------
# The status table (`bestiary status` prints the same numbers)


@dataclass(frozen=True)
class StatusTable:
    """The table of a run's generations: column names, rows of cells (text), and the legend."""

    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    legend: str


def _number(value: float | None, digits: int = 3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def status_table(config: Any, metrics: Sequence[Mapping[str, Any]]) -> StatusTable:
    """The status table of a run (its RunConfig and Run.metrics): per generation the contests,
    the cut, each species' best fitness, best score, mean parts and viable members, and the time."""
    from bestiary import tasks

    columns = ["gen", "contests", "cut"]
    for s in range(config.species):
        columns += [f"{SPECIES_NAMES[s]} {name}" for name in ("fit", "dist", "parts", "ok")]
    columns.append("time s")
    rows = []
    for m in metrics:
        cells = [str(m["generation"]), str(m["contests"]), str(m["cut"])]
        for s in range(config.species):
            cells += [f"{m['best_fitness'][s]:.3f}", _number(m["best_distance"][s], 2),
                      _number(m["mean_parts"][s], 1), str(m["viable"][s])]
        cells.append(f"{m['wall_seconds']:.0f}")
        rows.append(tuple(cells))
    task = tasks.get(config.task)
    legend = (f"fit: best {task.fitness_label}; dist: best {task.score_kind.title}; "
              "parts: mean parts of the viable; ok: viable members")
    return StatusTable(tuple(columns), tuple(rows), legend)


def summary(config: Any) -> str:
    """One line saying what a run is (its task, species, size, pattern and hall of fame, contests, seed)."""
    hall = (f" + hall of fame {config.hall_of_fame}" if not config.hall_of_fame_only
            else f", then hall of fame {config.hall_of_fame} only") if config.hall_of_fame else ""
    return (f"task {config.task}, {config.species} species x {config.population}, {config.generations} "
            f"generations, {config.pattern}{hall}, {config.contest.seconds:g} s contests, seed {config.seed}")


def follow(run_path: str | Path, interval: float = 2.0,
           sleep: Callable[[float], None] = time.sleep) -> Iterator[tuple[Any, list[dict[str, Any]]]]:
    """Follow a run that another process may be writing: yield (Run, metrics) now, then each
    time more generations are complete, polling run.db (read-only) every `interval` seconds;
    stop after yielding a complete run. A run made longer (`resume --generations`) is followed on."""
    from bestiary.evolution.run import open_run

    seen = -1
    while True:
        run = open_run(run_path, check=seen < 0)  # afresh: the planned generations may change on a resume
        metrics = run.metrics
        if len(metrics) != seen:
            seen = len(metrics)
            yield run, metrics
        if len(metrics) >= run.config.generations:
            return
        sleep(interval)


# ---------------------------------------------------------------------------------------------
# Parts and neurons per creature


def creature_sizes(run: Any, generations: Sequence[int], cached: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Per generation (keys: the generation as text) and species: the mean parts and neurons of
    the viable members and the champion's parts and neurons, from the individuals table (each
    genome developed for its neurons). Generations in `cached` are taken from there."""
    from bestiary.develop import develop
    from bestiary.store import Store

    cached = cached or {}
    out: dict[str, Any] = {}
    metrics = {m["generation"]: m for m in run.metrics}
    with Store.open(run.path) as store:
        for g in generations:
            if str(g) in cached:
                out[str(g)] = cached[str(g)]
                continue
            entry = []
            rows = store.table("individuals", g)
            for s in range(run.config.species):
                parts: list[int] = []
                neurons: list[int] = []
                best: tuple[int | None, int | None] = (None, None)
                for row in rows:
                    if row["species"] != s or not row["viable"]:
                        continue
                    phenotype = develop(store.decode(row))
                    n = (len(phenotype.body.parts), phenotype.wiring.n_neurons)
                    parts.append(n[0])
                    neurons.append(n[1])
                    if row["idx"] == metrics[g]["best_index"][s]:
                        best = n
                entry.append({"parts": _mean(parts), "neurons": _mean(neurons),
                              "best_parts": best[0], "best_neurons": best[1]})
            out[str(g)] = entry
    return out


def _mean(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if values else None


def sizes_figure(sizes: Mapping[str, Any], species: int):  # -> matplotlib.figure.Figure
    """Two panels over the generations: parts and neurons per creature, each species' viable
    members' mean (solid) and its champion (dashed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    figure = Figure(figsize=(8, 5.5), layout="constrained")
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, sharex=True)
    gens = sorted(int(g) for g in sizes)
    def series(s: int, k: str) -> list[float]:
        return [math.nan if sizes[str(g)][s][k] is None else sizes[str(g)][s][k] for g in gens]

    for s in range(species):
        for axes, key in ((top, "parts"), (bottom, "neurons")):
            (line,) = axes.plot(gens, series(s, key), marker=".", label=f"species {SPECIES_NAMES[s]}, mean",
                                color=species_colour(s))
            axes.plot(gens, series(s, "best_" + key), linestyle="--", color=line.get_color(),
                      label=f"species {SPECIES_NAMES[s]}, champion")
    top.set_ylabel("parts per creature")
    bottom.set_ylabel("neurons per creature")
    bottom.set_xlabel("generation")
    top.set_title("Size of the creatures (viable members)")
    for axes in (top, bottom):
        axes.set_ylim(bottom=0)
        axes.grid(alpha=0.3)
        axes.legend(loc="best", fontsize="small")
    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    return figure


# ---------------------------------------------------------------------------------------------
# 3D replay data


def replay_data(record: Any, labels: Sequence[str] = (), digits: int = 4) -> dict[str, Any]:
    """A recorded contest (contest.Recording) as plain data for the page's 3D replay: every
    visible box (size, colour, which creature: 0, 1, or -1 for the cube) and per frame its
    world position and orientation (x, y, z, qw, qx, qy, qz, from the recorded qpos through
    mj_kinematics), the frames' times and each creature's distance to the cube (if any)."""
    import mujoco

    from bestiary.viz.render import Scene

    model = record.model
    if model is None or not record.frames:
        raise ValueError("nothing to replay (the contest never started)")
    data = mujoco.MjData(model)
    scene = Scene.of(model)
    owner = {int(g): k for k, ids in enumerate(scene.creatures) for g in ids}
    geoms = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
             and (g in owner or g == scene.cube_geom)]
    quat = np.zeros(4)
    frames, distances = [], []
    for qpos in record.qpos:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        pose = []
        for g in geoms:
            mujoco.mju_mat2Quat(quat, data.geom_xmat[g])
            pose += [*data.geom_xpos[g], *quat]
        frames.append(np.round(pose, digits).tolist())
        distances.append(np.round(scene.distances(model, data), 3).tolist())
    ground = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground") >= 0
    return {
        "fps": float(record.fps),
        "times": np.round(record.times, 4).tolist(),
        "boxes": [{"size": np.round(2 * model.geom_size[g], digits).tolist(),
                   "rgba": np.round(model.geom_rgba[g], 3).tolist(), "creature": owner.get(g, -1)}
                  for g in geoms],
        "frames": frames,
        "distances": distances if scene.cube_geom >= 0 else [],
        "labels": [labels[k] if k < len(labels) else "ab"[k] for k in range(len(scene.creatures))],
        "colours": [list(c) for c in scene.colours],
        "ground": bool(ground),
    }


def replay_script(key: str, data: Mapping[str, Any]) -> str:
    """A classic script registering one replay: BESTIARY_REPLAYS[key] = data."""
    return ("window.BESTIARY_REPLAYS = window.BESTIARY_REPLAYS || {};\n"
            f"window.BESTIARY_REPLAYS[{json.dumps(key)}] = {json.dumps(data, separators=(',', ':'))};\n")


# ---------------------------------------------------------------------------------------------
# Champions


@dataclass(frozen=True)
class Champion:
    """One shown contest: a generation's champions, their fitness in the run and this contest's
    outcome, and the report's files for it (relative to the report folder)."""

    generation: int
    species: tuple[int, ...]
    fitness: tuple[float, ...]  # in the run
    result: dict[str, Any]  # ContestResult.to_dict() of the replayed contest
    key: str  # replay key, e.g. "gen-3"
    replay: str
    diagrams: tuple[str, ...]
    video: str | None
    poster: str | None
    frames: int

    def to_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Champion:
        fields: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}
        return cls(**fields)


def _contestants(run: Any) -> tuple[int, ...]:
    """The species whose champions meet in a shown contest: the first two, or one alone."""
    from bestiary import tasks

    alone = 2 not in tasks.get(run.config.task).creatures or run.config.species < 2
    return (0,) if alone else (0, 1)


def _champion(run: Any, g: int, species: tuple[int, ...], config: Any, out: Path, options: ReportOptions,
              cached: Mapping[str, Any] | None) -> tuple[Champion, str]:
    """The shown contest of generation g, from `cached` (a manifest entry) when its genomes and
    settings are the same and its files are there, else played, recorded and rendered now."""
    from bestiary.contest import Recording, run_contest
    from bestiary.genome.io import dumps
    from bestiary.viz.diagram import draw_genome
    from bestiary.viz.render import VideoOptions, render_frames, render_recording

    metrics = {m["generation"]: m for m in run.metrics}[g]
    genomes = [run.best(g, s) for s in species]
    stamp = hashlib.sha256(json.dumps([[dumps(x) for x in genomes], repr(config), options.width, options.height,
                                       options.videos]).encode()).hexdigest()
    if cached and cached.get("stamp") == stamp:
        champion = Champion.from_dict(cached["champion"])
        files = [champion.replay, *champion.diagrams, champion.video, champion.poster]
        if all((out / f).is_file() for f in files if f):
            return champion, stamp
    key = f"gen-{g}"
    labels = [f"{SPECIES_NAMES[s]} gen {g}" for s in species]
    record = Recording(fps=REPLAY_FPS)
    result = run_contest(genomes[0], genomes[1] if len(genomes) > 1 else None, config, record=record)
    replay = f"replays/{key}.js"
    diagrams = []
    for s, genome in zip(species, genomes):
        diagrams.append(f"genomes/{key}-{SPECIES_NAMES[s]}.svg")
        _written(out / diagrams[-1], partial(draw_genome, genome))
    video = poster = None
    if record.frames:
        script = replay_script(key, replay_data(record, labels))
        _written(out / replay, lambda path: path.write_text(script, encoding="utf-8"))
        if options.videos:
            look = VideoOptions(width=options.width, height=options.height, labels=tuple(labels))
            video, poster = f"videos/{key}.mp4", f"videos/{key}.png"
            _written(out / video, lambda path: render_recording(record, path, look))
            from PIL import Image

            last = next(render_frames(record.model, record.qpos[-1:], look, record.times[-1:]))
            _written(out / poster, lambda path: Image.fromarray(last).save(path))
    else:
        replay = ""
    champion = Champion(g, tuple(species), tuple(float(metrics["best_fitness"][s]) for s in species),
                        result.to_dict(), key, replay, tuple(diagrams), video, poster, len(record.frames))
    return champion, stamp


# ---------------------------------------------------------------------------------------------
# The report


def write_report(run_path: str | Path, out: str | Path, options: ReportOptions = ReportOptions(),
                 progress: Callable[[str, int, int], None] | None = None) -> Path:
    """Write the report of the run at `run_path` into the folder `out` (made if missing; one that
    holds other things than a report is refused) and return its index.html. `progress(step,
    done, total)` is told each step as it starts, with the champions done so far and how many
    are shown: ("figures", 0, 11), ("generation 4: contest, replay, diagrams, video", 2, 11), ...,
    and ("page", 11, 11) once every champion is done."""
    from bestiary import tasks
    from bestiary.evolution.run import open_run
    from bestiary.viz.plot import plot_fitness

    say = progress or (lambda step, done, total: None)
    run = open_run(run_path)
    out = Path(out)
    manifest = _manifest(out)
    metrics = run.metrics
    if not metrics:
        raise ReportError(f"{run_path}: no generation is complete yet")
    config = run.config.contest_config
    if options.seconds is not None:
        config = replace(config, seconds=options.seconds)
    if not (out / MANIFEST).is_file():  # claim the folder first: a report killed from here on reruns into it
        out.mkdir(parents=True, exist_ok=True)
        _written(out / MANIFEST, lambda path: path.write_text(json.dumps({"format": FORMAT}), encoding="utf-8"))
    for sub in ("web", "replays", "genomes", "videos", "figures"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    for name in ASSETS:
        shutil.copyfile(WEB / name, out / "web" / name)
    task = tasks.get(run.config.task)
    complete = len(metrics)
    generations = [m["generation"] for m in metrics]

    every = options.every or default_every(run.config.generations)
    shown = shown_generations(complete, every)
    say("figures", 0, len(shown))
    plot_fitness(metrics, out / "figures/fitness.png", title=f"{Path(run_path).resolve().name}: best of each species",
                 task=run.config.task)
    sizes = creature_sizes(run, generations, manifest.get("sizes"))
    sizes_figure(sizes, run.config.species).savefig(out / "figures/sizes.png", dpi=110)

    species = _contestants(run)
    champions, stamps = [], {}
    for done, g in enumerate(shown):
        say(f"generation {g}: contest, replay, diagrams" + (", video" if options.videos else ""), done, len(shown))
        champion, stamp = _champion(run, g, species, config, out, options, manifest.get("champions", {}).get(str(g)))
        champions.append(champion)
        stamps[str(g)] = {"stamp": stamp, "champion": champion.to_dict()}

    say("page", len(shown), len(shown))
    analyses = _copy_analyses(Path(run_path), out)
    page = _page(run, metrics, task, champions, analyses, every, options)
    index = out / "index.html"
    _written(index, lambda path: path.write_text(page, encoding="utf-8"))
    manifest = {"format": FORMAT, "run": str(Path(run_path).resolve()), "sizes": sizes, "champions": stamps}
    _written(out / MANIFEST, lambda path: path.write_text(json.dumps(manifest, indent=1), encoding="utf-8"))
    return index


def _written(path: Path, write: Callable[[Path], object]) -> None:
    """Write `path` by `write(hidden)` into a hidden sibling, then a rename: a report killed at
    any moment leaves no half-written file under a name its manifest trusts."""
    hidden = path.with_name(f".{path.stem}.partial{path.suffix}")
    write(hidden)
    os.replace(hidden, path)


def _manifest(out: Path) -> dict[str, Any]:
    """The report.json of an earlier report in `out` ({} for none or an empty folder);
    ReportError if `out` holds anything else."""
    if not out.exists():
        return {}
    if not out.is_dir():
        raise ReportError(f"{out}: not a directory", folder=True)
    path = out / MANIFEST
    if not path.is_file():
        if any(out.iterdir()):
            raise ReportError(f"{out} is not empty and holds no Bestiary report; choose another folder", folder=True)
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) and data.get("format") == FORMAT else {}


def _copy_analyses(run: Path, out: Path) -> dict[str, Any]:
    """The analyses' figures (RUN/analysis/*.png) copied into DIR/analysis/, with the dominance
    levels, the lead changes in words and the adaptive champions from analysis.json: {"figures":
    [names], "levels": [...], "leads": [...], "adaptive": [...], "tested": n} (empty without analyses)."""
    from bestiary.analysis.arms import FIGURES, FIGURES_DIR, figure_paths

    paths = figure_paths(run / FIGURES_DIR)
    found = [f for f in FIGURES if paths[f].is_file()]
    if not found:
        return {}
    (out / "analysis").mkdir(exist_ok=True)
    for f in found:
        shutil.copyfile(paths[f], out / "analysis" / f"{f}.png")
    data: dict[str, Any] = {}
    with suppress(OSError, ValueError):
        data = json.loads(paths["json"].read_text(encoding="utf-8"))
    data = data if isinstance(data, dict) else {}
    return {"figures": found, "levels": list(data.get("dominance", [])),
            "leads": [c.get("says", "") for c in data.get("lead_changes", []) if isinstance(c, dict)],
            "adaptive": [a for a in data.get("adaptivity", []) if isinstance(a, dict) and a.get("adaptive")],
            "tested": len(data.get("adaptivity", []))}


# ---------------------------------------------------------------------------------------------
# HTML

_ANALYSIS_TITLES = {"ciao": "CIAO: champion against ancestral champions",
                    "master": "Master tournament", "dominance": "Dominance tournament",
                    "panel": "Against the reference panel",
                    "strategies": "What each species' champion did, by generation (the lead changes as lines)"}


def _e(value: object) -> str:
    return html.escape(str(value), quote=True)


def _score(value: float | None) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.3f}"


def _page(run: Any, metrics: Sequence[Mapping[str, Any]], task: Any, champions: Sequence[Champion],
          analyses: Mapping[str, Any], every: int, options: ReportOptions) -> str:
    config = run.config
    name = Path(run.path).resolve().name
    table = status_table(config, metrics)
    done = len(metrics) >= config.generations
    state = "complete" if done else "in progress"
    refresh = (f'<meta http-equiv="refresh" content="{options.refresh:g}">'
               if options.refresh and not done else "")
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    settings = [("task", config.task), ("species", config.species), ("population", config.population),
                ("generations", f"{len(metrics)} of {config.generations} complete" + ("" if done else ", in progress")),
                ("pattern", config.pattern), ("survival", config.survival),
                ("asexual / crossover / graft", f"{config.asexual:g} / {config.crossover:g} / {config.graft:g}"),
                ("contest", f"{config.contest.seconds:g} s, timestep {config.contest.timestep:g} s"),
                ("seed", config.seed)]
    if config.hall_of_fame:
        settings.insert(5, ("hall of fame", f"{config.hall_of_fame} champions per species"
                            + (", instead of the pattern's opponents" if config.hall_of_fame_only else "")))
    note = run.reproducibility_note
    if note:
        settings.append(("not reproducible", note))
    rows = "\n".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in r) + "</tr>" for r in table.rows)
    head = "".join(f"<th>{_e(c)}</th>" for c in table.columns)
    unit = task.score_kind.unit

    options_html = "\n".join(
        f'<option value="{_e(c.key)}" data-src="{_e(c.replay)}"{" selected" if k == len(champions) - 1 else ""}>'
        f'generation {c.generation}: {_e(" vs ".join(f"{SPECIES_NAMES[s]}" for s in c.species))}</option>'
        for k, c in enumerate(champions) if c.replay)
    cards = "\n".join(_card(c, task, unit) for c in reversed(champions))
    gallery = _gallery(champions)
    analysis_html = ""
    if analyses:
        figures = "\n".join(f'<figure><img src="analysis/{f}.png" alt="{_e(_ANALYSIS_TITLES[f])}" loading="lazy">'
                            f"<figcaption>{_e(_ANALYSIS_TITLES[f])}</figcaption></figure>" for f in analyses["figures"])
        levels = "".join(f"<tr><td>{_e(lv.get('level'))}</td><td>{_e(SPECIES_NAMES[lv.get('species', 0)])}</td>"
                         f"<td>{_e(lv.get('generation'))}</td></tr>" for lv in analyses.get("levels", [])
                         if isinstance(lv, dict))
        level_table = ('<h3>Dominance levels</h3><table class="small levels"><thead><tr><th>level</th>'
                       f"<th>species</th><th>generation</th></tr></thead><tbody>{levels}</tbody></table>"
                       if levels else "")
        leads = "".join(f"<li>{_e(says)}</li>" for says in analyses.get("leads", []) if says)
        lead_list = f'<h3>Lead changes: what beat what</h3><ol class="leads">{leads}</ol>' if leads else ""
        found = ", ".join(f"{SPECIES_NAMES[a.get('species', 0)]} of generation {a.get('generation')} "
                          f"({a.get('reached_moved')} of {a.get('moved')} contests with the cube moved)"
                          for a in analyses.get("adaptive", []))
        adaptive = (f'<p class="adaptive">Adaptive champions (still reach the cube moved to either side): '
                    f'{_e(found or "none")}, of {analyses.get("tested", 0)} tested.</p>' if analyses.get("tested") else "")
        analysis_html = (f'<section id="analyses"><h2>Arms race</h2><p class="dim">From <code>bestiary analyze</code>'
                         f"(figures copied from the run's analysis folder).</p><div class=\"figures\">{figures}</div>"
                         f"{level_table}{lead_list}{adaptive}</section>")
    pick = f'<label>contest <select id="replay-pick">\n{options_html}\n</select></label>'
    return f"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
{refresh}
<title>{_e(name)}: Bestiary run report</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="stylesheet" href="web/report.css">
</head>
<body data-state="{state}">
<header>
<h1>{_e(name)}</h1>
<p>{_e(summary(config))}</p>
<p class="dim">{len(metrics)} of {config.generations} generations complete{"" if done else " (in progress)"}; report written {now}{
    ", reloading every " + format(options.refresh, "g") + " s" if refresh else ""}.</p>
</header>
<main>
<section id="replay-section">
<h2>3D replay</h2>
{replay_controls(pick)}
<p class="dim">Drag to turn, right-drag to pan, scroll to zoom. Space plays and pauses.</p>
</section>
<section id="configuration">
<h2>Configuration</h2>
<table class="settings"><tbody>
{"".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>" for k, v in settings)}
</tbody></table>
</section>
<section id="figures">
<h2>Over the generations</h2>
<div class="figures">
<figure><img src="figures/fitness.png" alt="best fitness and score per generation">
<figcaption>Best {_e(task.fitness_label)} of each species (for the cube, the paper's Figure 8) and best
{_e(task.score_kind.label)}.</figcaption></figure>
<figure><img src="figures/sizes.png" alt="parts and neurons per creature">
<figcaption>Parts and neurons per creature: mean of the viable members, and the champion.</figcaption></figure>
</div>
</section>
<section id="champions">
<h2>Champions</h2>
<p class="dim">{_every(every)} and the last, newest first: the champions' contest
({config.contest.seconds if options.seconds is None else options.seconds:g} s), their fitness in the run, this
contest's score, and their genomes.</p>
<div class="cards">
{cards}
</div>
</section>
{gallery}
{analysis_html}
<section id="status">
<h2>Generations</h2>
<div class="scroll"><table class="status"><thead><tr>{head}</tr></thead><tbody>
{rows}
</tbody></table></div>
<p class="dim">{_e(table.legend)}</p>
</section>
</main>
<footer class="dim">Made by Bestiary. 3D drawn with three.js (MIT licence: <a href="web/LICENSE-three.txt">web/LICENSE-three.txt</a>).</footer>
<script src="web/three.bundle.min.js"></script>
<script src="web/replay.js"></script>
</body>
</html>
"""


def replay_controls(pick: str) -> str:
    """The 3D replay player's controls and stage (web/replay.js finds them by id), with `pick`,
    the HTML of its contest picker (a `select#replay-pick`), first in the bar."""
    return f"""<div class="replay-bar">
{pick}
<button id="replay-play" type="button">Pause</button>
<input id="replay-scrub" type="range" min="0" max="0" value="0" step="1" aria-label="time">
<span id="replay-time">0.0 s</span>
<label>speed <select id="replay-speed">
<option value="0.25">1/4</option><option value="0.5">1/2</option><option value="1" selected>1</option>
<option value="2">2</option><option value="4">4</option></select></label>
</div>
<div id="replay" class="replay"><div id="replay-legend" class="legend"></div>
<div id="replay-status" class="replay-status">loading the replay...</div></div>"""


def _every(k: int) -> str:
    """"Every generation", "Every 2nd generation", ..., "Every 11th generation"."""
    if k == 1:
        return "Every generation"
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"Every {k}{suffix} generation"


def _did(c: Champion) -> list[tuple[str, str]]:
    """Each side's (strategies, caption) in a champion's shown contest (none without behaviour)."""
    from bestiary.analysis.strategy import caption, strategies
    from bestiary.analysis.timeline import NONE
    from bestiary.trial import Behaviour

    out = []
    for b, d in zip(c.result.get("behaviour") or (), c.result["distance"]):
        described, distance = Behaviour(**b), math.inf if d is None else float(d)
        out.append((" + ".join(strategies(described, distance)) or NONE, caption(described, distance)))
    return out


def _gallery(champions: Sequence[Champion]) -> str:
    """In the manner of the paper's Figure 9: the first shown champion of each distinct strategy,
    a still of its contest's end (with videos) and a line on what it did."""
    seen: dict[str, tuple[Champion, int, str]] = {}
    for c in champions:
        for k, (label, line) in enumerate(_did(c)):
            seen.setdefault(label, (c, k, line))
    if not seen:
        return ""
    items = []
    for label, (c, k, line) in seen.items():
        still = (f'<img src="{_e(c.poster)}" alt="the end of generation {c.generation}\'s contest" loading="lazy">'
                 if c.poster else "")
        items.append(f'<figure class="strategy">{still}<figcaption><b>{_e(label)}</b>: '
                     f'<span class="swatch s{k}"></span>{SPECIES_NAMES[c.species[k]]} of generation {c.generation} '
                     f'<a href="#card-{_e(c.key)}">(card)</a>. {_e(line)}.</figcaption></figure>')
    return (f'<section id="gallery"><h2>What evolved</h2><p class="dim">The first shown champion of each '
            f"strategy (named by bestiary.analysis.strategy's rules from its contest here), as in the paper's "
            f'Figure 9; the still is the contest\'s last frame.</p><div class="figures">{"".join(items)}</div></section>')


def _card(c: Champion, task: Any, unit: str) -> str:
    result = c.result
    did = _did(c)
    rows = []
    for k, (s, fit) in enumerate(zip(c.species, c.fitness)):
        rows.append(f'<tr><td><span class="swatch s{k}"></span>{SPECIES_NAMES[s]}</td><td>{fit:.3f}</td>'
                    f'<td>{result["fitness"][k]:.3f}</td><td>{_e(_score(result["distance"][k]))}</td>'
                    f'<td><a href="{_e(c.diagrams[k])}">genome</a></td></tr>')
    video = (f'<video controls muted preload="none" poster="{_e(c.poster)}" width="320" height="240">'
             f'<source src="{_e(c.video)}" type="video/mp4"></video>') if c.video else ""
    replay = (f'<button type="button" class="watch" data-key="{_e(c.key)}">3D replay</button>' if c.replay else "")
    diagrams = "".join(f'<a href="{_e(d)}"><img class="genome" src="{_e(d)}" alt="genome of species '
                       f'{SPECIES_NAMES[s]}, generation {c.generation}" loading="lazy"></a>'
                       for s, d in zip(c.species, c.diagrams))
    return f"""<article class="card" id="card-{_e(c.key)}">
<h3>Generation {c.generation} {replay}</h3>
{video}
<table class="small"><thead><tr><th>species</th><th>fitness in the run</th><th>fitness here</th>
<th>{_e(task.score_kind.title)} here</th><th></th></tr></thead><tbody>{"".join(rows)}</tbody></table>
<p class="dim">ended: {_e(result["ended"])}, after {result["sim_time"]:.2f} s</p>
{"".join(f'<p class="did"><span class="swatch s{k}"></span>{SPECIES_NAMES[c.species[k]]}: {_e(label)}</p>' for k, (label, _) in enumerate(did))}
<details><summary>genomes</summary>{diagrams}</details>
</article>"""
