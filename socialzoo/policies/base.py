"""The one interface every robot policy implements, and the registry ``evaluate.py`` uses.

A robot policy maps the robot's observation (the ``"robot"`` entry of the ParallelEnv's
observations: the flat vector [9 + 7(N + K)], or its structured view ``{"robot": [9],
"neighbours": [N + K, 7]}`` / ``{"robot": [9], "humans": [N, 7]}``, see
:mod:`socialzoo.envs.observations`) to an action, and is told when a new episode starts.
Its *neighbours* are the N humans followed by the K static obstacles the robot sees
(``config.n_obstacle_rows``; rows with velocity 0): the policies treat them alike, the way
the reference software presented static obstacles to its networks, as static humans::

    policy = make_policy("ssp")
    policy.reset(env.config)
    action = policy.act(obs["robot"])
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.observations import (
    HUMAN_POSITION,
    HUMAN_RADIUS,
    ROBOT_GOAL,
    ROBOT_POSITION,
    ROBOT_RADIUS,
    ROBOT_V_MAX,
    RobotObservation,
    robot_parts,
)
from socialzoo.utils.registry import Registry


def make_policy(name: str, **options: Any) -> RobotPolicy:
    """Build a registered robot policy; unknown names list the known ones."""
    if name not in POLICIES:
        raise ValueError(f"unknown robot policy {name!r}; known policies: {sorted(POLICIES)}")
    cls = POLICIES[name]
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self"}
    unknown = sorted(set(options) - accepted)
    if unknown:
        raise ValueError(f"robot policy {name!r} takes no option(s) {unknown}"
                         + (" (it needs no checkpoint)" if "checkpoint" in unknown else "")
                         + f"; its options: {sorted(accepted) or 'none'}")
    return cls(**options)


class RobotPolicy(ABC):
    """Observation -> action, plus :meth:`reset` at the start of every episode."""

    name: str = ""
    #: action types of the env this policy can drive ("continuous", "discrete")
    action_types: tuple[str, ...] = ("continuous",)
    #: whether :meth:`act` depends on more than the observation it is given (a memory of
    #: earlier decisions, a random stream seeded by :meth:`reset`): such a policy plays one
    #: episode at a time; the others may drive several in lockstep
    #: (:mod:`socialzoo.experiments.lockstep`)
    episode_state: bool = False

    def reset(self, config: EnvConfig, seed: int | None = None) -> None:
        """Prepare for a new episode in an env built from ``config``."""
        if config.action_type not in self.action_types:
            raise ValueError(f"policy {self.name!r} drives action_type in {self.action_types}, "
                             f"the env has {config.action_type!r}")
        if config.robot_kinematics != "holonomic":
            raise ValueError(f"policy {self.name!r} drives a holonomic robot, the env has "
                             f"robot_kinematics={config.robot_kinematics!r}")
        self.config = config

    def training_setting(self) -> dict[str, str]:
        """The scenario and human model a trained policy learned in (empty strings for
        policies that were not trained), read from its checkpoint's resolved config."""
        data = getattr(self, "checkpoint_data", None) or {}
        config = data.get("config") or {}
        return {"train_scenario": str((config.get("scenario") or {}).get("name", "")),
                "train_human_model": str((config.get("human_model") or {}).get("name", ""))}

    @abstractmethod
    def act(self, observation: RobotObservation) -> np.ndarray:
        """The robot's action for its observation: the flat vector [9 + 7(N + K)] or its
        structured view (read it with :func:`robot_parts`)."""

    def act_batch(self, robot: np.ndarray, humans: np.ndarray, core=None,
                  slots: np.ndarray | None = None) -> np.ndarray:
        """Actions [B, ...] for B observations ``robot`` [B, 9] and neighbours ``humans``
        [B, N + K, 7] (the humans, then the obstacle rows; ``core.robot_observation()``).

        ``core`` is the batched env's :class:`~socialzoo.envs.core.SocialNavCore`, for
        policies that read the simulator: observation i is its slot ``slots[i]`` (default:
        slot i of all of them); the default calls :meth:`act` once per observation,
        policies with a batched form override it.
        """
        return np.stack([np.asarray(self.act({"robot": robot[k], "neighbours": humans[k]}))
                         for k in range(robot.shape[0])])


#: Registered robot policies by name.
POLICIES = Registry("robot policy", RobotPolicy)


def register_policy(name: str, cls: type[RobotPolicy] | None = None) -> Any:
    """Register a robot policy class under ``name``: the decorator ``@register_policy("x")``
    or ``register_policy("x", Cls)``."""
    return POLICIES.register(name, cls)


def goal_velocity(robot: np.ndarray) -> np.ndarray:
    """Velocity [2] (m/s) straight to the goal at v_max, from the robot's own features."""
    offset = robot[ROBOT_GOAL].astype(np.float64) - robot[ROBOT_POSITION]
    distance = float(np.hypot(offset[0], offset[1]))
    if distance < 1e-12:
        return np.zeros(2)
    return float(robot[ROBOT_V_MAX]) * offset / distance


def surface_distances(observation: RobotObservation) -> np.ndarray:
    """[N + K] surface distances (m) from the robot to each of its neighbours (the humans,
    then the obstacle rows: a disc's edge, a wall's closest point)."""
    robot, humans = (part.astype(np.float64) for part in robot_parts(observation))
    offset = humans[:, HUMAN_POSITION] - robot[ROBOT_POSITION]
    return np.hypot(offset[:, 0], offset[:, 1]) - humans[:, HUMAN_RADIUS] - robot[ROBOT_RADIUS]
