"""The robot-centric rotated joint state of the CrowdNav value networks (batched, torch).

Every robot-human pair is described in the frame centred on the robot whose x axis points
from the robot to its goal (CrowdNav's ``rotate``), 6 robot features followed by 7 human
features = 13 per pair:

* robot (``JOINT_ROBOT_FEATURES``): distance to the goal, v_max, heading θ (0 for the
  holonomic robot, as the reference sets it), radius, velocity (v_x', v_y');
* human (``JOINT_HUMAN_FEATURES``): position (p_x', p_y') and velocity (v_x', v_y') in the
  rotated frame, radius r_h, centre distance robot-human, r + r_h.

The humans' heading and angular velocity are not part of it (the reference's
``with_theta_and_omega_visible = false``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import torch

from socialzoo.envs.observations import AGENT_FEATURES, ROBOT_FEATURES

JOINT_ROBOT_FEATURES = ("d_goal", "v_max", "theta", "radius", "vx", "vy")
JOINT_HUMAN_FEATURES = ("px", "py", "vx", "vy", "radius", "d_robot", "radius_sum")
ROBOT_STATE_DIM = len(JOINT_ROBOT_FEATURES)
JOINT_STATE_DIM = ROBOT_STATE_DIM + len(JOINT_HUMAN_FEATURES)

#: Everything a trained value network depends on about its inputs; stored in checkpoints
#: and compared on load.
OBSERVATION_LAYOUT = {
    "robot_features": list(ROBOT_FEATURES),
    "human_features": list(AGENT_FEATURES),
    "joint_robot_features": list(JOINT_ROBOT_FEATURES),
    "joint_human_features": list(JOINT_HUMAN_FEATURES),
    "frame": "robot-centric, x toward the goal",
}

_R = {name: i for i, name in enumerate(ROBOT_FEATURES)}
_H = {name: i for i, name in enumerate(AGENT_FEATURES)}


def rotated_joint_state(
    robot_position: torch.Tensor,
    robot_velocity: torch.Tensor,
    goal: torch.Tensor,
    robot_radius: torch.Tensor,
    v_max: torch.Tensor,
    human_position: torch.Tensor,
    human_velocity: torch.Tensor,
    human_radius: torch.Tensor,
) -> torch.Tensor:
    """Joint states [..., N, 13] from world-frame quantities (broadcasting leading dims).

    Args:
        robot_position, robot_velocity, goal: [..., 2].
        robot_radius, v_max: [...].
        human_position, human_velocity: [..., N, 2];  human_radius: [..., N].
    The robot's leading dims broadcast against the humans' (e.g. robot [B, A, 2] with
    humans [B, 1, N, 2] for A candidate actions).
    """
    offset = goal - robot_position
    d_goal = torch.linalg.vector_norm(offset, dim=-1)
    safe = torch.where(d_goal > 0, d_goal, torch.ones_like(d_goal))
    cos = torch.where(d_goal > 0, offset[..., 0] / safe, torch.ones_like(d_goal))
    sin = torch.where(d_goal > 0, offset[..., 1] / safe, torch.zeros_like(d_goal))
    vx, vy = robot_velocity[..., 0], robot_velocity[..., 1]
    robot = torch.stack(
        [
            d_goal,
            v_max.expand_as(d_goal),
            torch.zeros_like(d_goal),
            robot_radius.expand_as(d_goal),
            vx * cos + vy * sin,
            vy * cos - vx * sin,
        ],
        dim=-1,
    )
    c, s = cos[..., None], sin[..., None]
    rel = human_position - robot_position[..., None, :]
    rx, ry = rel[..., 0], rel[..., 1]
    hvx, hvy = human_velocity[..., 0], human_velocity[..., 1]
    shape = torch.broadcast_shapes(rx.shape, human_radius.shape)
    r_h = human_radius.expand(shape)
    human = torch.stack(
        [
            rx * c + ry * s,
            ry * c - rx * s,
            hvx * c + hvy * s,
            hvy * c - hvx * s,
            r_h,
            torch.linalg.vector_norm(rel, dim=-1).expand(shape),
            robot_radius[..., None] + r_h,
        ],
        dim=-1,
    )
    robot = robot[..., None, :].expand(*human.shape[:-1], ROBOT_STATE_DIM)
    return torch.cat([robot, human], dim=-1)


def joint_state(robot: torch.Tensor, humans: torch.Tensor) -> torch.Tensor:
    """Joint states [..., N, 13] from observations: robot [..., 9] (``ROBOT_FEATURES``)
    and humans [..., N, 7] (``AGENT_FEATURES``), world frame."""
    return rotated_joint_state(
        robot[..., _R["px"] : _R["py"] + 1],
        robot[..., _R["vx"] : _R["vy"] + 1],
        robot[..., _R["gx"] : _R["gy"] + 1],
        robot[..., _R["radius"]],
        robot[..., _R["v_max"]],
        humans[..., _H["px"] : _H["py"] + 1],
        humans[..., _H["vx"] : _H["vy"] + 1],
        humans[..., _H["radius"]],
    )


def check_layout(layout: object, source: str) -> None:
    """Raise ValueError unless ``layout`` (from a checkpoint or IL data) is ours."""
    if layout != OBSERVATION_LAYOUT:
        raise ValueError(
            f"{source} was made for another observation layout: {layout!r}; this socialzoo "
            f"uses {OBSERVATION_LAYOUT!r}. Retrain with this version."
        )


@nb.njit(cache=True)
def _lookahead_states(
    position, goal, radius, v_max, actions, dt, human_position, human_velocity, human_radius, out
):
    b_count, a_count = position.shape[0], actions.shape[0]
    n_count = human_position.shape[1]
    for b in range(b_count):
        for a in range(a_count):
            vx, vy = actions[a, 0], actions[a, 1]
            px = position[b, 0] + vx * dt
            py = position[b, 1] + vy * dt
            ox, oy = goal[b, 0] - px, goal[b, 1] - py
            dg = math.sqrt(ox * ox + oy * oy)
            if dg > 0:
                c, s = ox / dg, oy / dg
            else:
                c, s = 1.0, 0.0
            rvx, rvy = vx * c + vy * s, vy * c - vx * s
            for n in range(n_count):
                row = out[b, a, n]
                row[0] = dg
                row[1] = v_max[b]
                row[2] = 0.0
                row[3] = radius[b]
                row[4] = rvx
                row[5] = rvy
                rx = human_position[b, n, 0] - px
                ry = human_position[b, n, 1] - py
                hvx, hvy = human_velocity[b, n, 0], human_velocity[b, n, 1]
                row[6] = rx * c + ry * s
                row[7] = ry * c - rx * s
                row[8] = hvx * c + hvy * s
                row[9] = hvy * c - hvx * s
                row[10] = human_radius[b, n]
                row[11] = math.sqrt(rx * rx + ry * ry)
                row[12] = radius[b] + human_radius[b, n]


def lookahead_joint_states(
    robot_position: np.ndarray,
    goal: np.ndarray,
    robot_radius: np.ndarray,
    v_max: np.ndarray,
    actions: np.ndarray,
    dt: float,
    human_position: np.ndarray,
    human_velocity: np.ndarray,
    human_radius: np.ndarray,
) -> torch.Tensor:
    """Joint states [B, A, N, 13] (float32) after each of A holonomic actions [A, 2].

    The robot moves to p + a dt with velocity a; the humans are at their (predicted) next
    state [B, N, ...]. Equal to :func:`rotated_joint_state` on the same inputs, in one
    compiled pass (the look-ahead's hot path).
    """
    b, n = human_position.shape[0], human_position.shape[1]
    out = np.empty((b, actions.shape[0], n, JOINT_STATE_DIM), dtype=np.float32)
    f64 = np.float64
    _lookahead_states(
        np.ascontiguousarray(robot_position, f64),
        np.ascontiguousarray(goal, f64),
        np.ascontiguousarray(robot_radius, f64),
        np.ascontiguousarray(v_max, f64),
        np.ascontiguousarray(actions, f64),
        float(dt),
        np.ascontiguousarray(human_position, f64),
        np.ascontiguousarray(human_velocity, f64),
        np.ascontiguousarray(human_radius, f64),
        out,
    )
    return torch.from_numpy(out)
