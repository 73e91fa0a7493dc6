"""The humans' reward and their per-human episode bookkeeping (one numba kernel).

A human's reward for one robot step (``robot_step`` = 0.25 s), with the weights of
``EnvConfig.human_reward`` (defaults :data:`socialzoo.envs.config.HUMAN_REWARD_DEFAULTS`):

    r = progress    * (|g - p(t)| - |g - p(t + dt)|)        progress toward its current goal g (m)
      + arrival     * [it reached its first goal this step]  once per episode
      + collision   * [overlap at the end of the step]       with another human or the seen robot
      + discomfort  * (d_s - d) * dt   if 0 <= d < d_s      d: closest surface distance (m) to
                                                            another human or the seen robot
      + effort      * |v(t + dt) - v(t)|                    the step's velocity change (m/s)

(``collision``, ``discomfort`` and ``effort`` are penalties: give them weights <= 0.) The
defaults (progress 1, collision -0.25, the rest 0) are the env's original reward of an
externally driven human; the learned-humans experiment uses
:data:`~socialzoo.envs.config.HUMAN_REWARD_LEARNED` (+1 on arrival, discomfort -0.5 inside
0.2 m, effort -0.01).

Bookkeeping (in place, per episode b and human i): ``arrived`` (its first goal reached:
within its radius of it after a step), ``arrival_time`` (s, NaN until then) and
``collided`` (an overlap at the end of a step before it arrived). A human's *success* is
``arrived and not collided``. Overlaps are checked at the end of each step (0.25 s), the
same instants the reward is computed at.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import cast

import numba as nb
import numpy as np

WEIGHT_ORDER = ("progress", "arrival", "collision", "discomfort", "discomfort_dist", "effort")

#: :func:`weights_tuple`: one float per name of :data:`WEIGHT_ORDER`.
Weights = tuple[float, float, float, float, float, float]


@nb.njit(cache=True, error_model="numpy")
def human_step(
    position,
    velocity,
    velocity_before,
    goal_distance_before,
    goal,
    first_goal,
    radius,
    robot_pos,
    robot_radius,
    robot_seen,
    mask,
    time_after,
    arrived,
    arrival_time,
    collided,
    w_progress,
    w_arrival,
    w_collision,
    w_discomfort,
    discomfort_dist,
    w_effort,
    robot_step,
    reward,
):
    """Fill ``reward`` [B, N] (0 where not ``mask``) and update the bookkeeping in place.

    ``goal_distance_before`` [B, N]: |g - p| before the step (m); ``robot_seen`` [B] bool
    (False: the robot is ignored); ``time_after`` [B]: the episode time after the step (s).
    """
    n_b, n = position.shape[0], position.shape[1]
    for b in range(n_b):
        for i in range(n):
            px, py = position[b, i, 0], position[b, i, 1]
            closest = math.inf
            overlap = False
            for j in range(n):
                if j == i:
                    continue
                dx, dy = px - position[b, j, 0], py - position[b, j, 1]
                gap = math.sqrt(dx * dx + dy * dy) - radius[b, i] - radius[b, j]
                if gap < 0.0:
                    overlap = True
                if gap < closest:
                    closest = gap
            if robot_seen[b]:
                dx, dy = px - robot_pos[b, 0], py - robot_pos[b, 1]
                gap = math.sqrt(dx * dx + dy * dy) - radius[b, i] - robot_radius[b]
                if gap < 0.0:
                    overlap = True
                if gap < closest:
                    closest = gap
            newly = False
            if not arrived[b, i]:
                if overlap:
                    collided[b, i] = True
                dx, dy = px - first_goal[b, i, 0], py - first_goal[b, i, 1]
                if math.sqrt(dx * dx + dy * dy) <= radius[b, i]:
                    arrived[b, i] = True
                    arrival_time[b, i] = time_after[b]
                    newly = True
            if not mask[b, i]:
                reward[b, i] = 0.0
                continue
            dx, dy = goal[b, i, 0] - px, goal[b, i, 1] - py
            r = w_progress * (goal_distance_before[b, i] - math.sqrt(dx * dx + dy * dy))
            if overlap:
                r += w_collision
            if w_arrival != 0.0 and newly:
                r += w_arrival
            if w_discomfort != 0.0 and 0.0 <= closest < discomfort_dist:
                r += w_discomfort * (discomfort_dist - closest) * robot_step
            if w_effort != 0.0:
                dvx = velocity[b, i, 0] - velocity_before[b, i, 0]
                dvy = velocity[b, i, 1] - velocity_before[b, i, 1]
                r += w_effort * math.sqrt(dvx * dvx + dvy * dvy)
            reward[b, i] = r


def weights_tuple(weights: Mapping[str, float]) -> Weights:
    """The kernel's weight arguments in :data:`WEIGHT_ORDER`."""
    progress, arrival, collision, discomfort, discomfort_dist, effort = (
        float(weights[k]) for k in WEIGHT_ORDER
    )
    return progress, arrival, collision, discomfort, discomfort_dist, effort


def first_goal_done(arrived: np.ndarray) -> np.ndarray:
    """[B] whether every human of each episode has reached its first goal."""
    # all(axis=1) of a 2-D array is an array (the stubs allow a numpy.bool for any shape)
    return (
        cast(np.ndarray, arrived.all(axis=1))
        if arrived.shape[1]
        else np.ones(arrived.shape[0], dtype=bool)
    )
