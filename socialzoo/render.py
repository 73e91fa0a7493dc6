"""Figures, frames and animations of an episode, from plain arrays (matplotlib, Agg).

* :func:`trajectory_figure` / :func:`save_trajectory_figure`: the study's trajectory
  figure style: every path drawn as a line, every agent drawn as a circle every
  ``every`` seconds (3 s in the paper) with the time written inside, the robot
  red-filled, each human in its own colour, goals as stars, static obstacles in grey,
  equal aspect. :func:`crowd_figure` / :func:`save_crowd_figure` draw the same for a
  crowd without robot (a :func:`socialzoo.crowd.simulate_crowd` result).
* :func:`render_frame` / :class:`FrameRenderer`: one instant as a uint8 RGB image, for an
  environment's ``render_mode="rgb_array"``. The figure and its artists are cached and
  only the moving artists are redrawn over a cached background (blitting), so a frame
  costs a few milliseconds.
* :func:`save_animation`: a GIF (Pillow, always available with matplotlib) or an MP4
  (needs the ``ffmpeg`` executable) of a recorded episode.

Everything draws on :class:`matplotlib.figure.Figure` objects with an Agg canvas, never
through ``pyplot``, so it works headless and leaves pyplot's state alone (a figure from
:func:`trajectory_figure` is not registered with pyplot; pass ``ax`` to draw into a
pyplot axes). Static obstacles use the simulator's dict format::

    {"type": "circle", "center": (x, y), "radius": r}
    {"type": "polygon", "vertices": [(x, y), ...]}
    {"type": "segment", "a": (x, y), "b": (x, y)}
"""

from __future__ import annotations

import math
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib import colors as mcolors
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

from socialzoo.metrics import EpisodeRecord

ROBOT_COLOR = "red"
OBSTACLE_FACE = "0.65"
OBSTACLE_EDGE = "0.35"
#: Human colours, cycled (the Tableau palette without its red, which is the robot's).
HUMAN_COLORS = tuple(
    c for name, c in mcolors.TABLEAU_COLORS.items() if name != "tab:red"
)
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def human_color(index: int) -> str:
    """Colour of human ``index`` (cycled)."""
    return HUMAN_COLORS[index % len(HUMAN_COLORS)]


# --------------------------------------------------------------------------- obstacles


def _xy(value: object, what: str) -> tuple[float, float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be a finite (x, y) pair, got {value!r}")
    return float(arr[0]), float(arr[1])


def normalize_obstacles(obstacles: Sequence[Mapping] | None) -> tuple[tuple, ...]:
    """Obstacle dicts as hashable tuples (validated).

    Returns:
        ``("circle", (cx, cy), r)``, ``("polygon", ((x, y), ...))`` or
        ``("segment", (ax, ay), (bx, by))`` per obstacle.

    Raises:
        ValueError: an unknown type, a missing key or a malformed value.
    """
    if obstacles is None:
        return ()
    out = []
    for i, ob in enumerate(obstacles):
        if not isinstance(ob, Mapping) or "type" not in ob:
            raise ValueError(f"obstacle {i} must be a dict with a 'type', got {ob!r}")
        kind = ob["type"]
        try:
            if kind == "circle":
                radius = float(ob["radius"])
                if not math.isfinite(radius) or radius <= 0:
                    raise ValueError(f"obstacle {i}: radius must be > 0, got {ob['radius']!r}")
                out.append(("circle", _xy(ob["center"], f"obstacle {i} center"), radius))
            elif kind == "polygon":
                verts = np.asarray(ob["vertices"], dtype=np.float64)
                if verts.ndim != 2 or verts.shape[1] != 2 or verts.shape[0] < 3:
                    raise ValueError(f"obstacle {i}: vertices must be [M >= 3, 2]")
                if not np.all(np.isfinite(verts)):
                    raise ValueError(f"obstacle {i}: vertices must be finite")
                out.append(("polygon", tuple(map(tuple, verts.tolist()))))
            elif kind == "segment":
                out.append(("segment", _xy(ob["a"], f"obstacle {i} a"),
                            _xy(ob["b"], f"obstacle {i} b")))
            else:
                raise ValueError(
                    f"obstacle {i}: unknown type {kind!r} (circle, polygon, segment)")
        except KeyError as exc:
            raise ValueError(f"obstacle {i} ({kind}) lacks key {exc.args[0]!r}") from exc
    return tuple(out)


def _add_obstacles(ax: Axes, obstacles: tuple[tuple, ...], zorder: float = 0.5) -> list:
    artists = []
    for ob in obstacles:
        if ob[0] == "circle":
            art = Circle(ob[1], ob[2], facecolor=OBSTACLE_FACE, edgecolor=OBSTACLE_EDGE,
                         zorder=zorder)
            ax.add_patch(art)
        elif ob[0] == "polygon":
            art = Polygon(np.asarray(ob[1]), closed=True, facecolor=OBSTACLE_FACE,
                          edgecolor=OBSTACLE_EDGE, zorder=zorder)
            ax.add_patch(art)
        else:
            (ax_, ay), (bx, by) = ob[1], ob[2]
            art = Line2D([ax_, bx], [ay, by], color=OBSTACLE_EDGE, linewidth=3,
                         solid_capstyle="round", zorder=zorder)
            ax.add_line(art)
        artists.append(art)
    return artists


def _obstacle_points(obstacles: tuple[tuple, ...]) -> np.ndarray:
    """[K, 2] points bounding the obstacles (circles by their bounding box corners)."""
    pts: list[tuple[float, float]] = []
    for ob in obstacles:
        if ob[0] == "circle":
            (cx, cy), r = ob[1], ob[2]
            pts += [(cx - r, cy - r), (cx + r, cy + r)]
        elif ob[0] == "polygon":
            pts += list(ob[1])
        else:
            pts += [ob[1], ob[2]]
    return np.asarray(pts, dtype=np.float64).reshape(-1, 2)


# ----------------------------------------------------------------- trajectory figure


def _human_goals(human_goals: object, n: int) -> list[np.ndarray]:
    if human_goals is None:
        return [np.empty((0, 2))] * n
    if isinstance(human_goals, np.ndarray) and human_goals.ndim in (2, 3):
        seq = list(human_goals)
    else:
        seq = list(human_goals)  # type: ignore[arg-type]
    if len(seq) != n:
        raise ValueError(f"human_goals must give goals for {n} humans, got {len(seq)}")
    out = []
    for h, g in enumerate(seq):
        arr = np.atleast_2d(np.asarray(g, dtype=np.float64))
        if arr.ndim != 2 or arr.shape[1] != 2 or not np.all(np.isfinite(arr)):
            raise ValueError(f"human_goals[{h}] must be (x, y) or [K, 2] finite points")
        out.append(arr)
    return out


def _path_xy(xy: np.ndarray, threshold: float | None,
             breaks: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """x and y of a path with NaN gaps before every sample ``i`` where the step from
    ``i - 1`` is longer than ``threshold`` or ``breaks[i]`` is True (a respawn)."""
    gap = np.zeros(xy.shape[0], dtype=bool)
    if threshold is not None and xy.shape[0] > 1:
        gap[1:] = np.linalg.norm(np.diff(xy, axis=0), axis=1) > threshold
    if breaks is not None:
        gap[1:] |= breaks[1:]
    where = np.flatnonzero(gap)
    pts = np.insert(xy, where, np.nan, axis=0) if where.size else xy
    return pts[:, 0], pts[:, 1]


def _blend_with_white(color: str, amount: float) -> tuple[float, float, float]:
    rgb = np.asarray(mcolors.to_rgb(color))
    return tuple((1.0 - amount) + amount * rgb)  # type: ignore[return-value]


def _mark_samples(n_steps: int, dt: float, every: float) -> list[int]:
    if not math.isfinite(every) or every <= 0:
        raise ValueError(f"every must be > 0 (s), got {every!r}")
    n_marks = int(math.floor(n_steps * dt / every + 1e-9)) + 1
    return sorted({min(n_steps, int(round(k * every / dt))) for k in range(n_marks)})


def _new_axes(ax: Axes | None) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=(6.0, 6.0))
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def _draw_scene(
    ax: Axes,
    dt: float,
    human_position: np.ndarray,
    human_radius: np.ndarray,
    goals: list[np.ndarray],
    obstacles: tuple[tuple, ...],
    every: float,
    jump_threshold: float | None,
    fontsize: float,
    robot: tuple[np.ndarray, float, np.ndarray] | None = None,
    attention: np.ndarray | None = None,
    breaks: np.ndarray | None = None,
    title: str | None = None,
) -> None:
    """Paths, agents every ``every`` s with their time inside, goals, obstacles."""
    n_steps, n = human_position.shape[0] - 1, human_position.shape[1]
    samples = _mark_samples(n_steps, dt, every)
    _add_obstacles(ax, obstacles)

    for h in range(n):
        x, y = _path_xy(human_position[:, h], jump_threshold,
                        None if breaks is None else breaks[:, h])
        ax.plot(x, y, color=human_color(h), linewidth=1.0, zorder=1)
    if robot is not None:
        ax.plot(robot[0][:, 0], robot[0][:, 1], color=ROBOT_COLOR, linewidth=1.2, zorder=1)

    for i in samples:
        label = f"{i * dt:g}"
        weights = None
        if attention is not None and n > 0:
            top = float(attention[i].max())
            weights = attention[i] / top if top > 0 else np.zeros(n)
        for h in range(n):
            colour = human_color(h)
            rel = 0.0 if weights is None else float(weights[h])
            ax.add_patch(Circle(human_position[i, h], human_radius[h],
                                facecolor=_blend_with_white(colour, 0.6 * rel),
                                edgecolor=colour, linewidth=1.0 + 2.5 * rel, zorder=2))
            ax.text(*human_position[i, h], label, color=colour, ha="center", va="center",
                    fontsize=fontsize, fontweight="bold", zorder=2.1)
        if robot is not None:
            ax.add_patch(Circle(robot[0][i], robot[1], facecolor=ROBOT_COLOR,
                                edgecolor="black", linewidth=1.0, zorder=3))
            ax.text(*robot[0][i], label, color="black", ha="center", va="center",
                    fontsize=fontsize, fontweight="bold", zorder=3.1)

    for h, g in enumerate(goals):
        if g.shape[0]:
            ax.plot(g[:, 0], g[:, 1], linestyle="none", marker="*", markersize=11,
                    color=human_color(h), zorder=4)
    if robot is not None:
        ax.plot(*robot[2], linestyle="none", marker="*", markersize=14, color=ROBOT_COLOR,
                markeredgecolor="black", markeredgewidth=0.5, zorder=4)

    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.margins(0.04)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title is not None:
        ax.set_title(title)


def trajectory_figure(
    record: EpisodeRecord,
    every: float = 3.0,
    human_goals: object = None,
    obstacles: Sequence[Mapping] | None = None,
    attention: np.ndarray | None = None,
    title: str | None = None,
    ax: Axes | None = None,
    jump_threshold: float | None = 2.0,
    fontsize: float = 7.0,
) -> Figure:
    """The study's trajectory figure of one episode.

    Args:
        record: the episode.
        every: period (s) at which agents are drawn as circles with their time inside
            (sample times ``0, every, 2 every, ...`` rounded to the nearest robot sample).
        human_goals: per-human goals drawn as stars in the human's colour: [N, 2], [N, K, 2]
            or a length-N sequence of (x, y) / [K, 2] arrays. The robot goal is always drawn.
        obstacles: static obstacles (module docstring), drawn grey.
        attention: optional [T+1, N] attention weights (SARL). At each drawn sample the
            weights are divided by their maximum; the human circle's edge width grows and
            its face takes the human's colour in proportion.
        title: axes title.
        ax: draw into this axes (its figure is returned) instead of a new figure.
        jump_threshold: a human displacement longer than this (m) between two samples
            (a PT/PeT respawn) is drawn as a gap in the path; None draws every segment.
        fontsize: size of the times written in the circles (pt).

    Returns:
        The figure (a new 6 x 6 in Agg figure unless ``ax`` is given).
    """
    record.validate()
    n, t_steps = record.n_humans, record.n_steps
    _mark_samples(t_steps, record.dt, every)
    goals = _human_goals(human_goals, n)
    obs = normalize_obstacles(obstacles)
    if attention is not None:
        attention = np.asarray(attention, dtype=np.float64)
        if attention.shape != (t_steps + 1, n):
            raise ValueError(
                f"attention must have shape [{t_steps + 1}, {n}], got {list(attention.shape)}")
        if not np.all(np.isfinite(attention)) or np.any(attention < 0):
            raise ValueError("attention must be finite and >= 0")
    fig, ax = _new_axes(ax)
    _draw_scene(ax, record.dt, record.human_position, record.human_radius, goals, obs,
                every, jump_threshold, fontsize,
                robot=(record.robot_position, record.robot_radius, record.robot_goal),
                attention=attention, title=title)
    return fig


def crowd_figure(
    crowd: Mapping[str, object],
    every: float = 3.0,
    title: str | None = None,
    ax: Axes | None = None,
    jump_threshold: float | None = 2.0,
    fontsize: float = 7.0,
) -> Figure:
    """The same figure for a crowd without robot (the paper's HSFM comparison figure).

    Args:
        crowd: a dict as returned by :func:`socialzoo.crowd.simulate_crowd`: "time" [T+1]
            (s, uniform), "position" [T+1, N, 2], "radius" [N]; optional "goal"
            [T+1, N, 2] (every distinct goal a human had is drawn as a star),
            "respawned" [T+1, N] bool (the path is cut before a respawn) and
            "obstacles" (list of dicts).
        every, title, ax, jump_threshold, fontsize: as :func:`trajectory_figure`.

    Returns:
        The figure.
    """
    for key in ("time", "position", "radius"):
        if key not in crowd:
            raise ValueError(f"crowd lacks {key!r}")
    time = np.asarray(crowd["time"], dtype=np.float64)
    pos = np.asarray(crowd["position"], dtype=np.float64)
    radius = np.asarray(crowd["radius"], dtype=np.float64)
    if time.ndim != 1 or time.shape[0] < 2:
        raise ValueError(f"time must have shape [T+1] with T >= 1, got {list(time.shape)}")
    if pos.ndim != 3 or pos.shape[0] != time.shape[0] or pos.shape[2] != 2:
        raise ValueError(f"position must have shape [{time.shape[0]}, N, 2], "
                         f"got {list(pos.shape)}")
    if radius.shape != (pos.shape[1],):
        raise ValueError(f"radius must have shape [{pos.shape[1]}], got {list(radius.shape)}")
    dt = float(time[1] - time[0])
    if not dt > 0 or not np.allclose(np.diff(time), dt):
        raise ValueError("time must be uniformly increasing")
    goals = [np.empty((0, 2))] * pos.shape[1]
    if crowd.get("goal") is not None:
        goal = np.asarray(crowd["goal"], dtype=np.float64)
        if goal.shape != pos.shape:
            raise ValueError(f"goal must have shape {list(pos.shape)}, got {list(goal.shape)}")
        goals = [np.unique(goal[:, h], axis=0) for h in range(pos.shape[1])]
    breaks = None
    if crowd.get("respawned") is not None:
        breaks = np.asarray(crowd["respawned"], dtype=bool)
        if breaks.shape != pos.shape[:2]:
            raise ValueError(f"respawned must have shape {list(pos.shape[:2])}, "
                             f"got {list(breaks.shape)}")
    obs = normalize_obstacles(crowd.get("obstacles"))  # type: ignore[arg-type]
    fig, ax = _new_axes(ax)
    _draw_scene(ax, dt, pos, radius, goals, obs, every, jump_threshold, fontsize,
                breaks=breaks, title=title)
    return fig


def save_crowd_figure(crowd: Mapping[str, object], path: str | Path, dpi: float = 150,
                      **kw) -> Path:
    """Write :func:`crowd_figure` to ``path`` (.png, .pdf or .svg by suffix)."""
    path = _figure_path(path)
    crowd_figure(crowd, **kw).savefig(path, format=path.suffix.lower()[1:], dpi=dpi,
                                      bbox_inches="tight")
    return path


def _figure_path(path: str | Path) -> Path:
    path = Path(path)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise ValueError(f"figure suffix must be one of {FIGURE_SUFFIXES}, got {path.name!r}")
    return path


def save_trajectory_figure(record: EpisodeRecord, path: str | Path, dpi: float = 150,
                           **kw) -> Path:
    """Write :func:`trajectory_figure` to ``path``; the suffix picks PNG, PDF or SVG.

    Args:
        record: the episode.
        path: output file (.png, .pdf or .svg); parent folders must exist.
        dpi: resolution of a PNG.
        **kw: passed to :func:`trajectory_figure`.

    Returns:
        The path written.
    """
    path = _figure_path(path)
    fig = trajectory_figure(record, **kw)
    fig.savefig(path, format=path.suffix.lower()[1:], dpi=dpi, bbox_inches="tight")
    return path


# ------------------------------------------------------------------------ frames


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
