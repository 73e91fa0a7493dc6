"""What every drawing shares: colours, obstacles in the simulator's dict format, paths
and the scene of one episode (agents, goals, obstacles) on a matplotlib axes."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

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


