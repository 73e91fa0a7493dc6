"""The robot's observation in another frame, and the progress term of the shaped reward:
what off-the-shelf learners (SB3, RLlib, ...) need that the study's set-up does not give.

``EnvConfig(observation_frame=...)`` chooses the frame of the robot's flat observation
``[9 + 7N]`` (:mod:`socialzoo.envs.observations`):

* ``"world"`` (default): the study's world frame;
* ``"robot"``: origin at the robot, x along the robot's heading;
* ``"goal"``: origin at the robot, x toward its goal.

The columns stay the same and are transformed rigidly: every position ``p`` becomes
``R(-a) (p - p_robot)``, every velocity ``v`` becomes ``R(-a) v``, every heading ``h``
becomes ``wrap(h - a)``; radii, ``v_max`` and angular velocities are unchanged (``a`` is
the frame's angle in the world). So in the goal frame the robot's ``px, py`` are 0 and its
goal is ``(d_goal, 0)``, and code that reads the layout (``split_robot_observation``,
policies working on relative geometry) runs unchanged.

``EnvConfig(progress_reward=w)`` adds ``w * (d_before - d_after)`` to the robot's reward
each step, ``d`` the robot's distance to its goal (m): progress toward the goal, a dense
signal beside the study's sparse one.
"""

from __future__ import annotations

import numpy as np

from socialzoo.envs.observations import (
    AGENT_FEATURES,
    AGENT_SIZE,
    ROBOT_FEATURES,
    ROBOT_SIZE,
)
from socialzoo.sim.libm import atan2

__all__ = ["frame_angle", "goal_distance", "to_frame"]

_R = {name: i for i, name in enumerate(ROBOT_FEATURES)}
_H = {name: i for i, name in enumerate(AGENT_FEATURES)}


def frame_angle(robot_observation: np.ndarray, frame: str) -> np.ndarray:
    """The angle (rad) of ``frame``'s x axis in the world, [...] for world-frame robot
    observations [..., 9 + 7N]."""
    obs = np.asarray(robot_observation)
    if frame == "robot":
        return obs[..., _R["heading"]].astype(np.float64)
    if frame == "goal":
        obs = obs.astype(np.float64)
        return atan2(
            obs[..., _R["gy"]] - obs[..., _R["py"]], obs[..., _R["gx"]] - obs[..., _R["px"]]
        )
    if frame == "world":
        return np.zeros(obs.shape[:-1])
    raise ValueError(f"observation_frame must be 'world', 'robot' or 'goal', got {frame!r}")


def to_frame(robot_observation: np.ndarray, frame: str, dtype=None) -> np.ndarray:
    """World-frame robot observation(s) [..., 9 + 7N] expressed in ``frame`` (a new array
    of ``dtype``, default the input's; computed in float64)."""
    obs = np.asarray(robot_observation)
    dtype = obs.dtype if dtype is None else np.dtype(dtype)
    if frame == "world":
        return obs.astype(dtype, copy=True)
    count, rest = divmod(obs.shape[-1] - ROBOT_SIZE, AGENT_SIZE)
    if obs.shape[-1] < ROBOT_SIZE or rest:
        raise ValueError(f"a robot observation has 9 + 7k entries, got {obs.shape[-1]}")
    world = obs.astype(np.float64)
    angle = frame_angle(world, frame)[..., None]
    origin = world[..., [_R["px"], _R["py"]]]
    out = world.copy()
    robot = out[..., :ROBOT_SIZE]
    humans = out[..., ROBOT_SIZE:].reshape(*obs.shape[:-1], count, AGENT_SIZE)
    # the robot's own block broadcasts over [...], the humans' over [..., N]
    blocks = (
        (robot, _R, angle[..., 0], origin, ("px", "vx", "gx")),
        (humans, _H, angle, origin[..., None, :], ("px", "vx")),
    )
    for block, cols, a, o, vectors in blocks:
        c, s = np.cos(a), np.sin(a)
        for first in vectors:
            i, j = cols[first], cols[first] + 1  # (x, y) pairs are adjacent columns
            x, y = block[..., i], block[..., j]
            if first != "vx":  # a position: relative to the robot first
                x, y = x - o[..., 0], y - o[..., 1]
            block[..., i], block[..., j] = c * x + s * y, -s * x + c * y
        block[..., cols["heading"]] = _wrap(block[..., cols["heading"]] - a)
    return out.astype(dtype, copy=False)


def goal_distance(robot_position: np.ndarray, robot_goal: np.ndarray) -> np.ndarray:
    """Distance (m) of the robot to its goal, [...] for [..., 2] positions and goals."""
    return np.linalg.norm(np.asarray(robot_goal) - np.asarray(robot_position), axis=-1)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi
