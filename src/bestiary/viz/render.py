"""Headless video of a recorded contest: MuJoCo's offscreen renderer, written with imageio.

Rendering needs an OpenGL context; without a display MuJoCo must use EGL (`MUJOCO_GL=egl`), which
`import bestiary` sets when neither MUJOCO_GL nor DISPLAY is set. The camera follows the scene: it looks at the middle of every body
and backs off far enough to keep the cube and both creatures in view.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SUFFIXES = (".mp4", ".gif")
_MIN_DISTANCE = 2.5  # metres from the look-at point
_ELEVATION = -25.0  # degrees
_AZIMUTH = 120.0  # degrees


class RenderError(RuntimeError):
    """Rendering is impossible here (no OpenGL context, unknown video format)."""


def check_suffix(path: str | Path) -> Path:
    """`path` as a Path; RenderError naming its suffix unless it is one of SUFFIXES."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise RenderError(f"video: '{path.suffix}' is not a supported format (use .mp4 or .gif)")
    return path


def render_video(
    model, frames: np.ndarray, path: str | Path, width: int = 640, height: int = 480, fps: float = 30
) -> Path:
    """Render `frames` (one qpos row per video frame, `fps` per second) of `model` to `path`.

    The format follows the suffix: .mp4 (H.264 through imageio-ffmpeg) or .gif.
    """
    import mujoco

    path = check_suffix(path)
    import imageio.v2 as imageio

    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # mujoco raises plain Exceptions for missing GL contexts
        raise RenderError(f"cannot open an OpenGL context for rendering ({exc}); try MUJOCO_GL=egl") from exc
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.elevation, camera.azimuth = _ELEVATION, _AZIMUTH
    kwargs = {"fps": fps} if path.suffix.lower() == ".mp4" else {"duration": 1000 / fps, "loop": 0}
    path.parent.mkdir(parents=True, exist_ok=True)
    with imageio.get_writer(path, **kwargs) as writer:
        for qpos in frames:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            _frame_scene(camera, data.xpos[1:])
            renderer.update_scene(data, camera)
            writer.append_data(renderer.render())
    renderer.close()
    return path


def _frame_scene(camera, body_positions: np.ndarray) -> None:
    """Point the camera at the middle of all bodies, far enough back to see them all."""
    low, high = body_positions.min(axis=0), body_positions.max(axis=0)
    camera.lookat[:] = 0.5 * (low + high)
    camera.distance = max(_MIN_DISTANCE, 1.6 * float(np.linalg.norm(high - low)))
