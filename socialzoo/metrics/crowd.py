"""Crowd metrics: how well the humans themselves do, from the same recorded trajectories.

:func:`crowd_metrics` reads an :class:`~socialzoo.metrics.EpisodeRecord` that carries the
humans' first goals (``human_goal``; the environment records them) and reports, per
episode (SI units, samples every ``dt`` = 0.25 s, sample 0 the start):

* ``human_success``: fraction of the humans that reached their first goal (within their
  radius at a sample) with no overlap (human-human, or human-robot when ``robot``) at any
  sample before; ``human_arrival``: fraction that reached it at all.
* ``human_time_to_goal``: mean over the arrived humans of the first arrival time (s), NaN
  when none arrived.
* ``human_collisions``: number of human-human collision events (a pair starting to
  overlap at a sample); ``humans_collided``: fraction of humans with an overlap before
  arriving.
* ``human_min_distance``: smallest human-human surface distance over samples 1..T (m,
  negative when overlapping; NaN for N < 2); ``human_robot_min_distance``: the same to the
  robot (NaN without a robot).
* ``human_path_length``: mean path length (m) up to arrival (or the end);
  ``path_irregularity``: mean over the humans of the total turning of their path
  (sum of |change of displacement direction|, rad) per metre walked, up to arrival (rad/m;
  steps shorter than 1 mm do not count as turning).

Only samples up to each human's arrival are read, so respawns and goal switches after it
(PT, CC's way back) do not enter. :func:`aggregate_crowd` averages episodes and
:func:`crowd_disturbance` compares a crowd with and without the robot (the same seeds give
the same crowd layouts in both modes).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from socialzoo.metrics.episode import EpisodeRecord

CROWD_METRICS = ("human_success", "human_arrival", "human_time_to_goal", "human_collisions",
                 "humans_collided", "human_min_distance", "human_robot_min_distance",
                 "human_path_length", "path_irregularity")
_MIN_STEP = 1e-3  # m


def crowd_metrics(record: EpisodeRecord, robot: bool = True) -> dict[str, float]:
    """The crowd metrics of one episode (see the module docstring).

    Args:
        record: an episode with ``human_goal`` set ([N, 2], the humans' first goals).
        robot: whether a robot took part (False in the humans-only mode, whose record
            keeps the robot parked at its start).

    Raises:
        ValueError: ``record.human_goal`` is None.
    """
    if record.human_goal is None:
        raise ValueError("crowd_metrics needs record.human_goal (the humans' first goals); "
                         "record the episode with socialzoo's env")
    pos = record.human_position  # [T+1, N, 2]
    t1, n = pos.shape[0], pos.shape[1]
    nan = math.nan
    if n == 0:
        return dict.fromkeys(CROWD_METRICS, nan) | {"human_collisions": 0.0}
    radius = record.human_radius
    reached = np.linalg.norm(pos - record.human_goal[None], axis=-1) <= radius[None]
    reached[0] = False
    arrived = reached.any(axis=0)
    first = np.where(arrived, np.argmax(reached, axis=0), t1 - 1)  # [N] last sample read
    sample = np.arange(t1)[:, None]
    before = (sample >= 1) & (sample <= first[None])  # [T+1, N] samples read per human

    gap = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1) - radius[:, None] - radius[None]
    gap[:, np.arange(n), np.arange(n)] = np.inf
    overlap = gap < 0  # [T+1, N, N]
    hit = overlap.any(axis=2)
    robot_gap = np.full((t1, n), np.inf)
    if robot:
        robot_gap = record.sample_distances()
        hit |= robot_gap < 0
    collided = (hit & before).any(axis=0)
    pairs = np.triu(overlap[1:] & ~overlap[:-1], k=1)
    steps = np.diff(pos, axis=0)  # [T, N, 2]
    length = np.linalg.norm(steps, axis=-1)
    walked = before[1:]  # step k (sample k -> k + 1) counts when sample k + 1 is read
    path = np.where(walked, length, 0.0).sum(axis=0)
    angle = np.arctan2(steps[..., 1], steps[..., 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(angle, axis=0))))  # [T-1, N] wrapped
    moving = (length[1:] > _MIN_STEP) & (length[:-1] > _MIN_STEP) & walked[1:]
    turning = np.where(moving, turn, 0.0).sum(axis=0)
    irregular = np.where(path > _MIN_STEP, turning / np.maximum(path, _MIN_STEP), 0.0)
    later = gap[1:]
    return {
        "human_success": float(np.mean(arrived & ~collided)),
        "human_arrival": float(np.mean(arrived)),
        "human_time_to_goal": float(np.mean(first[arrived]) * record.dt) if arrived.any()
        else nan,
        "human_collisions": float(np.count_nonzero(pairs)),
        "humans_collided": float(np.mean(collided)),
        "human_min_distance": float(later[np.isfinite(later)].min()) if n > 1 else nan,
        "human_robot_min_distance": float(robot_gap[1:].min()) if robot else nan,
        "human_path_length": float(np.mean(path)),
        "path_irregularity": float(np.mean(irregular)),
    }


def aggregate_crowd(rows: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Mean of each crowd metric over episodes (NaN entries skipped; NaN if none);
    ``human_collisions`` is summed (``human_collisions_total``) and averaged."""
    out: dict[str, float] = {}
    for key in CROWD_METRICS:
        values = np.array([row[key] for row in rows if key in row], dtype=np.float64)
        values = values[np.isfinite(values)]
        out[key] = float(values.mean()) if values.size else math.nan
    out["human_collisions_total"] = float(sum(row.get("human_collisions", 0.0) for row in rows))
    out["episodes"] = float(len(rows))
    return out


def crowd_disturbance(with_robot: Sequence[Mapping[str, float]],
                      without_robot: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """How much a robot disturbs the crowd: for each crowd metric, the aggregate with the
    robot, without it, and the difference (with - without), as ``<metric>_with``,
    ``<metric>_without`` and ``<metric>_delta``."""
    a, b = aggregate_crowd(with_robot), aggregate_crowd(without_robot)
    out: dict[str, float] = {}
    for key in (*CROWD_METRICS, "human_collisions_total"):
        out[f"{key}_with"], out[f"{key}_without"] = a[key], b[key]
        out[f"{key}_delta"] = a[key] - b[key]
    return out
