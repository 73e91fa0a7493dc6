"""CC, circular crossing: humans start near a circle and walk to the opposite point and back."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from socialzoo.scenarios.base import Layout, Placer, Scenario, register_scenario


@register_scenario("cc")
@dataclass(frozen=True)
class CircularCrossing(Scenario):
    """Circular crossing (spec "Scenarios: CC").

    Robot (0, -R) -> (0, R). Each human: angle ~ U[0, 2*pi), position
    R (cos, sin) + U[-noise, noise]^2; rejected when closer than r_i + r_j + clearance to
    another human or to another human's goal, or than r_i + r_robot + clearance to the
    robot's start or goal. Goal list: [the opposite point -p, the start p].

    Attributes:
        circle_radius: R (m).
        position_noise: half-width of the uniform square noise on the start (m).
        clearance: extra distance of the rejection rule (m).
    """

    circle_radius: float = 7.0
    position_noise: float = 0.5
    clearance: float = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.circle_radius > 0:
            raise ValueError(f"circle_radius must be > 0, got {self.circle_radius!r}")
        if not self.position_noise >= 0:
            raise ValueError(f"position_noise must be >= 0, got {self.position_noise!r}")
        if not self.clearance >= 0:
            raise ValueError(f"clearance must be >= 0, got {self.clearance!r}")

    @property
    def robot_start(self) -> tuple[float, float]:
        """Robot start (0, -R) (m)."""
        return (0.0, -float(self.circle_radius))

    @property
    def robot_goal(self) -> tuple[float, float]:
        """Robot goal (0, R) (m)."""
        return (0.0, float(self.circle_radius))

    def _propose(self, rng: np.random.Generator, size: int) -> np.ndarray:
        angle = rng.uniform(0.0, 2.0 * math.pi, size=size)
        noise = rng.uniform(-self.position_noise, self.position_noise, size=(size, 2))
        ring = self.circle_radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        return ring + noise

    def _placer(self, n: int) -> Placer:
        placer = Placer(self.name, n, self.max_tries_per_human)
        for point in (self.robot_start, self.robot_goal):
            placer.block(point, self.robot_radius + self.clearance)
        return placer

    def _place_crowd(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                     placer: Placer) -> np.ndarray:
        position = np.zeros((n, 2))
        for i in range(n):
            p = placer.place(i, float(radius[i]), self._propose, rng)
            position[i] = p
            placer.block(p, radius[i] + self.clearance)
            placer.block(-p, radius[i] + self.clearance)
        return position

    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        position = self._place_crowd(n, rng, radius, self._placer(n))
        goals = np.stack([-position, position], axis=1)
        return self._layout(self.robot_start, self.robot_goal, position, goals, radius, v_max)
