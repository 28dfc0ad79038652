"""A gallery in the manner of the paper's Figure 9 for the docs: the first champion of each
distinct strategy in full runs, a still of it at work and a caption made from its descriptors.

For every `--every`-th generation of each run (in order), the two species' champions of that
generation meet as in the CIAO diagonal (A as creature a); each side's strategies are named by
`bestiary.analysis.strategy` from that contest. The first side to show a combination of
strategies not seen before is drawn: its contest's frame one second after its first touch of
the cube (or the last frame if it never touched it), with a caption. Writes the images and
prints a Markdown table of them (for docs/evolved.md).

    python studies/gallery.py runs/fullrun-v14-seed2 runs/fr27-s3 --every 10 --out docs/images/evolved
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from PIL import Image

from bestiary.analysis.strategy import caption, strategies
from bestiary.contest import Recording, run_contest
from bestiary.evolution.run import open_run
from bestiary.viz.plot import SPECIES_NAMES
from bestiary.viz.render import VideoOptions, render_frames

AFTER_TOUCH = 1.0  # s after the first touch: the moment drawn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--every", type=int, default=10)
    parser.add_argument("--out", type=Path, required=True, help="folder for the images")
    parser.add_argument("--size", default="480x360", help="WIDTHxHEIGHT of each still")
    parser.add_argument("--page", type=Path, default=Path("docs/evolved.md"), help="the page the table's links are for")
    args = parser.parse_args()
    width, height = (int(x) for x in args.size.split("x"))
    args.out.mkdir(parents=True, exist_ok=True)
    seen: set[str] = set()
    rows: list[str] = []
    for path in args.runs:
        run = open_run(path)
        for g in [*range(0, run.generations, args.every), run.generations - 1]:
            genomes = [run.best(g, s) for s in (0, 1)]
            record = Recording(fps=10.0)
            result = run_contest(genomes[0], genomes[1], run.config.contest, record=record)
            for k, (b, d) in enumerate(zip(result.behaviour, result.distance)):
                label = " + ".join(strategies(b, d)) or "no named strategy"
                if label in seen or not record.frames:
                    continue
                seen.add(label)
                when = record.times[-1] if b.first_touch is None else min(record.times[-1], b.first_touch + AFTER_TOUCH)
                frame = min(range(len(record.times)), key=lambda i: abs(record.times[i] - when))
                look = VideoOptions(width=width, height=height, overlay=True,
                                    labels=tuple(f"{SPECIES_NAMES[s]} gen {g}" for s in (0, 1)))
                image = next(render_frames(record.model, record.qpos[frame : frame + 1], look, record.times[frame : frame + 1]))
                name = f"{len(rows):02d}-{re.sub(r'[^a-z]+', '-', label.lower()).strip('-')}.png"
                Image.fromarray(image).save(args.out / name)
                colour = ("red", "blue")[k]
                link = os.path.relpath(args.out / name, args.page.parent)
                rows.append(f"| ![{label}]({link}) | **{label}**: {SPECIES_NAMES[k]} ({colour}) of "
                            f"generation {g}, {path.name}, at {record.times[frame]:.1f} s. {caption(b, d)}. |")
                print(f"{path.name} gen {g} {SPECIES_NAMES[k]}: {label}", flush=True)
    print("\n| still | what it does |\n| --- | --- |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
