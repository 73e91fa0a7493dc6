"""Robot policies that need no training: the study's BP, SSP and ORCA-robot baselines."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from socialzoo.policies.base import (
    HUMAN_POSITION,
    HUMAN_RADIUS,
    HUMAN_VELOCITY,
    ROBOT_GOAL,
    ROBOT_POSITION,
    ROBOT_RADIUS,
    ROBOT_V_MAX,
    ROBOT_VELOCITY,
    RobotObservation,
    RobotPolicy,
    goal_velocity,
    register_policy,
    robot_parts,
    surface_distances,
)


@register_policy("bp")
class BlindPolicy(RobotPolicy):
    """BP: straight to the goal at v_max, ignoring the humans."""

    def act(self, observation: RobotObservation) -> np.ndarray:
        return goal_velocity(robot_parts(observation)[0])


@register_policy("ssp")
class SimpleSafetyPolicy(RobotPolicy):
    """SSP: like BP, but stands still while any human is closer than ``safety_distance``
    (surface distance, m; the study's 0.2 m)."""

    def __init__(self, safety_distance: float = 0.2) -> None:
        if not safety_distance >= 0:
            raise ValueError(f"safety_distance must be >= 0 (m), got {safety_distance!r}")
        self.safety_distance = float(safety_distance)

    def act(self, observation: RobotObservation) -> np.ndarray:
        gaps = surface_distances(observation)
        if gaps.size and gaps.min() < self.safety_distance:
            return np.zeros(2)
        return goal_velocity(robot_parts(observation)[0])


@register_policy("orca")
class OrcaRobotPolicy(RobotPolicy):
    """ORCA robot: our ORCA solver (RVO2 semantics) toward the goal, the observed humans
    as its neighbours; it takes half of each avoidance, assuming the humans reciprocate.

    The preferred velocity is the reference's: toward the goal, v_max times the unit vector
    (the raw offset times v_max within 1 m). Static obstacles are not in the robot's
    observation, so this baseline does not see them.

    Args:
        safety_space: extra radius (m) for every agent in the solver (CrowdNav's).
        time_step: solver time step (s), the robot decision period by default.
        params: ORCA solver parameters by name (neighbour distance, horizons, ...).
    """

    def __init__(self, safety_space: float = 0.0, time_step: float | None = None,
                 params: Mapping[str, object] | None = None) -> None:
        from socialzoo.sim.orca import orca_velocity

        if not safety_space >= 0:
            raise ValueError(f"safety_space must be >= 0 (m), got {safety_space!r}")
        self._solve = orca_velocity
        self.safety_space = float(safety_space)
        self.time_step = time_step
        self.params = dict(params or {})

    def act(self, observation: RobotObservation) -> np.ndarray:
        robot, humans = (part.astype(np.float64) for part in robot_parts(observation))
        v_max = float(robot[ROBOT_V_MAX])
        offset = robot[ROBOT_GOAL] - robot[ROBOT_POSITION]
        distance = float(np.hypot(offset[0], offset[1]))
        pref = v_max * offset / max(distance, 1.0)
        dt = self.time_step if self.time_step is not None else self.config.robot_step
        return self._solve(robot[ROBOT_POSITION], robot[ROBOT_VELOCITY], pref,
                           float(robot[ROBOT_RADIUS]), v_max, humans[:, HUMAN_POSITION],
                           humans[:, HUMAN_VELOCITY], humans[:, HUMAN_RADIUS], dt=dt,
                           params=self.params, safety_space=self.safety_space)
