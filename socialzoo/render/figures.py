"""The study's trajectory figures: an episode (robot and crowd) or a crowd alone, drawn
with circles every few seconds and saved as PNG / PDF / SVG."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from socialzoo.metrics import EpisodeRecord

# the package's own helpers (underscored: not part of its public API)
from socialzoo.render.scene import (
    FIGURE_SUFFIXES,
    _draw_scene,
    _human_goals,
    _mark_samples,
    _new_axes,
    normalize_obstacles,
)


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
