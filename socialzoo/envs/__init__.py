"""Environments: the PettingZoo ParallelEnv (robot + humans), its AEC view, the
single-agent Gymnasium view and the batched engine they share.

The names below load on first use (PEP 562): importing a light module of the package,
e.g. :mod:`socialzoo.envs.crowd_control` on ``import socialzoo``, does not load the
simulator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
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

#: public name -> the module that defines it
_HOMES = {
    "EnvConfig": "config",
    "SocialNavCore": "core",
    "AGENT_FEATURES": "observations",
    "HUMAN_ROBOT_FEATURES": "observations",
    "HUMAN_SELF_FEATURES": "observations",
    "ROBOT_FEATURES": "observations",
    "split_human_observation": "observations",
    "split_robot_observation": "observations",
    "SocialNavParallelEnv": "parallel",
    "discrete_action_set": "robot",
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOMES])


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
