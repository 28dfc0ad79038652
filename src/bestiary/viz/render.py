"""Headless video of a recorded contest: MuJoCo's offscreen renderer, written as .mp4 or .gif.

Rendering needs an OpenGL context; without a display MuJoCo must use EGL (`MUJOCO_GL=egl`), which
`import bestiary` sets when neither MUJOCO_GL nor DISPLAY is set.

The camera stands still: it looks at the middle of everything that moves during the whole
recording, far enough back to keep the cube and both creatures in view throughout. A still
camera lets the eye judge motion against the ground, and it is what keeps a GIF small: only the
pixels that change are stored from one frame to the next (a camera that follows the scene
changes every pixel of every frame; an 8 s contest was 11.6 MB as a GIF, 0.2 MB now).

.mp4 is H.264 through imageio-ffmpeg at 30 frames per second. .gif is 15 frames per second (GIF
delays are whole hundredths of a second, set here so that the total time is right), one
256-colour palette for all frames and no dithering (dither noise would change every frame);
its frames are kept in memory (one byte per pixel each) until written, so use .mp4 for long
recordings.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

SUFFIXES = (".mp4", ".gif")
FPS = {".mp4": 30.0, ".gif": 15.0}  # frames per second to record for each format
_MIN_DISTANCE = 2.5  # metres from the look-at point
_ELEVATION = -25.0  # degrees
_AZIMUTH = 120.0  # degrees
_PALETTE_SAMPLES = 8  # frames the GIF's palette is drawn from


class RenderError(RuntimeError):
    """Rendering is impossible here (no OpenGL context, unknown video format)."""


def check_suffix(path: str | Path) -> Path:
    """`path` as a Path; RenderError naming its suffix unless it is one of SUFFIXES."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        what = f"'{path.suffix}' is not a video format" if path.suffix else f"{path} has no suffix to say its format"
        raise RenderError(f"{what} (use .mp4 or .gif)")
    return path


def frame_rate(path: str | Path) -> float:
    """The frames per second to record for a video written to `path` (by its suffix)."""
    return FPS[check_suffix(path).suffix.lower()]


def render_video(
    model, frames: np.ndarray, path: str | Path, width: int = 640, height: int = 480, fps: float = 30
) -> Path:
    """Render `frames` (one qpos row per video frame, `fps` per second) of `model` to `path`.

    The format follows the suffix (.mp4 or .gif, see the module docstring); record at
    `frame_rate(path)` frames per second to get each format's rate.
    """
    import mujoco

    path = check_suffix(path)
    frames = np.asarray(frames)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # mujoco raises plain Exceptions for missing GL contexts
        raise RenderError(f"cannot open an OpenGL context for rendering ({exc}); try MUJOCO_GL=egl") from exc
    try:
        data = mujoco.MjData(model)
        camera = _still_camera(model, data, frames)

        def images(rows: np.ndarray) -> Iterator[np.ndarray]:
            for qpos in rows:
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera)
                yield renderer.render()

        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix.lower() == ".gif":
            samples = frames[np.linspace(0, len(frames) - 1, min(len(frames), _PALETTE_SAMPLES)).astype(int)]
            _write_gif(images(frames), list(images(samples)), path, fps)
        else:
            _write_mp4(images(frames), path, fps)
    finally:
        renderer.close()
    return path


def _still_camera(model, data, frames: np.ndarray):
    """A free camera looking at the middle of every body over all frames, far enough back to see them all."""
    import mujoco

    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for qpos in frames:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        bodies = data.xpos[1:]
        low, high = np.minimum(low, bodies.min(axis=0)), np.maximum(high, bodies.max(axis=0))
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.elevation, camera.azimuth = _ELEVATION, _AZIMUTH
    camera.lookat[:] = 0.5 * (low + high)
    camera.distance = max(_MIN_DISTANCE, 1.6 * float(np.linalg.norm(high - low)))
    return camera


def _write_mp4(images: Iterator[np.ndarray], path: Path, fps: float) -> None:
    import imageio.v2 as imageio

    with imageio.get_writer(path, format="FFMPEG", fps=fps) as writer:
        for image in images:
            writer.append_data(image)


def _gif_delays(n: int, fps: float) -> list[int]:
    """Per-frame delays (ms, whole hundredths of a second as GIF stores them) of n frames at
    `fps`: frame k starts at round(100 k / fps) hundredths, so the total time is n / fps."""
    starts = [round(100 * k / fps) for k in range(n + 1)]
    return [10 * (b - a) for a, b in zip(starts, starts[1:])]


def _write_gif(images: Iterator[np.ndarray], samples: list[np.ndarray], path: Path, fps: float) -> None:
    from PIL import Image

    palette = Image.fromarray(np.concatenate(samples, axis=0)).quantize(256, method=Image.Quantize.MEDIANCUT)
    frames = [Image.fromarray(image).quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], loop=0, optimize=True,
                   duration=_gif_delays(len(frames), fps))
