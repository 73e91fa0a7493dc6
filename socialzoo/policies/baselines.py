"""Robot policies that need no training: the study's BP, SSP and ORCA-robot baselines."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from socialzoo.policies.base import RobotPolicy, goal_velocity, register_policy, surface_distances


@register_policy("bp")
class BlindPolicy(RobotPolicy):
    """BP: straight to the goal at v_max, ignoring the humans."""

    def act(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        return goal_velocity(observation["robot"])


@register_policy("ssp")
class SimpleSafetyPolicy(RobotPolicy):
    """SSP: like BP, but stands still while any human is closer than ``safety_distance``
    (surface distance, m; the study's 0.2 m)."""

    def __init__(self, safety_distance: float = 0.2) -> None:
        if not safety_distance >= 0:
            raise ValueError(f"safety_distance must be >= 0 (m), got {safety_distance!r}")
        self.safety_distance = float(safety_distance)

    def act(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        gaps = surface_distances(observation)
        if gaps.size and gaps.min() < self.safety_distance:
            return np.zeros(2)
        return goal_velocity(observation["robot"])
