"""The trained actor-critic LSTM-RL robot policy ("lstm_rl") and its action frame.

The policy head of :class:`~socialzoo.networks.lstm_rl.LSTMRLActorCritic` scores the 81
actions of :func:`~socialzoo.envs.robot.discrete_action_set` *in the joint state's
rotated frame* (x from the robot toward its goal): index 1 + 5 k + i is speed i at the
angle 2 pi k / 16 from the goal direction, index 1 (k = 0) heads straight for the goal.
The network only sees rotated joint states, so a world-frame action set (the discrete
env's) would be unlearnable; :func:`world_velocity` turns an index into the world-frame
velocity (m/s) the env is driven with (``action_type="continuous"``).

Acting is greedy (arg-max of the logits, the study's test-time rule);
:mod:`socialzoo.rl.actor_critic` samples from the same distribution in training.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import torch

from socialzoo.envs.observations import (
    ROBOT_GOAL,
    ROBOT_POSITION,
    RobotObservation,
    robot_parts,
)
from socialzoo.envs.robot import discrete_action_set
from socialzoo.networks.lstm_rl import LSTMRLActorCritic, padded_joint_state
from socialzoo.policies.base import RobotPolicy, register_policy


@lru_cache(maxsize=8)
def _action_set(v_max: float) -> np.ndarray:
    actions = discrete_action_set(v_max)
    actions.setflags(write=False)
    return actions


def goal_frame(robot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos, sin) [...] of the goal direction of robot observations [..., 9]; (1, 0) at
    the goal (the joint state's rule)."""
    offset = np.asarray(robot[..., ROBOT_GOAL], dtype=np.float64) - robot[..., ROBOT_POSITION]
    dist = np.hypot(offset[..., 0], offset[..., 1])
    safe = np.where(dist > 0, dist, 1.0)
    cos = np.where(dist > 0, offset[..., 0] / safe, 1.0)
    sin = np.where(dist > 0, offset[..., 1] / safe, 0.0)
    return cos, sin


def world_velocity(robot: np.ndarray, action: np.ndarray, v_max: float) -> np.ndarray:
    """World-frame velocities [..., 2] (m/s) of goal-frame action indices ``action`` [...]
    for robot observations ``robot`` [..., 9]."""
    local = _action_set(float(v_max))[np.asarray(action, dtype=np.int64)]
    cos, sin = goal_frame(robot)
    return np.stack([local[..., 0] * cos - local[..., 1] * sin,
                     local[..., 0] * sin + local[..., 1] * cos], axis=-1)


def nearest_action(velocity: np.ndarray | torch.Tensor, v_max: float) -> torch.Tensor:
    """Index [...] (int64) of the discrete action closest (Euclidean, m/s) to each
    velocity [..., 2], both in the same frame."""
    actions = torch.as_tensor(_action_set(float(v_max)).copy(), dtype=torch.float64)
    v = torch.as_tensor(velocity, dtype=torch.float64)
    return torch.cdist(v.reshape(-1, 2), actions).argmin(dim=-1).reshape(v.shape[:-1])


@register_policy("lstm_rl")
class LSTMRLPolicy(RobotPolicy):
    """Greedy actor-critic LSTM-RL: arg-max of the policy head, any number of humans.

    Args:
        checkpoint: path of a ``train.py`` checkpoint of a ``"lstm_rl"`` network.
        network: an already built :class:`LSTMRLActorCritic` instead (tests, training).
    """

    action_types = ("continuous",)

    def __init__(self, checkpoint: str | None = None,
                 network: torch.nn.Module | None = None) -> None:
        from socialzoo.networks.checkpoint import load_policy_network

        self.checkpoint_data = None
        if network is None:
            network, self.checkpoint_data = load_policy_network(
                checkpoint, LSTMRLActorCritic.kind, "lstm_rl")
        if not isinstance(network, LSTMRLActorCritic):
            raise ValueError(f"policy 'lstm_rl' needs an LSTMRLActorCritic, got "
                             f"{type(network).__name__}")
        self.network = network.eval()

    def _state(self, observation: RobotObservation) -> torch.Tensor:
        robot, humans = (torch.as_tensor(part, dtype=torch.float32)[None]
                         for part in robot_parts(observation))
        return padded_joint_state(robot, humans)

    def probabilities(self, observation: RobotObservation) -> np.ndarray:
        """The policy's distribution [81] over the goal-frame actions."""
        with torch.inference_mode():
            return self.network.probabilities(self._state(observation))[0].double().numpy()

    def value(self, observation: RobotObservation) -> float:
        """V(s) of the current joint state."""
        with torch.inference_mode():
            return float(self.network.value(self._state(observation))[0, 0])

    def act(self, observation: RobotObservation) -> np.ndarray:
        with torch.inference_mode():
            logits, _ = self.network(self._state(observation))
        index = int(torch.argmax(logits[0]))
        robot = robot_parts(observation)[0].astype(np.float64)
        return world_velocity(robot, np.int64(index), self.config.robot_v_max)
