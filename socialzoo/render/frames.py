"""Frames and animations: one instant as an RGB image (cached, blitted artists) for an
environment's ``render_mode``, and a recorded episode as a GIF or MP4."""

from __future__ import annotations

import math
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib import rcParams
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from socialzoo.metrics import EpisodeRecord

# the package's own helpers (underscored: not part of its public API)
from socialzoo.render.scene import (
    ROBOT_COLOR,
    _add_obstacles,
    _obstacle_points,
    human_color,
    normalize_obstacles,
)


def _square_extent(points: np.ndarray, pad: float) -> tuple[float, float, float, float]:
    """Origin-centred square covering ``points`` + ``pad``, half-side a multiple of 4 m."""
    reach = float(np.max(np.abs(points))) + pad if points.size else 0.0
    half = 4.0 * max(1, math.ceil(reach / 4.0))
    return (-half, half, -half, half)


class FrameRenderer:
    """Draws single instants into a cached Agg figure (blitting the moving artists).

    The background (axes, grid, ticks, obstacles) is drawn once per ``(extent,
    obstacles)`` pair; each frame restores it and redraws the robot, humans, goal and
    time only. Not thread-safe; use one renderer per thread or environment.

    Args:
        size: (width, height) of the frames in pixels.
        dpi: figure resolution (sets the size of ticks and text).
    """

    def __init__(self, size: tuple[int, int] = (512, 512), dpi: float = 100.0) -> None:
        width, height = (int(s) for s in size)
        if width < 32 or height < 32:
            raise ValueError(f"size must be at least 32 x 32 pixels, got {size!r}")
        self.size = (width, height)
        self.fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0.09, 0.07, 0.88, 0.9))
        self.ax.set_aspect("equal", adjustable="box")
        self.ax.grid(True, color="0.9", linewidth=0.6)
        self.ax.set_axisbelow(True)
        self.ax.tick_params(labelsize=7)
        self.robot = Circle((0.0, 0.0), 0.3, facecolor=ROBOT_COLOR, edgecolor="black",
                            zorder=3, animated=True)
        self.ax.add_patch(self.robot)
        self.goal = Line2D([0.0], [0.0], linestyle="none", marker="*", markersize=14,
                           color=ROBOT_COLOR, markeredgecolor="black", markeredgewidth=0.5,
                           zorder=4, animated=True)
        self.ax.add_line(self.goal)
        self.clock = self.ax.text(0.02, 0.98, "", transform=self.ax.transAxes, ha="left",
                                  va="top", fontsize=9, zorder=5, animated=True)
        self.humans: list[Circle] = []
        self._obstacle_artists: list = []
        self._key: tuple | None = None
        self._background = None

    def _set_scene(self, extent: tuple[float, float, float, float],
                   obstacles: tuple[tuple, ...]) -> None:
        key = (extent, obstacles)
        if key == self._key:
            return
        for art in self._obstacle_artists:
            art.remove()
        self._obstacle_artists = _add_obstacles(self.ax, obstacles)
        self.ax.set_xlim(extent[0], extent[1])
        self.ax.set_ylim(extent[2], extent[3])
        self.canvas.draw()  # animated artists are skipped: a clean background
        self._background = self.canvas.copy_from_bbox(self.fig.bbox)
        self._key = key

    def _set_humans(self, n: int) -> None:
        while len(self.humans) > n:
            self.humans.pop().remove()
        while len(self.humans) < n:
            colour = human_color(len(self.humans))
            circle = Circle((0.0, 0.0), 0.3, facecolor="white", edgecolor=colour,
                            linewidth=1.5, zorder=2, animated=True)
            self.ax.add_patch(circle)
            self.humans.append(circle)

    def render(
        self,
        robot_position: Sequence[float] | np.ndarray,
        robot_radius: float,
        human_position: np.ndarray,
        human_radius: Sequence[float] | np.ndarray,
        robot_goal: Sequence[float] | np.ndarray,
        obstacles: Sequence[Mapping] | None = None,
        time: float | None = None,
        extent: Sequence[float] | None = None,
    ) -> np.ndarray:
        """One instant as uint8 RGB [H, W, 3] (arguments as :func:`render_frame`)."""
        robot = np.asarray(robot_position, dtype=np.float64)
        goal = np.asarray(robot_goal, dtype=np.float64)
        humans = np.asarray(human_position, dtype=np.float64)
        if humans.size == 0:
            humans = humans.reshape(0, 2)
        radii = np.asarray(human_radius, dtype=np.float64).reshape(-1)
        if robot.shape != (2,):
            raise ValueError(f"robot_position must have shape [2], got {list(robot.shape)}")
        if goal.shape != (2,):
            raise ValueError(f"robot_goal must have shape [2], got {list(goal.shape)}")
        if humans.ndim != 2 or humans.shape[1] != 2:
            raise ValueError(f"human_position must have shape [N, 2], got {list(humans.shape)}")
        if radii.shape != (humans.shape[0],):
            raise ValueError(
                f"human_radius must have shape [{humans.shape[0]}], got {list(radii.shape)}")
        obs = normalize_obstacles(obstacles)
        if extent is None:
            pts = np.concatenate([robot[None], goal[None], humans, _obstacle_points(obs)])
            pad = float(max([robot_radius, *radii.tolist()])) + 0.5
            ext = _square_extent(pts, pad)
        else:
            ext = tuple(float(e) for e in extent)
            if len(ext) != 4 or not (ext[0] < ext[1] and ext[2] < ext[3]):
                raise ValueError(f"extent must be (xmin, xmax, ymin, ymax), got {extent!r}")

        self._set_scene(ext, obs)  # type: ignore[arg-type]
        self._set_humans(humans.shape[0])
        self.robot.set_center(robot)
        self.robot.set_radius(float(robot_radius))
        self.goal.set_data([goal[0]], [goal[1]])
        for circle, p, r in zip(self.humans, humans, radii, strict=True):
            circle.set_center(p)
            circle.set_radius(float(r))
        self.clock.set_text("" if time is None else f"t = {time:.2f} s")

        self.canvas.restore_region(self._background)
        for art in (self.goal, *self.humans, self.robot, self.clock):
            self.ax.draw_artist(art)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


_DEFAULT_RENDERER: FrameRenderer | None = None


def render_frame(
    robot_position: Sequence[float] | np.ndarray,
    robot_radius: float,
    human_position: np.ndarray,
    human_radius: Sequence[float] | np.ndarray,
    robot_goal: Sequence[float] | np.ndarray,
    obstacles: Sequence[Mapping] | None = None,
    time: float | None = None,
    extent: Sequence[float] | None = None,
    size: tuple[int, int] = (512, 512),
) -> np.ndarray:
    """One instant of an episode as a uint8 RGB image [H, W, 3].

    Uses a module-level cached :class:`FrameRenderer` (rebuilt when ``size`` changes);
    an environment may hold its own :class:`FrameRenderer` instead.

    Args:
        robot_position: [2] robot centre (m).
        robot_radius: robot radius (m).
        human_position: [N, 2] human centres (m); N may be 0.
        human_radius: [N] human radii (m).
        robot_goal: [2] robot goal (m).
        obstacles: static obstacles (module docstring).
        time: simulation time written in the corner (s), or None.
        extent: (xmin, xmax, ymin, ymax) of the view (m). None: an origin-centred square
            whose half-side is the smallest multiple of 4 m holding every agent, the goal
            and the obstacles (so the view only changes when something leaves it).
        size: (width, height) in pixels.

    Returns:
        uint8 array [height, width, 3].
    """
    global _DEFAULT_RENDERER
    if _DEFAULT_RENDERER is None or _DEFAULT_RENDERER.size != tuple(int(s) for s in size):
        _DEFAULT_RENDERER = FrameRenderer(size=size)
    return _DEFAULT_RENDERER.render(robot_position, robot_radius, human_position,
                                    human_radius, robot_goal, obstacles=obstacles,
                                    time=time, extent=extent)


# --------------------------------------------------------------------- animations


def episode_extent(record: EpisodeRecord, obstacles: Sequence[Mapping] | None = None,
                   margin: float = 0.5) -> tuple[float, float, float, float]:
    """Bounding box (xmin, xmax, ymin, ymax) of a whole episode plus ``margin`` (m)."""
    obs = normalize_obstacles(obstacles)
    pts = np.concatenate([record.robot_position, record.human_position.reshape(-1, 2),
                          record.robot_goal[None], record.robot_start[None],
                          _obstacle_points(obs)])
    pad = max([record.robot_radius, *record.human_radius.tolist()]) + margin
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))


def episode_frames(record: EpisodeRecord, obstacles: Sequence[Mapping] | None = None,
                   size: tuple[int, int] = (512, 512)) -> list[np.ndarray]:
    """uint8 RGB frames of every sample of ``record`` (T+1 frames, fixed view)."""
    record.validate()
    renderer = FrameRenderer(size=size)
    ext = episode_extent(record, obstacles)
    return [
        renderer.render(record.robot_position[i], record.robot_radius,
                        record.human_position[i], record.human_radius, record.robot_goal,
                        obstacles=obstacles, time=i * record.dt, extent=ext)
        for i in range(record.n_steps + 1)
    ]


def _ffmpeg() -> str | None:
    configured = str(rcParams.get("animation.ffmpeg_path", "ffmpeg"))
    return shutil.which(configured) or shutil.which("ffmpeg")


def save_animation(record: EpisodeRecord, path: str | Path, fps: float = 4,
                   obstacles: Sequence[Mapping] | None = None,
                   size: tuple[int, int] = (512, 512)) -> Path:
    """Write an animation of the episode, one frame per robot sample.

    ``fps = 4`` plays the 0.25 s samples in real time.

    Args:
        record: the episode.
        path: ``.gif`` (written with Pillow) or ``.mp4`` (H.264 through the ``ffmpeg``
            executable, from ``rcParams["animation.ffmpeg_path"]`` or the PATH).
        fps: frames per second (> 0).
        obstacles: static obstacles (module docstring).
        size: (width, height) in pixels (even numbers for MP4).

    Returns:
        The path written.

    Raises:
        ValueError: another suffix, fps <= 0, odd MP4 size.
        RuntimeError: MP4 requested but ffmpeg is missing or fails (save a .gif instead).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation suffix must be .gif or .mp4, got {path.name!r}")
    if not math.isfinite(fps) or fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps!r}")
    if suffix == ".mp4":
        ffmpeg = _ffmpeg()
        if ffmpeg is None:
            raise RuntimeError(
                "writing .mp4 needs the ffmpeg executable, which was not found "
                "(install ffmpeg or set rcParams['animation.ffmpeg_path']); "
                "save the animation as .gif instead")
        if size[0] % 2 or size[1] % 2:
            raise ValueError(f"MP4 frames need an even width and height, got {size!r}")
    frames = episode_frames(record, obstacles, size=size)

    if suffix == ".gif":
        from PIL import Image

        # One palette for the whole animation, from a few frames spread over it: much
        # faster than Pillow's per-frame adaptive palette and free of colour flicker.
        picks = np.linspace(0, len(frames) - 1, min(len(frames), 6)).round().astype(int)
        palette = Image.fromarray(np.concatenate([frames[i] for i in picks])).quantize(
            colors=128)
        images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
                  for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:],
                       duration=max(10, int(round(1000.0 / fps))), loop=0)
        return path

    height, width = frames[0].shape[:2]
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-", "-an",
           "-vcodec", "libx264", "-pix_fmt", "yuv420p", str(path)]
    proc = subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames),
                          capture_output=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(
            f"ffmpeg failed ({proc.returncode}): {proc.stderr.decode(errors='replace')[-500:]}"
            "; save the animation as .gif instead")
    return path
