"""Run `bestiary.viz.watch.watch` under a (virtual) display for the viewer tests; print JSON.

    python viewer_script.py FRAMES SECONDS SHOT.png [KEY ...]

Records the viewer's simulated time after each frame and takes a screenshot of the display
(PIL's X11 grab) after the last frame.
"""

import json
import sys

from PIL import ImageGrab

from bestiary.contest import ContestConfig
from bestiary.genome.io import load
from bestiary.viz.watch import watch

frames, seconds, shot = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
keys = [int(k) for k in sys.argv[4:]]
times: list[float] = []


def on_frame(handle, k: int) -> None:
    times.append(float(handle.d.time))
    if k == frames:
        ImageGrab.grab(xdisplay=None).save(shot)


result = watch(load("example:reacher"), load("example:worm"), ContestConfig(seconds=seconds),
               labels=("reacher", "worm"), frames=frames, on_frame=on_frame, keys=keys)
print(json.dumps({"times": times, "ended": None if result is None else result.ended,
                  "fitness": None if result is None else list(result.fitness)}))
