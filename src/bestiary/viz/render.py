"""Headless video of a recorded contest: MuJoCo's offscreen renderer, written as .mp4 or .gif.

Rendering needs an OpenGL context; without a display MuJoCo must use EGL (`MUJOCO_GL=egl`), which
`import bestiary` sets when neither MUJOCO_GL nor DISPLAY is set.

What is on screen (`VideoOptions`): a legend in the top-left corner, one line per creature in
its colour (creature "a" red, "b" blue, as world.build colours them) with its label and, with
`overlay`, its current distance to the cube centre (the shortest distance from its boxes, before
the control credit the final score subtracts); the simulated time in the top-right corner.

The camera (`Framing`) frames the cube and the creature nearer to it, plus any other creature
within FOCUS_REACH metres of the cube: it looks down at ELEVATION degrees and stands back just far
enough for all of them to fill FILL of the frame's width or height, centred (their bounding box
projected through the camera's field of view and the frame's aspect), at a distance clamped to
[MIN_DISTANCE, MAX_DISTANCE]: a creature crawling away leaves the picture instead of shrinking
everything to nothing. The viewer (`bestiary watch`) frames the same way. "still"
(the default) takes that frame over the whole recording and never moves: a still camera lets
the eye judge motion against the ground, and it is what keeps a GIF small (only the pixels that
change are stored from one frame to the next: a camera following the scene made an 8 s contest
11.6 MB as a GIF, 0.2 MB still). "follow" frames each moment, smoothed over SMOOTHING seconds.

The light is the world's own (world.scene.decorate's sun and MuJoCo's headlight), as in the
viewer: each frame's kinematics are followed by mj_camlight, which points the lights (a light's
direction is computed in the world frame like a body's; without it the sun shines along a zero
vector and lights nothing, and the frame is as dark as the headlight alone leaves it).

.mp4 is H.264 through imageio-ffmpeg at 30 frames per second. .gif is 15 frames per second (GIF
delays are whole hundredths of a second, set here so that the total time is right), one
256-colour palette for all frames and no dithering (dither noise would change every frame);
its frames are kept in memory (one byte per pixel each) until written, so use .mp4 for long
recordings. `montage` tiles several contests (recordings or video files) into one video.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from bestiary import checks

if TYPE_CHECKING:
    import mujoco

    from bestiary.contest import Recording

SUFFIXES = (".mp4", ".gif")
FPS = {".mp4": 30.0, ".gif": 15.0}  # frames per second to record for each format
MIN_DISTANCE = 1.5  # metres from the look-at point, the closest the camera comes
MAX_DISTANCE = 6.0  # metres: the farthest it goes back, whatever wanders off
FILL = 0.8  # the framed points span at most this fraction of the frame's width and of its height
FOCUS_REACH = 2.0  # m: a creature this close to the cube centre is kept in frame
SMOOTHING = 0.5  # s, time constant of the "follow" camera
SIZE_RANGE = (32, 3840)  # pixels, each side of a video (even numbers: H.264 needs them)
CAMERAS = ("still", "follow")
PREFIXES = ("a", "b")  # creature name prefixes in the world (world.scene.PREFIXES)
ELEVATION = -30.0  # degrees: the camera looks down this much
AZIMUTH = 120.0  # degrees
ASPECT = 4 / 3  # width / height of the frame framed for when none is said (the viewer's)
FOVY = 45.0  # degrees, MuJoCo's default vertical field of view (model.vis.global_.fovy)
_PALETTE_SAMPLES = 8  # frames the GIF's palette is drawn from
_CUBE = "cube"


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


def parse_size(text: str) -> tuple[int, int]:
    """"WxH" (e.g. "640x480") as (width, height); ValueError saying what is wrong with it."""
    low, high = SIZE_RANGE
    parts = str(text).lower().replace("×", "x").split("x")
    try:
        width, height = (int(p) for p in parts)
    except ValueError:
        raise ValueError(f"{text!r} is not WIDTHxHEIGHT in pixels (e.g. 640x480)") from None
    problems = _size_problems(width, height)
    if problems:
        raise ValueError(f"{text!r}: {'; '.join(f'{name} {message}' for name, message in problems)}")
    return width, height


def _size_problems(width: object, height: object) -> list[checks.Problem]:
    low, high = SIZE_RANGE
    return [(name, f"{value!r} is not an even number in [{low}, {high}]")
            for name, value in (("width", width), ("height", height))
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high or value % 2]


@dataclass(frozen=True)
class VideoOptions:
    """What a video shows and how big it is (see the module docstring); bad values raise
    checks.Invalid naming every field.

    labels: the legend's name of each creature (creature "a" first); missing ones are "a", "b".
    legend: draw the legend; overlay: the time and the distances; camera: "still" or "follow".
    """

    width: int = 640
    height: int = 480
    labels: tuple[str, ...] = ()
    legend: bool = True
    overlay: bool = True
    camera: str = "still"

    def __post_init__(self) -> None:
        camera = [] if self.camera in CAMERAS else [("camera", f"{self.camera!r} is not one of {', '.join(CAMERAS)}")]
        checks.enforce(self, _size_problems(self.width, self.height) + camera)

    def label(self, k: int) -> str:
        """The legend's name of creature k."""
        return self.labels[k] if k < len(self.labels) and self.labels[k] else PREFIXES[k]


def label(genome_path: str | Path) -> str:
    """A creature's short name for a legend: "example:reacher" -> "reacher", "runs/x/champ.json" -> "champ"."""
    text = str(genome_path)
    return text.removeprefix("example:") if text.startswith("example:") else Path(text).stem


# ---------------------------------------------------------------------------------------------
# What is where: creatures found in a compiled world by name, their distances to the cube


@dataclass(frozen=True, eq=False)
class Scene:
    """The cube and the creatures' box geoms of a compiled world, found by name (geoms
    "a/0", "a/1", ... as world.build names them), so a model alone is enough."""

    cube_geom: int
    creatures: tuple[np.ndarray, ...]  # per creature present, its box geom ids
    colours: tuple[tuple[float, float, float], ...]  # per creature, RGB in [0, 1]

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Scene:
        import mujoco

        def geom(name: str) -> int:
            return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name))

        creatures, colours = [], []
        for prefix in PREFIXES:
            ids: list[int] = []
            while (g := geom(f"{prefix}/{len(ids)}")) >= 0:
                ids.append(g)
            if ids:
                creatures.append(np.array(ids))
                red, green, blue = (float(c) for c in model.geom_rgba[ids[0], :3])
                colours.append((red, green, blue))
        return cls(geom(_CUBE), tuple(creatures), tuple(colours))

    def cube_centre(self, data: mujoco.MjData) -> np.ndarray:
        return np.array(data.geom_xpos[self.cube_geom]) if self.cube_geom >= 0 else np.zeros(3)

    def distances(self, model: mujoco.MjModel, data: mujoco.MjData) -> list[float]:
        """Per creature, the shortest distance from its boxes to the cube centre now, m
        (after mj_kinematics; the plain reach, before any control credit); empty without a cube."""
        from bestiary.world.scene import box_distance

        if self.cube_geom < 0:  # a task without a cube (walking, swimming)
            return []
        centre = self.cube_centre(data)
        return [box_distance(centre, data.geom_xpos[g], data.geom_xmat[g], model.geom_size[g]) for g in self.creatures]

    def focus(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """(n, 3) points the camera must keep in view now: the cube's corners, the corners of the
        nearer creature's boxes, and those of any creature within FOCUS_REACH of the cube (in a
        task without a cube, walking or swimming: every creature's)."""
        if self.cube_geom < 0:  # no cube: every creature
            return np.concatenate([_corners(model, data, g) for g in self.creatures])
        points = [_corners(model, data, np.array([self.cube_geom]))]
        if self.creatures:
            dist = self.distances(model, data)
            nearest = int(np.argmin(dist))
            for k, g in enumerate(self.creatures):
                if k == nearest or dist[k] <= FOCUS_REACH:
                    points.append(_corners(model, data, g))
        return np.concatenate(points)


_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def _corners(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> np.ndarray:
    """(8 n, 3) world corners of the box geoms `geoms` (after mj_kinematics)."""
    centres = np.asarray(data.geom_xpos[geoms]).reshape(-1, 3)
    axes = np.asarray(data.geom_xmat[geoms]).reshape(-1, 3, 3)
    half = np.asarray(model.geom_size[geoms]).reshape(-1, 3)
    return (centres[:, None, :] + np.einsum("nij,knj->nki", axes, _SIGNS[:, None, :] * half[None])).reshape(-1, 3)


def camera_axes(azimuth: float = AZIMUTH, elevation: float = ELEVATION) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, up, right) unit vectors of MuJoCo's free camera at `azimuth` and `elevation`
    (degrees), as mjv_updateCamera makes them: it stands at lookat - distance * forward."""
    az, el = math.radians(azimuth), math.radians(elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    return forward, up, np.cross(forward, up)


class Framing:
    """Where the camera looks and from how far (module docstring): `target` frames one moment,
    `still` a whole recording, `follow` smooths moment after moment. `aspect` (width / height)
    and `fovy` (the vertical field of view, degrees) are the frame's the camera fills."""

    def __init__(self, scene: Scene, aspect: float = ASPECT, fovy: float = FOVY) -> None:
        self.scene, self.aspect, self.fovy = scene, float(aspect), float(fovy)
        self._lookat: np.ndarray | None = None
        self._distance = MIN_DISTANCE

    def box(self, points: np.ndarray) -> tuple[np.ndarray, float]:
        """(look-at point, camera distance) that frame the points: centred in the frame, and
        spanning FILL of its width or height (whichever they reach first), within the distance
        bounds. A few rounds of: stand back as far as the widest point asks, then shift the
        look-at point across the view so that the points' projection is centred."""
        points = np.asarray(points, float).reshape(-1, 3)
        forward, up, right = camera_axes()
        tan_y = math.tan(math.radians(self.fovy) / 2) * FILL
        tan_x = tan_y * self.aspect
        lookat = 0.5 * (points.min(axis=0) + points.max(axis=0))
        distance = MIN_DISTANCE
        for _ in range(8):
            rel = points - lookat
            x, y, z = rel @ right, rel @ up, rel @ forward
            distance = float(np.clip(max((np.abs(x) / tan_x - z).max(), (np.abs(y) / tan_y - z).max()),
                                     MIN_DISTANCE, MAX_DISTANCE))
            depth = np.maximum(distance + z, 1e-3)
            px, py = x / depth, y / depth
            shift_x, shift_y = 0.5 * (px.min() + px.max()), 0.5 * (py.min() + py.max())
            if max(abs(shift_x), abs(shift_y)) < 1e-4:
                break
            lookat = lookat + distance * (shift_x * right + shift_y * up)
        return lookat, distance

    def target(self, model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, float]:
        """The framing of this moment alone."""
        return self.box(self.scene.focus(model, data))

    def follow(self, model: mujoco.MjModel, data: mujoco.MjData, dt: float) -> tuple[np.ndarray, float]:
        """The framing `dt` seconds after the previous call, eased towards this moment's."""
        lookat, distance = self.target(model, data)
        if self._lookat is None:
            self._lookat, self._distance = lookat, distance
        else:
            w = 1.0 - math.exp(-max(dt, 0.0) / SMOOTHING)
            self._lookat = self._lookat + w * (lookat - self._lookat)
            self._distance += w * (distance - self._distance)
        return self._lookat.copy(), self._distance

    def apply(self, camera: mujoco.MjvCamera, lookat: np.ndarray, distance: float) -> None:
        """Point a free camera (the renderer's or a viewer's) at `lookat` from `distance`."""
        import mujoco

        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.elevation, camera.azimuth = ELEVATION, AZIMUTH
        camera.lookat[:] = lookat
        camera.distance = distance


# ---------------------------------------------------------------------------------------------
# Frames


def render_frames(model: mujoco.MjModel, frames: np.ndarray, options: VideoOptions = VideoOptions(),
                  times: Sequence[float] | None = None, fps: float = 30.0) -> Iterator[np.ndarray]:
    """Each qpos row of `frames` as an (height, width, 3) uint8 image with the options' legend
    and overlay; `times` are the rows' simulated times (default: k / fps). The renderer lives
    as long as the iterator."""
    import mujoco

    frames = np.asarray(frames)
    model = _with_offscreen_size(model, options.width, options.height)
    try:
        renderer = mujoco.Renderer(model, options.height, options.width)
    except Exception as exc:  # mujoco raises plain Exceptions for missing GL contexts
        raise RenderError(f"cannot open an OpenGL context for rendering ({exc}); try MUJOCO_GL=egl") from exc
    try:
        data = mujoco.MjData(model)
        scene = Scene.of(model)
        framing = Framing(scene, options.width / options.height, float(model.vis.global_.fovy))
        camera = mujoco.MjvCamera()
        if options.camera == "still":
            framing.apply(camera, *framing.box(np.concatenate([_at(model, data, q, scene) for q in frames])))
        previous = None
        for k, qpos in enumerate(frames):
            t = float(times[k]) if times is not None else k / fps
            pose(model, data, qpos)
            if options.camera == "follow":
                framing.apply(camera, *framing.follow(model, data, 0.0 if previous is None else t - previous))
            previous = t
            renderer.update_scene(data, camera)
            image = renderer.render()
            if options.legend or options.overlay:
                image = draw_overlay(image, options, scene.colours,
                                     scene.distances(model, data) if options.overlay else None,
                                     t if options.overlay else None)
            yield image
    finally:
        renderer.close()


def pose(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray) -> None:
    """Put the model at `qpos` as a frame shows it: the bodies placed (mj_kinematics) and the
    lights and cameras pointed (mj_camlight: without it the sun lights nothing)."""
    import mujoco

    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)


def _at(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray, scene: Scene | None = None) -> np.ndarray:
    """The camera's focus points with the model at `qpos`."""
    import mujoco

    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return (scene or Scene.of(model)).focus(model, data)


def _with_offscreen_size(model: mujoco.MjModel, width: int, height: int) -> mujoco.MjModel:
    """The model, or a copy whose offscreen buffer holds width x height (MuJoCo's default is 640 x 480)."""
    vis = model.vis.global_
    if vis.offwidth >= width and vis.offheight >= height:
        return model
    model = copy.copy(model)
    model.vis.global_.offwidth = max(vis.offwidth, width)
    model.vis.global_.offheight = max(vis.offheight, height)
    return model


def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def draw_overlay(image: np.ndarray, options: VideoOptions, colours: Sequence[Sequence[float]],
                 distances: Sequence[float] | None = None, time: float | None = None) -> np.ndarray:
    """`image` with the legend (a swatch of each creature's colour and its label; with
    `distances`, its distance to the cube) top left and `time` top right, on dark panels."""
    from PIL import Image, ImageDraw

    height, width = image.shape[:2]
    size = max(9, height // 30)
    font, pad = _font(size), max(2, size // 3)
    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture, "RGBA")
    if options.legend or distances is not None:
        lines = []
        for k, colour in enumerate(colours):
            text = options.label(k) if options.legend else PREFIXES[k]
            if distances is not None and k < len(distances):
                text += f"  {distances[k]:.2f} m to cube"
            lines.append((text, tuple(int(255 * c) for c in colour[:3])))
        step = size + pad
        panel = max(draw.textlength(t, font=font) for t, _ in lines) + 3 * pad + size
        draw.rectangle((0, 0, panel, pad + step * len(lines)), fill=(0, 0, 0, 150))
        for k, (text, rgb) in enumerate(lines):
            y = pad + k * step
            draw.rectangle((pad, y, pad + size, y + size), fill=rgb, outline=(255, 255, 255))
            draw.text((2 * pad + size, y), text, font=font, fill=(255, 255, 255))
    if time is not None:
        text = f"t = {time:.1f} s"
        w = draw.textlength(text, font=font)
        draw.rectangle((width - w - 2 * pad, 0, width, size + 2 * pad), fill=(0, 0, 0, 150))
        draw.text((width - w - pad, pad), text, font=font, fill=(255, 255, 255))
    return np.asarray(picture)


def render_video(model: mujoco.MjModel, frames: np.ndarray, path: str | Path, width: int = 640, height: int = 480,
                 fps: float = 30, options: VideoOptions | None = None,
                 times: Sequence[float] | None = None,
                 progress: Callable[[int, int], None] | None = None) -> Path:  # fmt: skip
    """Render `frames` (one qpos row per video frame, `fps` per second) of `model` to `path`.

    The format follows the suffix (.mp4 or .gif, see the module docstring); record at
    `frame_rate(path)` frames per second to get each format's rate. `options` (its size wins
    over width and height) says what is drawn; without it, the legend and overlay with the
    labels "a" and "b". `progress(done, total)` is told of each image rendered (a GIF renders a
    few more first, to draw its palette from): (0, total) first, (total, total) last.
    """
    path = check_suffix(path)
    options = options or VideoOptions(width=width, height=height)
    frames = np.asarray(frames)
    gif = path.suffix.lower() == ".gif"
    pick = np.linspace(0, len(frames) - 1, min(len(frames), _PALETTE_SAMPLES)).astype(int)
    total = len(frames) + (len(pick) if gif else 0)
    done = 0
    tell = progress or (lambda done, total: None)

    def images(rows: np.ndarray, at: Sequence[float] | None) -> Iterator[np.ndarray]:
        nonlocal done
        for image in render_frames(model, rows, options, at, fps):
            done += 1
            tell(done, total)
            yield image

    tell(0, total)

    path.parent.mkdir(parents=True, exist_ok=True)
    if gif:
        samples = list(images(frames[pick], None if times is None else [times[i] for i in pick]))
        _write_gif(images(frames, times), samples, path, fps)
    else:
        _write_mp4(images(frames, times), path, fps)
    return path


def render_recording(record: Recording, path: str | Path, options: VideoOptions = VideoOptions(),
                     progress: Callable[[int, int], None] | None = None) -> Path:
    """Render a contest's `Recording` (contest.run_contest(record=...)) to `path`;
    `progress(done, total)` as render_video tells it."""
    if record.model is None or not record.frames:
        raise RenderError("nothing to render (the contest never started)")
    return render_video(record.model, record.qpos, path, fps=record.fps, options=options, times=record.times,
                        progress=progress)


# ---------------------------------------------------------------------------------------------
# Several contests in one video


class _Clip:
    """One tile's source: its images at `fps`, read forward as time goes on."""

    def __init__(self, images: Iterator[np.ndarray], fps: float, title: str = "") -> None:
        self.images, self.fps, self.title = images, fps, title
        self.index, self.image = -1, cast(np.ndarray | None, None)

    def at(self, t: float) -> np.ndarray:
        """The image shown at time t (the last one once the clip has ended)."""
        want = max(0, math.floor(t * self.fps + 1e-6))
        while self.index < want:
            image = next(self.images, None)
            if image is None:
                break
            self.index, self.image = self.index + 1, image
        if self.image is None:
            raise RenderError("montage: a video has no frames")
        return self.image


def montage(items: Sequence[Recording | str | Path], path: str | Path, columns: int | None = None,
            titles: Sequence[str] = (), tile: VideoOptions = VideoOptions(width=320, height=240)) -> Path:
    """Tile several contests into one video at `path` (.mp4 or .gif, at its format's rate):
    each item a `Recording` (rendered with `tile`'s options) or a video file (scaled to the
    tile); `columns` per row (default: a near-square grid), an optional title on each tile.
    A clip that ends early holds its last frame until the longest ends."""
    path = check_suffix(path)
    if not items:
        raise ValueError("montage: no contests to tile")
    fps = frame_rate(path)
    n = len(items)
    columns = columns or math.ceil(math.sqrt(n))
    rows = math.ceil(n / columns)
    clips = [_clip(item, tile, titles[k] if k < len(titles) else "") for k, item in enumerate(items)]
    length = max(_duration(item) for item in items)
    count = max(1, math.floor(length * fps + 1e-9) + 1)

    def sheets(indices: Iterable[int]) -> Iterator[np.ndarray]:
        for j in indices:
            sheet = np.zeros((rows * tile.height, columns * tile.width, 3), np.uint8)
            for k, clip in enumerate(clips):
                image = _image_at(clip, j / fps, tile)
                r, c = divmod(k, columns)
                sheet[r * tile.height:(r + 1) * tile.height, c * tile.width:(c + 1) * tile.width] = image
            yield sheet

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        frames = list(sheets(range(count)))
        pick = np.linspace(0, count - 1, min(count, _PALETTE_SAMPLES)).astype(int)
        _write_gif(iter(frames), [frames[i] for i in pick], path, fps)
    else:
        _write_mp4(sheets(range(count)), path, fps)
    return path


def _duration(item: Recording | str | Path) -> float:
    """Seconds an item lasts (its last frame's time)."""
    if isinstance(item, (str, Path)):
        import imageio.v2 as imageio

        reader: Any
        with imageio.get_reader(item) as reader:
            count = reader.count_frames() if hasattr(reader, "count_frames") else len(reader)
            rate = float(reader.get_meta_data().get("fps") or 30.0)
        return max(0, count - 1) / rate
    return float(item.times[-1]) if item.times else 0.0


def _clip(item: Recording | str | Path, tile: VideoOptions, title: str) -> _Clip:
    if isinstance(item, (str, Path)):
        import imageio.v2 as imageio

        reader: Any = imageio.get_reader(item)
        rate = float(reader.get_meta_data().get("fps") or 30.0)
        if Path(item).suffix.lower() == ".gif":
            duration = reader.get_meta_data().get("duration")
            rate = 1000.0 / duration if duration else FPS[".gif"]

        def frames() -> Iterator[np.ndarray]:
            with reader:
                for image in reader:
                    yield np.asarray(image)[..., :3]

        return _Clip(frames(), rate, title)
    if item.model is None or not item.frames:
        raise RenderError("montage: a recording is empty (its contest never started)")
    return _Clip(render_frames(item.model, item.qpos, tile, item.times, item.fps), item.fps, title)


def _image_at(clip: _Clip, t: float, tile: VideoOptions) -> np.ndarray:
    """The clip's image at time t, scaled to the tile and titled (its last one after it ends)."""
    from PIL import Image, ImageDraw

    image = clip.at(t)
    if image.shape[:2] != (tile.height, tile.width):
        image = np.asarray(Image.fromarray(image).resize((tile.width, tile.height), Image.Resampling.BILINEAR))
    if clip.title:
        picture = Image.fromarray(image)
        draw = ImageDraw.Draw(picture, "RGBA")
        size = max(9, tile.height // 18)
        font = _font(size)
        w = draw.textlength(clip.title, font=font)
        y = tile.height - size - 6
        draw.rectangle(((tile.width - w) / 2 - 4, y - 2, (tile.width + w) / 2 + 4, tile.height), fill=(0, 0, 0, 150))
        draw.text(((tile.width - w) / 2, y), clip.title, font=font, fill=(255, 255, 255))
        image = np.asarray(picture)
    return image


def _write_mp4(images: Iterator[np.ndarray], path: Path, fps: float) -> None:
    import imageio.v2 as imageio

    writer: Any
    with imageio.get_writer(path, format="FFMPEG", fps=fps, macro_block_size=1) as writer:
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
