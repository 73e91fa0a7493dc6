"""Environments: the PettingZoo ParallelEnv (robot + humans), its AEC view, the
single-agent Gymnasium view and the batched engine they share."""

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.observations import (
    AGENT_FEATURES,
    HUMAN_ROBOT_FEATURES,
    HUMAN_SELF_FEATURES,
    ROBOT_FEATURES,
    split_human_observation,
    split_robot_observation,
)
from socialzoo.envs.parallel import SocialNavParallelEnv
from socialzoo.envs.robot import discrete_action_set

__all__ = [
    "AGENT_FEATURES",
    "HUMAN_ROBOT_FEATURES",
    "HUMAN_SELF_FEATURES",
    "ROBOT_FEATURES",
    "EnvConfig",
    "SocialNavCore",
    "SocialNavParallelEnv",
    "discrete_action_set",
    "split_human_observation",
    "split_robot_observation",
]
