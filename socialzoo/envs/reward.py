"""The study's robot reward, in its two documented modes (vectorised over B episodes).

Both modes give ``success_reward`` (+1) when the robot reaches its goal (distance <
robot radius), ``collision_penalty`` (-0.25) on collision, and the discomfort term
``(d_min - d_s) * discomfort_factor * robot_step`` when 0 <= d_min < d_s (d_min: closest
surface distance to any human, d_s = 0.2 m); otherwise 0. Collision outranks success.

* ``"substeps"`` (default; the study's test semantics): after moving. Collision = any
  substep with a robot-human overlap; d_min = the closest surface distance over the
  step's substeps; success is checked at the end of the step; the episode is truncated
  once t >= time_limit (50 s).
* ``"lookahead"`` (the reference training env, CrowdNav-style): before moving, from the
  chosen action and the humans' current positions and velocities, d_min is the closest
  approach of the relative straight-line motion over the step; success if the robot's
  end position is within its radius of the goal; when t >= time_limit - 1 s (49 s) the
  step is a timeout with reward 0. This is what the learning loss sees.
"""

from __future__ import annotations

import numpy as np

from socialzoo.envs.kernels import COLLISION, NONE, SUCCESS, TIMEOUT, step_outcome

__all__ = [
    "COLLISION",
    "NONE",
    "OUTCOME_NAMES",
    "SUCCESS",
    "TIMEOUT",
    "closest_approach",
    "lookahead_min_distance",
    "step_reward",
]

OUTCOME_NAMES = {NONE: "running", SUCCESS: "success", COLLISION: "collision", TIMEOUT: "timeout"}


def closest_approach(rel_position: np.ndarray, rel_velocity: np.ndarray, dt: float) -> np.ndarray:
    """Smallest distance (m) of the origin to the segment p -> p + v dt ([..., 2] inputs)."""
    end = rel_position + rel_velocity * dt
    seg = end - rel_position
    length2 = np.sum(seg * seg, axis=-1)
    s = np.where(
        length2 > 0, -np.sum(rel_position * seg, axis=-1) / np.where(length2 > 0, length2, 1.0), 0.0
    )
    s = np.clip(s, 0.0, 1.0)
    closest = rel_position + s[..., None] * seg
    return np.linalg.norm(closest, axis=-1)


def lookahead_min_distance(
    robot_position: np.ndarray,
    robot_velocity: np.ndarray,
    human_position: np.ndarray,
    human_velocity: np.ndarray,
    human_radius: np.ndarray,
    robot_radius: np.ndarray,
    dt: float,
) -> np.ndarray:
    """[B] closest surface distance over the next ``dt`` s at constant velocities (+inf, N=0)."""
    if human_position.shape[1] == 0:
        return np.full(robot_position.shape[0], np.inf)
    rel_p = human_position - robot_position[:, None]
    rel_v = human_velocity - robot_velocity[:, None]
    surface = closest_approach(rel_p, rel_v, dt) - human_radius - robot_radius[:, None]
    return surface.min(axis=1)


def step_reward(
    min_distance: np.ndarray,
    reached_goal: np.ndarray,
    timed_out: np.ndarray,
    collided: np.ndarray,
    *,
    success_reward: float,
    collision_penalty: float,
    discomfort_dist: float,
    discomfort_factor: float,
    robot_step: float,
    timeout_overrides: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Reward [B] and outcome code [B] (NONE/SUCCESS/COLLISION/TIMEOUT) of one step.

    ``timeout_overrides``: the lookahead mode's rule (a timeout step gets reward 0 and
    ends before collision or success are looked at); in the substeps mode a timeout only
    truncates and collision/success/discomfort still apply.
    """
    return step_outcome(
        np.asarray(min_distance, dtype=np.float64),
        np.asarray(reached_goal, dtype=np.bool_),
        np.asarray(timed_out, dtype=np.bool_),
        np.asarray(collided, dtype=np.bool_),
        float(success_reward),
        float(collision_penalty),
        float(discomfort_dist),
        float(discomfort_factor),
        float(robot_step),
        bool(timeout_overrides),
    )
