"""A human's observation in its goal frame: the fixed-size features a learned crowd reads.

Per human, :func:`goal_frame_features` builds one vector from that human's env observation
(its parts ``self`` [10], ``robot`` [6] and ``others`` [N-1, 7], see
:func:`socialzoo.envs.split_human_observation`), in its **goal frame** (x toward its current
goal, y to its left), so the same weights run at any crowd size:

* own (5): distance to its goal (m), its velocity (vx', vy', m/s), v0 (m/s), radius (m);
* its ``n_neighbors`` nearest agents (other humans and the robot when seen), nearest
  surface first, 7 each: relative position (2, m), relative velocity (2, m/s), the sum
  of radii (m), the surface distance (m), and 1 (0 for the zero padding when fewer
  agents are around).

Action (:data:`ACTION_DIM` = 2): the intent in the goal frame in units of v0, in [-1, 1]^2;
:func:`intent_from_action` turns it into the preferred velocity (m/s, world frame) the env
applies (norm clipped to v0, so the motion model's dynamics still act underneath).

(Not to be confused with :func:`socialzoo.envs.kernels.human_features`, the env's own
per-human observation kernel.)
"""

from __future__ import annotations

from typing import Any

import torch

from socialzoo.envs.observations import AGENT_FEATURES, HUMAN_ROBOT_FEATURES, HUMAN_SELF_FEATURES

#: The feature layout a learned-human checkpoint was trained with (checked on load).
FEATURE_VERSION = "goal_frame_knn_v1"
OWN_DIM = 5
NEIGHBOR_DIM = 7
ACTION_DIM = 2

_S = {name: i for i, name in enumerate(HUMAN_SELF_FEATURES)}
_A = {name: i for i, name in enumerate(AGENT_FEATURES)}
_R = {name: i for i, name in enumerate(HUMAN_ROBOT_FEATURES)}


def observation_dim(n_neighbors: int) -> int:
    """Length of a human's feature vector with ``n_neighbors`` neighbour slots."""
    return OWN_DIM + NEIGHBOR_DIM * n_neighbors


def observation_layout(n_neighbors: int) -> dict[str, Any]:
    """What a checkpoint records about the features its actor reads."""
    return {
        "features": FEATURE_VERSION,
        "n_neighbors": int(n_neighbors),
        "dim": observation_dim(n_neighbors),
        "action": "goal_frame_v0_units",
    }


def goal_frame(own: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(e, d): unit vector [..., 2] toward the goal (the heading where the human stands on
    it) and the distance [...] (m), from self-features [..., 10]."""
    offset = own[..., [_S["gx"], _S["gy"]]] - own[..., [_S["px"], _S["py"]]]
    dist = torch.linalg.vector_norm(offset, dim=-1)
    heading = own[..., _S["heading"]]
    fallback = torch.stack([torch.cos(heading), torch.sin(heading)], dim=-1)
    e = torch.where((dist > 1e-6)[..., None], offset / dist.clamp_min(1e-6)[..., None], fallback)
    return e, dist


def _rotate(vec: torch.Tensor, e: torch.Tensor) -> torch.Tensor:
    """World vectors [..., 2] into the frame whose x axis is e ([..., 2], broadcast)."""
    return torch.stack(
        [
            vec[..., 0] * e[..., 0] + vec[..., 1] * e[..., 1],
            -vec[..., 0] * e[..., 1] + vec[..., 1] * e[..., 0],
        ],
        dim=-1,
    )


def goal_frame_features(
    own: torch.Tensor, seen_robot: torch.Tensor, others: torch.Tensor, n_neighbors: int
) -> torch.Tensor:
    """Feature vectors [..., D] (see the module docstring) from the env's human
    observation parts ``own`` [..., 10], ``seen_robot`` [..., 6], ``others`` [..., M, 7]."""
    own, seen_robot, others = own.float(), seen_robot.float(), others.float()
    e, dist = goal_frame(own)
    pos = own[..., [_S["px"], _S["py"]]]
    vel = own[..., [_S["vx"], _S["vy"]]]
    radius = own[..., _S["radius"]]
    mine = torch.cat(
        [dist[..., None], _rotate(vel, e), own[..., _S["v_max"], None], radius[..., None]], dim=-1
    )
    # candidates: the other humans, then the robot (present only when seen)
    robot = torch.cat(
        [
            seen_robot[..., [_R["px"], _R["py"], _R["vx"], _R["vy"]]],
            seen_robot[..., _R["radius"], None],
        ],
        dim=-1,
    )
    humans = others[..., [_A["px"], _A["py"], _A["vx"], _A["vy"], _A["radius"]]]
    cand = torch.cat([humans, robot[..., None, :]], dim=-2)  # [..., M+1, 5]
    present = (
        torch.cat([torch.ones_like(others[..., 0]), seen_robot[..., _R["visible"], None]], dim=-1)
        > 0.5
    )
    rel_p = cand[..., 0:2] - pos[..., None, :]
    rel_v = cand[..., 2:4] - vel[..., None, :]
    radii = cand[..., 4] + radius[..., None]
    surface = torch.linalg.vector_norm(rel_p, dim=-1) - radii
    e_c = e[..., None, :]
    slots = torch.cat(
        [
            _rotate(rel_p, e_c),
            _rotate(rel_v, e_c),
            radii[..., None],
            surface[..., None],
            torch.ones_like(surface)[..., None],
        ],
        dim=-1,
    )
    slots = torch.where(present[..., None], slots, torch.zeros_like(slots))
    key = torch.where(present, surface, torch.full_like(surface, torch.inf))
    m = cand.shape[-2]
    if m < n_neighbors:  # pad to n_neighbors slots
        pad = n_neighbors - m
        slots = torch.cat([slots, slots.new_zeros(*slots.shape[:-2], pad, NEIGHBOR_DIM)], dim=-2)
        key = torch.cat([key, key.new_full((*key.shape[:-1], pad), torch.inf)], dim=-1)
    order = torch.argsort(key, dim=-1, stable=True)[..., :n_neighbors]
    nearest = torch.gather(slots, -2, order[..., None].expand(*order.shape, NEIGHBOR_DIM))
    return torch.cat([mine, nearest.flatten(-2)], dim=-1)


def intent_from_action(action: torch.Tensor, own: torch.Tensor) -> torch.Tensor:
    """Preferred velocities [..., 2] (m/s, world frame) of goal-frame actions [..., 2] in
    units of v0 (the env clips the norm to v0)."""
    e, _ = goal_frame(own.float())
    v0 = own[..., _S["v_max"]].float()[..., None]
    a = action.float()
    world = torch.stack(
        [
            a[..., 0] * e[..., 0] - a[..., 1] * e[..., 1],
            a[..., 0] * e[..., 1] + a[..., 1] * e[..., 0],
        ],
        dim=-1,
    )
    return world * v0
