"""One-step look-ahead action selection over the 81 discrete actions, batched.

V(s) = max_a [R(s, a) + γ̄ V(s'_a)]: for every action a of the reference's set
(:func:`socialzoo.envs.discrete_action_set`), the robot moves to p + a Δt with velocity a,
the humans move to their predicted next state, R(s, a) is the training env's look-ahead
reward (closest approach of the straight-line relative motion over Δt from the current
positions and velocities, :func:`socialzoo.envs.reward.lookahead_min_distance` and
:func:`~socialzoo.envs.reward.step_reward`), and one forward pass of the value network
scores the joint states of all B states × 81 actions × N humans at once.

The humans' next state (``predictor``):

* ``"model"`` (the reference's choice): one robot step (``robot_step / human_dt``
  substeps) of the crowd's own motion model from the full crowd state, on a copy and with
  a separate model instance; with the robot invisible (training) the humans' next state
  does not depend on the robot's action, so one prediction serves all 81 actions (a
  visible robot is taken to keep its current velocity). It needs the simulator state, so
  it is available where the env's :class:`~socialzoo.envs.core.SocialNavCore` is.
* ``"constant_velocity"`` (CrowdNav's): p + v Δt, v — from the observation alone.

The static obstacles the robot sees (the K rows after the humans,
:mod:`socialzoo.envs.observations`) are neighbours like the humans: both predictors keep
them still (velocity 0), and the look-ahead reward counts them like humans (the closest
approach to a disc's edge or a wall's nearest point is a collision below 0 and a
discomfort below ``discomfort_dist``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
import torch
from torch import nn

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.observations import (
    HUMAN_POSITION,
    HUMAN_RADIUS,
    HUMAN_VELOCITY,
    ROBOT_GOAL,
    ROBOT_POSITION,
    ROBOT_RADIUS,
    ROBOT_V_MAX,
    ROBOT_VELOCITY,
)
from socialzoo.envs.reward import lookahead_min_distance, step_reward
from socialzoo.envs.robot import discrete_action_set
from socialzoo.networks.joint_state import lookahead_joint_states, rotated_joint_state
from socialzoo.networks.numerics import flush_denormals
from socialzoo.networks.precision import check_precision, forward_precision
from socialzoo.sim import make_crowd_model

PREDICTORS = ("model", "constant_velocity")

_RP, _RV, _RG, _RR, _RM = ROBOT_POSITION, ROBOT_VELOCITY, ROBOT_GOAL, ROBOT_RADIUS, ROBOT_V_MAX
_HP, _HV, _HR = HUMAN_POSITION, HUMAN_VELOCITY, HUMAN_RADIUS


def check_predictor(predictor: str) -> None:
    if predictor not in PREDICTORS:
        raise ValueError(f"predictor must be one of {PREDICTORS}, got {predictor!r}")


class HumanPredictor:
    """The humans' state one robot step ahead, by the crowd's model or constant velocity."""

    def __init__(self, config: EnvConfig, predictor: str = "model") -> None:
        check_predictor(predictor)
        self.config = config
        self.predictor = predictor
        self.model = make_crowd_model(config.human_model, config.human_model_params) \
            if predictor == "model" else None

    def from_core(self, core: SocialNavCore) -> tuple[np.ndarray, np.ndarray]:
        """Predicted (position [B, N + K, 2], velocity [B, N + K, 2]) of the core's humans,
        then of its K obstacle rows (which stay where they are, velocity 0)."""
        position, velocity = self._humans_from_core(core)
        if not core.n_obstacle_rows:
            return position, velocity
        rows = core.obstacle_observation()
        return (np.concatenate([position, rows[..., _HP]], axis=1),
                np.concatenate([velocity, np.zeros_like(rows[..., _HP])], axis=1))

    def _humans_from_core(self, core: SocialNavCore) -> tuple[np.ndarray, np.ndarray]:
        """The prediction from the simulator's state, observed as the robot observes the
        humans: under measurement noise (``config.noise``) the predicted states carry it too
        (:meth:`~socialzoo.envs.core.SocialNavCore.observed_prediction`), so the look-ahead
        never hands the value network the true crowd."""
        s = core.state
        if self.predictor == "constant_velocity":
            predicted = s.position + s.velocity * self.config.robot_step, s.velocity.copy()
        else:
            predicted = core.predict_humans(self.model, self.config.substeps,
                                            self.config.human_dt)
        return core.observed_prediction(*predicted)

    def from_observation(self, humans: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constant-velocity prediction from observed neighbours [..., N + K, 7] (the
        obstacle rows, velocity 0, stay still)."""
        humans = np.asarray(humans, dtype=np.float64)
        velocity = humans[..., _HV]
        return humans[..., _HP] + velocity * self.config.robot_step, velocity.copy()


@dataclass
class LookaheadResult:
    values: np.ndarray   # [B, A] R(s, a) + γ̄ V(s'_a)
    rewards: np.ndarray  # [B, A]
    actions: np.ndarray  # [B] greedy action index


class LookaheadPlanner:
    """Scores all discrete actions of B states with one value-network forward pass."""

    def __init__(self, network: nn.Module, config: EnvConfig,
                 precision: str = "float32") -> None:
        """``precision``: of the network's forward (:mod:`socialzoo.networks.precision`;
        "bfloat16" only where the network's device does it natively)."""
        self.network = network
        parameter = next(network.parameters(), None)
        self.device = parameter.device if parameter is not None else torch.device("cpu")
        self.precision = check_precision(precision, self.device)
        self.config = config
        self.action_set = discrete_action_set(config.robot_v_max)  # [A, 2] float64
        self._actions_t = torch.as_tensor(self.action_set, dtype=torch.float32)
        self.discount = config.discount

    @property
    def n_actions(self) -> int:
        return self.action_set.shape[0]

    def rewards(self, robot: np.ndarray, humans: np.ndarray) -> np.ndarray:
        """R(s, a) [B, A] of the look-ahead reward for every action.

        robot [B, 9] and humans [B, N + K, 7] (the neighbours: humans, then obstacle
        rows) are observations (float64). The time limit is
        not applied (it ends the episode whatever the action). One compiled pass gives
        exactly what :meth:`rewards_reference` (the env's reward functions) gives.
        """
        cfg = self.config
        b, a = robot.shape[0], self.n_actions
        distance, reached = _candidate_outcomes(
            np.ascontiguousarray(robot[:, _RP]), np.ascontiguousarray(robot[:, _RG]),
            np.ascontiguousarray(robot[:, _RR]), self.action_set,
            np.ascontiguousarray(humans[:, :, _HP]), np.ascontiguousarray(humans[:, :, _HV]),
            np.ascontiguousarray(humans[:, :, _HR]), cfg.robot_step)
        return self._reward(distance, reached, b * a).reshape(b, a)

    def rewards_reference(self, robot: np.ndarray, humans: np.ndarray) -> np.ndarray:
        """:meth:`rewards` by the env's own numpy reward functions (for tests)."""
        cfg = self.config
        b, a = robot.shape[0], self.n_actions
        n = humans.shape[1]
        position = np.repeat(robot[:, _RP], a, axis=0)                 # [B*A, 2]
        velocity = np.tile(self.action_set, (b, 1))                   # [B*A, 2]
        radius = np.repeat(robot[:, _RR], a)
        hp = np.repeat(humans[:, :, _HP], a, axis=0).reshape(b * a, n, 2)
        hv = np.repeat(humans[:, :, _HV], a, axis=0).reshape(b * a, n, 2)
        hr = np.repeat(humans[:, :, _HR], a, axis=0).reshape(b * a, n)
        distance = lookahead_min_distance(position, velocity, hp, hv, hr, radius, cfg.robot_step)
        end = position + velocity * cfg.robot_step
        goal = np.repeat(robot[:, _RG], a, axis=0)
        reached = np.linalg.norm(end - goal, axis=1) < radius
        return self._reward(distance, reached, b * a).reshape(b, a)

    def _reward(self, distance: np.ndarray, reached: np.ndarray, count: int) -> np.ndarray:
        cfg = self.config
        reward, _ = step_reward(
            distance, reached, np.zeros(count, dtype=bool), distance < 0,
            success_reward=cfg.success_reward, collision_penalty=cfg.collision_penalty,
            discomfort_dist=cfg.discomfort_dist, discomfort_factor=cfg.discomfort_factor,
            robot_step=cfg.robot_step, timeout_overrides=True)
        return reward

    def next_joint_states(self, robot: np.ndarray, next_position: np.ndarray,
                          next_velocity: np.ndarray, human_radius: np.ndarray) -> torch.Tensor:
        """Joint states [B, A, N, 13] after each action (float32), compiled."""
        return lookahead_joint_states(robot[:, _RP], robot[:, _RG], robot[:, _RR],
                                      robot[:, _RM], self.action_set, self.config.robot_step,
                                      next_position, next_velocity, human_radius)

    def next_joint_states_reference(self, robot: np.ndarray, next_position: np.ndarray,
                                    next_velocity: np.ndarray,
                                    human_radius: np.ndarray) -> torch.Tensor:
        """The same with :func:`rotated_joint_state` (float32 torch ops; for tests)."""
        f32 = torch.float32
        r = torch.as_tensor(robot, dtype=f32)
        acts = self._actions_t
        robot_next = r[:, None, _RP] + acts[None] * self.config.robot_step  # [B, A, 2]
        vel = acts[None].expand_as(robot_next)
        return rotated_joint_state(
            robot_next, vel, r[:, None, _RG], r[:, None, _RR], r[:, None, _RM],
            torch.as_tensor(next_position, dtype=f32)[:, None],
            torch.as_tensor(next_velocity, dtype=f32)[:, None],
            torch.as_tensor(human_radius, dtype=f32)[:, None])

    def evaluate(self, robot: np.ndarray, humans: np.ndarray, next_position: np.ndarray,
                 next_velocity: np.ndarray) -> LookaheadResult:
        """Look-ahead values of all actions for B states (one forward pass)."""
        robot = np.asarray(robot, dtype=np.float64)
        humans = np.asarray(humans, dtype=np.float64)
        rewards = self.rewards(robot, humans)
        states = self.next_joint_states(robot, next_position, next_velocity, humans[..., _HR])
        with torch.inference_mode(), flush_denormals(), \
                forward_precision(self.precision, self.device):
            values = self.network(states)[..., 0].double().numpy()
        total = rewards + self.discount * values
        return LookaheadResult(total, rewards, np.argmax(total, axis=1))


@nb.njit(cache=True, error_model="numpy")
def _candidate_outcomes(position, goal, radius, actions, human_position, human_velocity,
                        human_radius, dt):
    """Closest surface distance (m, +inf without humans) and goal reached, [B*A] each, of
    every candidate velocity; the same floating-point operations as
    :func:`~socialzoo.envs.reward.lookahead_min_distance`."""
    b, n, a = position.shape[0], human_position.shape[1], actions.shape[0]
    distance = np.full(b * a, np.inf)
    reached = np.zeros(b * a, dtype=np.bool_)
    for i in range(b):
        for k in range(a):
            j = i * a + k
            vx, vy = actions[k, 0], actions[k, 1]
            best = np.inf
            for h in range(n):
                px = human_position[i, h, 0] - position[i, 0]
                py = human_position[i, h, 1] - position[i, 1]
                rvx = human_velocity[i, h, 0] - vx
                rvy = human_velocity[i, h, 1] - vy
                sx = (px + rvx * dt) - px
                sy = (py + rvy * dt) - py
                length2 = sx * sx + sy * sy
                s = -(px * sx + py * sy) / length2 if length2 > 0 else 0.0
                s = min(max(s, 0.0), 1.0)
                cx, cy = px + s * sx, py + s * sy
                d = np.sqrt(cx * cx + cy * cy) - human_radius[i, h] - radius[i]
                best = min(best, d)
            distance[j] = best
            ex = position[i, 0] + vx * dt - goal[i, 0]
            ey = position[i, 1] + vy * dt - goal[i, 1]
            reached[j] = np.sqrt(ex * ex + ey * ey) < radius[i]
    return distance, reached
