"""Environments: the PettingZoo ParallelEnv (robot + humans), its AEC view, the
single-agent Gymnasium view and the batched engine they share."""

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import (
    AGENT_FEATURES,
    HUMAN_ROBOT_FEATURES,
    HUMAN_SELF_FEATURES,
    ROBOT_FEATURES,
    SocialNavCore,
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
]
